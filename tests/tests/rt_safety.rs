//! The command shaper (`walkmimic::safety`): whatever arrives — NaN,
//! infinities, jumps, targets far beyond the limits — the commands it
//! sends never leave the position limits, never exceed the velocity limit,
//! and never change velocity by more than the acceleration limit allows in
//! one period. Limits, periods and starting poses are drawn at random too.
#![allow(clippy::needless_range_loop)] // joint loops over several arrays
use proptest::prelude::*;
use walkmimic::safety::{
    CommandShaper, DEFAULT_ACCELERATION, JointLimit, SafetyLimits, stopping_distance,
    stopping_velocity,
};
use walkmimic_core::robot::{MODEL, NQ};

/// One joint's target this tick, as a kind and a number.
fn target_value() -> impl Strategy<Value = (u8, f64)> {
    (0u8..8, -1.0f64..2.0)
}

fn to_target(kind: u8, x: f64, q: f64, l: &JointLimit) -> f64 {
    match kind {
        0 => f64::NAN,
        1 => f64::INFINITY,
        2 => f64::NEG_INFINITY,
        3 => x * 1e6,                                           // far beyond any limit
        4 => l.lower + x * (l.upper - l.lower), // anywhere, a bit beyond the range too
        5 => q + x * 1e-3,                      // small moves
        6 => q + x * 0.5,                       // jumps
        _ => l.lower + x.clamp(0.0, 1.0) * (l.upper - l.lower), // within the limits
    }
}

fn limits_from(acc: &[f64], vscale: &[f64]) -> SafetyLimits {
    let mut l = SafetyLimits::from_model(DEFAULT_ACCELERATION).unwrap();
    for (j, lim) in l.joints.iter_mut().enumerate() {
        lim.acceleration = acc[j];
        lim.velocity *= vscale[j];
    }
    l
}

fn check_tick(
    l: &SafetyLimits,
    dt: f64,
    prev: &[f64; NQ],
    prev_v: &[f64; NQ],
    q: &[f64; NQ],
) -> [f64; NQ] {
    let mut v = [0.0; NQ];
    for j in 0..NQ {
        let lj = &l.joints[j];
        assert!(q[j].is_finite(), "joint {j}: command {}", q[j]);
        assert!(
            q[j] >= lj.lower && q[j] <= lj.upper,
            "joint {j}: {} outside [{}, {}]",
            q[j],
            lj.lower,
            lj.upper
        );
        v[j] = (q[j] - prev[j]) / dt;
        assert!(
            v[j].abs() <= lj.velocity * (1.0 + 1e-9) + 1e-9,
            "joint {j}: velocity {} > {}",
            v[j],
            lj.velocity
        );
        let a = (v[j] - prev_v[j]) / dt;
        assert!(
            a.abs() <= lj.acceleration * (1.0 + 1e-6) + 1e-6,
            "joint {j}: acceleration {a} > {}",
            lj.acceleration
        );
    }
    v
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn no_command_sequence_crosses_a_limit(
        start in proptest::collection::vec(0.0f64..=1.0, NQ),
        acc in proptest::collection::vec(1.0f64..2000.0, NQ),
        vscale in proptest::collection::vec(0.05f64..2.0, NQ),
        dt_us in 100u32..10_000,
        targets in proptest::collection::vec(proptest::collection::vec(target_value(), NQ), 1..300),
        brake_after in any::<bool>(),
    ) {
        let l = limits_from(&acc, &vscale);
        let dt = dt_us as f64 * 1e-6;
        let mut q0 = [0.0; NQ];
        for j in 0..NQ {
            q0[j] = l.joints[j].lower + start[j] * (l.joints[j].upper - l.joints[j].lower);
        }
        let mut s = CommandShaper::new(l, dt, &q0).unwrap();
        let mut prev = q0;
        let mut prev_v = [0.0; NQ];
        for row in &targets {
            let mut t = [0.0; NQ];
            for j in 0..NQ {
                t[j] = to_target(row[j].0, row[j].1, prev[j], &l.joints[j]);
            }
            let (q, shaped) = s.step(&t);
            for j in 0..NQ {
                prop_assert_eq!(shaped.not_finite & (1 << j) != 0, !t[j].is_finite());
            }
            prev_v = check_tick(&l, dt, &prev, &prev_v, &q);
            prev = q;
        }
        if brake_after {
            // braking reaches rest within ceil(v_max / (a dt)) + 1 periods
            let n = (0..NQ)
                .map(|j| (l.joints[j].velocity / (l.joints[j].acceleration * dt)).ceil() as usize + 1)
                .max()
                .unwrap();
            for _ in 0..n {
                let q = s.brake();
                prev_v = check_tick(&l, dt, &prev, &prev_v, &q);
                prev = q;
            }
            prop_assert!(s.at_rest(), "not at rest after {} braking periods: {:?}", n, s.v());
        }
    }

    #[test]
    fn stopping_velocity_is_the_inverse_of_the_stopping_distance(
        v in 0.0f64..50.0, a in 0.1f64..5000.0, dt_us in 50u32..20_000,
    ) {
        let dt = dt_us as f64 * 1e-6;
        let d = stopping_distance(v, a, dt);
        let back = stopping_velocity(d, a, dt);
        prop_assert!((back - v).abs() <= 1e-9 * (1.0 + v), "v {} d {} back {}", v, d, back);
    }
}

