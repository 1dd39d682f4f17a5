//! Property tests of the joint-angle adaptation ([P] eq. 1) and of the
//! pattern's input handling: whatever the human angles (jumps, NaN,
//! infinities, huge values), the adapted angles stay within the joint
//! limits (knee ≥ 5°), the velocities within the velocity limits, and bad
//! values are rejected and reported with the last good value held.
use proptest::prelude::*;
use walkmimic_core::human::HumanSample;
use walkmimic_core::model::Side;
use walkmimic_core::pattern::adapt::{AdaptParams, Adapter, JointBounds, repulsive_velocity};
use walkmimic_core::pattern::{
    InputError, InputField, InputStatus, Pattern, PatternParams, RobotPattern,
};
use walkmimic_core::robot::{MODEL, NQ, ROBOT};

const DT: f64 = 0.001;

fn adapter() -> Adapter<NQ> {
    let mut a = Adapter::EMPTY;
    a.init(&MODEL, &ROBOT, &AdaptParams::DEFAULT, DT)
        .expect("TORO's limits are valid");
    a
}

fn check_within(a: &Adapter<NQ>, prev: &[f64; NQ]) {
    for (j, b) in a.bounds().iter().enumerate() {
        let q = a.q()[j];
        assert!(
            q >= b.lower && q <= b.upper,
            "joint {j}: {q} outside [{}, {}]",
            b.lower,
            b.upper
        );
        let qd = a.qd()[j];
        assert!(
            qd.abs() <= b.velocity,
            "joint {j}: velocity {qd} beyond {}",
            b.velocity
        );
        let step = (q - prev[j]).abs();
        assert!(
            step <= b.velocity * DT * (1.0 + 1e-9) + 1e-15,
            "joint {j}: step {step} beyond v dt"
        );
    }
}

/// Human-angle values: ordinary, beyond every limit, jumps, non-finite.
fn angle() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => -2.5f64..2.5,
        1 => prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)],
        1 => prop_oneof![Just(1e300), Just(-1e300), Just(0.0)],
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn adaptation_stays_within_position_and_velocity_limits(
        seq in prop::collection::vec((prop::array::uniform6(angle()), prop::array::uniform6(angle()), 1usize..200), 1..20)
    ) {
        let mut a = adapter();
        let mut prev = [0.0; NQ];
        let mut started = false;
        for (right, left, hold) in seq {
            let legs = [right, left];
            for _ in 0..hold {
                let report = a.step_human(&legs);
                let mapped = a.map_human(&legs);
                for (j, m) in mapped.iter().enumerate() {
                    let rejected = report.rejected & (1 << j) != 0;
                    prop_assert_eq!(rejected, !m.is_finite(), "joint {} reported {} for {}", j, rejected, m);
                }
                if a.started() {
                    if started {
                        check_within(&a, &prev);
                    } else {
                        // The first good target: inside the limits, at rest.
                        for (j, b) in a.bounds().iter().enumerate() {
                            prop_assert!(a.q()[j] >= b.lower && a.q()[j] <= b.upper);
                            prop_assert_eq!(a.qd()[j], 0.0);
                        }
                    }
                    started = true;
                    prev = *a.q();
                }
            }
        }
    }

    #[test]
    fn repulsive_velocity_is_continuous_and_points_inside(q in -3.0f64..3.0) {
        let b = JointBounds { lower: -0.5, upper: 0.7, velocity: 3.0 };
        let p = AdaptParams::DEFAULT;
        let v = repulsive_velocity(q, &b, &p);
        prop_assert!(!v.is_nan());
        if q - b.lower < p.q0 { prop_assert!(v >= 0.0); }
        if b.upper - q < p.q0 { prop_assert!(v <= 0.0); }
        if q - b.lower >= p.q0 && b.upper - q >= p.q0 { prop_assert_eq!(v, 0.0); }
    }
}

#[test]
fn eq1_is_continuous_at_the_start_distance() {
    // As printed, eq. 1 jumps by k1 e^{k2/q0} at q_min + q0; here it is 0
    // there and grows smoothly.
    let b = JointBounds {
        lower: 0.0,
        upper: 2.0,
        velocity: 3.0,
    };
    let p = AdaptParams::DEFAULT;
    for edge in [b.lower + p.q0, b.upper - p.q0] {
        for eps in [1e-6, 1e-9] {
            let inside =
                repulsive_velocity(if edge < 1.0 { edge + eps } else { edge - eps }, &b, &p);
            let outside =
                repulsive_velocity(if edge < 1.0 { edge - eps } else { edge + eps }, &b, &p);
            assert_eq!(inside, 0.0);
            assert!(outside.abs() < 1e-3, "jump of {outside} at {edge}");
        }
    }
    // Unbounded towards the limit.
    assert!(repulsive_velocity(b.lower + 1e-3, &b, &p) > 1e3);
    assert!(repulsive_velocity(b.upper - 1e-3, &b, &p) < -1e3);
}

#[test]
fn knee_never_below_five_degrees_and_tracks_inside() {
    let mut a = adapter();
    let knee = ROBOT.legs[0].knee;
    assert!((a.bounds()[knee].lower - 5f64.to_radians()).abs() < 1e-12);
    // A human knee held hyperextended: the adapted knee settles just above q_s.
    let legs = [[0.0, 0.0, 0.0, -0.2, 0.0, 0.0], [0.0; 6]];
    for _ in 0..3000 {
        a.step_human(&legs);
    }
    let q = a.q()[knee];
    assert!(
        q > 5f64.to_radians() && q < 5f64.to_radians() + 0.05,
        "knee {q}"
    );
    // A mid-range target is followed exactly.
    let legs = [
        [0.3, 0.1, 0.0, 0.8, 0.1, 0.05],
        [0.3, 0.1, 0.0, 0.8, 0.1, 0.05],
    ];
    for _ in 0..3000 {
        a.step_human(&legs);
    }
    let target = a.map_human(&legs);
    for (j, (q, t)) in a.q().iter().zip(&target).enumerate() {
        assert!((q - t).abs() < 1e-9, "joint {j}: {q} vs {t}");
    }
    // A jump is taken at the velocity limit.
    let legs2 = [
        [0.3, 0.1, 0.0, 1.6, 0.1, 0.05],
        [0.3, 0.1, 0.0, 0.8, 0.1, 0.05],
    ];
    let r = a.step_human(&legs2);
    assert!(r.saturated & (1 << knee) != 0);
    assert!((a.qd()[knee] - a.bounds()[knee].velocity).abs() < 1e-9);
}

fn walking_sample(t: f64) -> HumanSample {
    let mut s = HumanSample::zero(t);
    let w = 2.0 * std::f64::consts::PI * t;
    for side in Side::BOTH {
        let ph = if side == Side::Left {
            std::f64::consts::PI
        } else {
            0.0
        };
        let i = side.index();
        s.legs[i] = [
            0.3 * (w + ph).sin(),
            0.02,
            0.0,
            0.4 + 0.4 * (w + ph).sin(),
            0.1 * (w + ph).cos(),
            0.0,
        ];
        s.feet[i].position = [0.0, if i == 1 { 0.1 } else { -0.1 }, 0.1];
        s.toes[i].position = [0.15, if i == 1 { 0.1 } else { -0.1 }, 0.05];
        s.feet[i].velocity = [1.0 + (w + ph).sin(), 0.0, 0.0];
        s.toes[i].velocity = s.feet[i].velocity;
    }
    s
}

#[test]
fn pattern_rejects_and_reports_non_finite_samples() {
    let mut p: Box<RobotPattern> = Box::new(Pattern::EMPTY);
    let mut s = walking_sample(0.0);
    assert!(p.step(&s).is_err(), "not initialised");
    p.init(&MODEL, &ROBOT, &PatternParams::DEFAULT)
        .expect("init");
    let mut rejected = 0;
    for k in 0..3000u32 {
        let t = f64::from(k / 10) * 0.01; // 100 Hz source, 1 kHz tick
        s = walking_sample(t);
        if k > 0 && k % 10 == 0 && k % 70 == 0 {
            s.legs[1][3] = f64::NAN;
        }
        if k > 0 && k % 10 == 0 && k % 110 == 0 {
            s.feet[0].velocity[2] = f64::INFINITY;
        }
        let out = p.step(&s).expect("step");
        let front = p.front_q();
        for (j, b) in p.joint_bounds().iter().enumerate() {
            assert!(front[j] >= b.lower && front[j] <= b.upper);
        }
        if let Some(o) = out {
            if let InputStatus::Rejected(e) = o.input {
                rejected += 1;
                match e {
                    InputError::NonFinite {
                        field:
                            InputField::LegAngle {
                                side: Side::Left,
                                dof: 3,
                            },
                        value,
                    } => assert!(value.is_nan()),
                    InputError::NonFinite {
                        field: InputField::FootVelocity(Side::Right),
                        value,
                    } => assert!(value.is_infinite()),
                    other => panic!("unexpected rejection {other:?}"),
                }
            }
            for (j, b) in p.joint_bounds().iter().enumerate() {
                assert!(o.q[j] >= b.lower && o.q[j] <= b.upper);
                assert!(o.qd[j].abs() <= b.velocity);
            }
        }
    }
    assert!(rejected > 0, "rejections are reported in the output");
}

#[test]
fn pattern_holds_the_last_sample_and_refuses_time_going_back() {
    let mut p: Box<RobotPattern> = Box::new(Pattern::EMPTY);
    p.init(&MODEL, &ROBOT, &PatternParams::DEFAULT)
        .expect("init");
    for k in 0..100 {
        p.step(&walking_sample(f64::from(k) * 0.001)).expect("step");
    }
    let before = p.front_time();
    p.step(&walking_sample(0.01)).expect("step");
    assert_eq!(p.front_time(), before, "a sample from the past is not used");
}

#[test]
fn bad_parameters_are_typed_errors() {
    let mut p: Box<RobotPattern> = Box::new(Pattern::EMPTY);
    let mut params = PatternParams::DEFAULT;
    params.dt = 0.0;
    assert!(p.init(&MODEL, &ROBOT, &params).is_err());
    let mut params = PatternParams::DEFAULT;
    params.stance.v_off = 0.1; // below v_on
    assert!(p.init(&MODEL, &ROBOT, &params).is_err());
    let mut params = PatternParams::DEFAULT;
    params.preview.max_iterations = 10;
    assert!(matches!(
        p.init(&MODEL, &ROBOT, &params),
        Err(walkmimic_core::pattern::PatternError::Preview(
            walkmimic_core::pattern::preview::PreviewError::NotConverged { .. }
        ))
    ));
    let mut params = PatternParams::DEFAULT;
    params.adapt.knee_min = f64::NAN;
    assert!(p.init(&MODEL, &ROBOT, &params).is_err());
}