#[test]
fn the_model_limits_are_what_the_shaper_enforces() {
    let l = SafetyLimits::from_model(DEFAULT_ACCELERATION).unwrap();
    for (lj, mj) in l.joints.iter().zip(MODEL.joints.iter()) {
        assert_eq!(lj.lower, mj.limits.lower);
        assert_eq!(lj.upper, mj.limits.upper);
        assert_eq!(lj.velocity, mj.limits.velocity);
        assert_eq!(lj.acceleration, DEFAULT_ACCELERATION);
    }
    // bad limits are refused with the value
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = SafetyLimits::from_model(bad).unwrap_err();
        assert!(e.to_string().contains("acceleration"), "{e}");
    }
}

#[test]
fn a_robot_measured_outside_its_limits_never_goes_further_and_is_brought_back() {
    let l = SafetyLimits::from_model(DEFAULT_ACCELERATION).unwrap();
    let dt = 1e-3;
    let mut q0 = [0.0; NQ];
    for j in 0..NQ {
        q0[j] = l.joints[j].upper + 0.01;
    }
    let mut s = CommandShaper::new(l, dt, &q0).unwrap();
    let mut prev = q0;
    let mut prev_v = [0.0; NQ];
    let mut step = |s: &mut CommandShaper, target: &[f64; NQ], k: usize| {
        let (q, _) = s.step(target);
        for j in 0..NQ {
            let v = (q[j] - prev[j]) / dt;
            if prev[j] > l.joints[j].upper {
                assert!(v <= 1e-12, "tick {k} joint {j}: moves further out ({v})");
            }
            assert!(v.abs() <= l.joints[j].velocity * (1.0 + 1e-9));
            assert!(((v - prev_v[j]) / dt).abs() <= DEFAULT_ACCELERATION * (1.0 + 1e-9));
            prev_v[j] = v;
        }
        prev = q;
    };
    // a target further out: held where it is
    for k in 0..200 {
        step(&mut s, &[1e9; NQ], k);
    }
    assert_eq!(s.q(), &q0);
    // a target within the limits: back inside, and it stays there
    let mut mid = [0.0; NQ];
    for j in 0..NQ {
        mid[j] = 0.5 * (l.joints[j].lower + l.joints[j].upper);
    }
    for k in 0..5000 {
        step(&mut s, &mid, k);
    }
    assert_eq!(s.q(), &mid);
}
