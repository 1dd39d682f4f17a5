//! The QP tracker on synthetic walking patterns (no human, no pattern
//! generator): standing still, and one step with a smooth COM shift.
use walkmimic_core::control::imitation::Mode;
use walkmimic_core::control::pose::standing_pose;
use walkmimic_core::control::{
    FootPhase, Footprint, Measurement, PatternFrame, Support, TickReport, Tracker, TrackerParams,
    ZmpSource,
};
use walkmimic_core::model::Side;
use walkmimic_core::robot::{MODEL, NQ, ROBOT};

fn standing_frame(t: &Tracker) -> PatternFrame {
    let d = t.data();
    let mut fps = [Footprint {
        position: [0.0; 2],
        yaw: 0.0,
    }; 2];
    for side in Side::BOTH {
        let s = walkmimic_core::kinematics::frame_placement(
            &MODEL,
            d,
            ROBOT.legs[side.index()].sole_frame,
        )
        .unwrap();
        fps[side.index()] = Footprint {
            position: [s.translation.vector.x, s.translation.vector.y],
            yaw: 0.0,
        };
    }
    let q = t.q();
    PatternFrame {
        support: Support::Double,
        phase_elapsed: 0.0,
        phase_duration: 10.0,
        footprints: fps,
        swing: [
            [[fps[0].position[0], fps[0].position[1], 0.0], [0.0; 3]],
            [[fps[1].position[0], fps[1].position[1], 0.0], [0.0; 3]],
        ],
        zmp: [d.com.x, d.com.y],
        com: [[d.com.x, d.com.y], [0.0; 2], [0.0; 2]],
        knee: [[q[ROBOT.legs[0].knee], 0.0], [q[ROBOT.legs[1].knee], 0.0]],
        new_support: None,
        phase_end_known: false,
    }
}

fn tracker(mode: Mode, com_height: f64) -> Tracker {
    tracker_with(mode, TrackerParams::new(com_height))
}

/// A tracker standing at `params.com_height` after one tick.
fn tracker_with(mode: Mode, params: TrackerParams) -> Tracker {
    let (base, q) = standing_pose(params.com_height).expect("standing pose");
    let mut t = Tracker::new(mode, params, base, q).expect("tracker");
    // one tick to fill the kinematics
    let f = {
        let mut probe = Tracker::new(mode, params, base, q).unwrap();
        let m = Measurement {
            q,
            zmp: ZmpSource::None,
        };
        let frame0 = PatternFrame {
            support: Support::Double,
            phase_elapsed: 0.0,
            phase_duration: 1.0,
            footprints: [Footprint {
                position: [0.0; 2],
                yaw: 0.0,
            }; 2],
            swing: [[[0.0; 3]; 2]; 2],
            zmp: [0.0; 2],
            com: [[0.0; 2]; 3],
            knee: [[q[ROBOT.legs[0].knee], 0.0], [q[ROBOT.legs[1].knee], 0.0]],
            new_support: None,
            phase_end_known: false,
        };
        let _ = probe.step(&frame0, &m);
        standing_frame(&probe)
    };
    let m = Measurement {
        q,
        zmp: ZmpSource::None,
    };
    let (_, r) = t.step(&f, &m).expect("tick");
    assert!(!r.fallback, "{r:?}");
    t
}

/// `ticks` ticks of `frame` with the encoders at the tracker's command;
/// none falls back.
fn stand_for(t: &mut Tracker, frame: &PatternFrame, ticks: usize, what: &str) {
    for _ in 0..ticks {
        let m = Measurement {
            q: *t.q(),
            zmp: ZmpSource::None,
        };
        let (_, r) = t.step(frame, &m).expect("tick");
        assert!(!r.fallback, "{what}: {:?}", r.status);
    }
}

#[test]
fn standing_pose_is_flat_and_balanced() {
    let (base, q) = standing_pose(0.95).unwrap();
    let mut d = walkmimic_core::kinematics::Data::<NQ, { NQ + 6 }>::new(&MODEL);
    walkmimic_core::kinematics::forward_kinematics(&MODEL, &mut d, &base, &q.into()).unwrap();
    walkmimic_core::kinematics::center_of_mass(&MODEL, &mut d);
    assert!((d.com.z - 0.95).abs() < 1e-8, "COM z {}", d.com.z);
    for leg in &ROBOT.legs {
        let s = walkmimic_core::kinematics::frame_placement(&MODEL, &d, leg.sole_frame).unwrap();
        assert!(s.translation.vector.z.abs() < 1e-9);
        assert!(
            (s.rotation.matrix() - nalgebra::Matrix3::identity()).norm() < 1e-9,
            "flat sole"
        );
    }
    assert!(
        d.com.x.abs() < 1e-8,
        "COM above the soles' midpoint: {}",
        d.com.x
    );
}

#[test]
fn standing_still_stays_still() {
    for mode in [Mode::Imitation, Mode::Conventional] {
        let mut t = tracker(mode, 0.95);
        let q0 = *t.q();
        let frame = standing_frame(&t);
        stand_for(&mut t, &frame, 2000, &format!("{mode:?}"));
        let drift = t
            .q()
            .iter()
            .zip(&q0)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(drift < 1e-6, "{mode:?}: joints drifted by {drift}");
    }
}

/// The cubic `3s² − 2s³` from 0 to 1 over `s` in [0, 1] (clamped) and
/// its derivative in `s`.
fn smooth(s: f64) -> (f64, f64) {
    let s = s.clamp(0.0, 1.0);
    (3.0 * s * s - 2.0 * s * s * s, 6.0 * s - 6.0 * s * s)
}

/// A step of the left foot: COM shift to the right foot, single support
/// with a lifted swing trajectory, landing, double support.
#[test]
fn one_step_lands_on_the_footprint() {
    for mode in [Mode::Imitation, Mode::Conventional] {
        let mut t = tracker(mode, 0.95);
        let start = standing_frame(&t);
        let fr = start.footprints[0];
        let fl = start.footprints[1];
        let target = Footprint {
            position: [fl.position[0] + 0.15, fl.position[1]],
            yaw: 0.0,
        };
        let dt = 0.001;
        let shift = 1.0; // s
        let single = 0.8;
        let settle = 1.0;
        let knee0 = start.knee[0][0];
        let mut max_slip: f64 = 0.0;
        let mut max_lift: f64 = 0.0;
        let mut min_h: f64 = 1.0;
        let mut cascades = 0;
        let total = ((shift + single + settle) / dt) as usize;
        for k in 0..total {
            let time = k as f64 * dt;
            let mut f = start;
            // COM: to the right foot during the shift, stays there, then to the middle of the new double support
            let mid_end = [
                (fr.position[0] + target.position[0]) / 2.0,
                (fr.position[1] + target.position[1]) / 2.0,
            ];
            let (c, dc) = if time < shift {
                let (b, db) = smooth(time / shift);
                (
                    [
                        start.com[0][0] + b * (fr.position[0] - start.com[0][0]),
                        start.com[0][1] + b * (fr.position[1] - start.com[0][1]),
                    ],
                    [
                        db / shift * (fr.position[0] - start.com[0][0]),
                        db / shift * (fr.position[1] - start.com[0][1]),
                    ],
                )
            } else if time < shift + single {
                (fr.position, [0.0, 0.0])
            } else {
                let (b, db) = smooth((time - shift - single) / 0.6);
                (
                    [
                        fr.position[0] + b * (mid_end[0] - fr.position[0]),
                        fr.position[1] + b * (mid_end[1] - fr.position[1]),
                    ],
                    [
                        db / 0.6 * (mid_end[0] - fr.position[0]),
                        db / 0.6 * (mid_end[1] - fr.position[1]),
                    ],
                )
            };
            f.com = [c, dc, [0.0; 2]];
            f.zmp = c;
            if time >= shift && time < shift + single {
                let s = (time - shift) / single;
                f.support = Support::Single(Side::Right);
                f.phase_elapsed = time - shift;
                f.phase_duration = single;
                f.footprints = [fr, target];
                let (b, db) = smooth(s);
                let z = 0.05 * (std::f64::consts::PI * s).sin();
                let dz = 0.05 * std::f64::consts::PI / single * (std::f64::consts::PI * s).cos();
                f.swing[1] = [
                    [fl.position[0] + 0.15 * b, fl.position[1], z],
                    [0.15 * db / single, 0.0, dz],
                ];
                let bend = 0.6 * (std::f64::consts::PI * s).sin();
                f.knee[1] = [
                    knee0 + bend,
                    0.6 * std::f64::consts::PI / single * (std::f64::consts::PI * s).cos(),
                ];
            } else if time >= shift + single {
                f.support = Support::Double;
                f.phase_elapsed = time - shift - single;
                f.footprints = [fr, target];
            }
            let m = Measurement {
                q: *t.q(),
                zmp: ZmpSource::None,
            };
            let (q, r) = t.step(&f, &m).expect("tick");
            assert!(!r.fallback, "{mode:?} t = {time:.3}: QP {:?}", r.status);
            for (j, qj) in q.iter().enumerate() {
                let l = &MODEL.joints[j].limits;
                assert!(*qj >= l.lower && *qj <= l.upper, "joint {j} within limits");
            }
            let slip = ((r.soles[0][0] - fr.position[0]).powi(2)
                + (r.soles[0][1] - fr.position[1]).powi(2))
            .sqrt();
            max_slip = max_slip.max(slip);
            max_lift = max_lift.max(r.soles[1][2]);
            min_h = min_h.min(r.h[1]);
            cascades += usize::from(r.cascaded);
            if k == total - 1 {
                assert_eq!(r.phases, [FootPhase::Contact, FootPhase::Contact]);
                let err = ((r.soles[1][0] - target.position[0]).powi(2)
                    + (r.soles[1][1] - target.position[1]).powi(2))
                .sqrt();
                assert!(
                    err < 2e-3,
                    "{mode:?}: left foot landed {err} m from its footprint"
                );
                assert!(r.soles[1][2].abs() < 1e-3, "{mode:?}: on the ground");
            }
        }
        assert!(max_slip < 1e-3, "{mode:?}: stance foot slipped {max_slip}");
        eprintln!(
            "{mode:?}: lift {max_lift:.4} m, min h {min_h}, {cascades} cascaded ticks, slip {max_slip:.2e}"
        );
        assert!(
            max_lift > 0.03,
            "{mode:?}: the swing foot lifted only {max_lift} m"
        );
        if mode == Mode::Imitation {
            assert_eq!(min_h, 0.0, "x/z targets switched off in the swing phase");
            assert!(
                cascades > 100,
                "the activation buffer ran the cascade ({cascades} ticks)"
            );
        } else {
            assert_eq!(cascades, 0);
        }
    }
}

/// One tick without a measured ZMP (the reference stands in), which must
/// not fall back.
fn unmeasured_step(t: &mut Tracker, f: &PatternFrame) -> ([f64; NQ], TickReport) {
    let m = Measurement {
        q: *t.q(),
        zmp: ZmpSource::None,
    };
    let (q, r) = t.step(f, &m).expect("tick");
    assert!(!r.fallback, "{:?}", r.status);
    (q, r)
}

/// A knee reference far from the current knee (the tracking saturates at
/// the velocity limit) must not make the commands chatter.
#[test]
fn saturated_knee_tracking_is_smooth() {
    let mut t = tracker(Mode::Imitation, 0.98);
    let mut f = standing_frame(&t);
    f.knee = [[0.10, 0.0], [0.10, 0.0]];
    let mut prev: Option<[f64; NQ]> = None;
    let mut prev_v: Option<[f64; NQ]> = None;
    let mut worst: f64 = 0.0;
    for k in 0..600 {
        let (q, _) = unmeasured_step(&mut t, &f);
        if let Some(p) = prev {
            let v: Vec<f64> = q
                .iter()
                .zip(p.iter())
                .map(|(a, b)| (a - b) / 0.001)
                .collect();
            let v: [f64; NQ] = v.try_into().unwrap();
            if let Some(pv) = prev_v {
                let jump = v
                    .iter()
                    .zip(pv.iter())
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                if k < 20 || jump > 0.5 {
                    eprintln!("tick {k}: knee v {:.3} jump {jump:.3}", v[3]);
                }
                worst = worst.max(jump);
            }
            prev_v = Some(v);
        }
        prev = Some(q);
    }
    assert!(
        worst < 0.5,
        "largest tick-to-tick joint velocity change {worst} rad/s"
    );
}

#[test]
fn the_vertical_com_damping_slows_the_com_not_where_it_goes() {
    // QpParams::w_com_z_velocity: standing with bent knees and asked to
    // stretch them by 0.2 rad at once, the robot rises; damped, it rises
    // more slowly (measured: at most 0.246 m/s free, 0.207 damped with
    // 3 000), to the same height (the damping pulls toward no height)
    const STRETCH: f64 = 0.2;
    let rise = |w: f64| {
        let mut p = TrackerParams::new(0.98);
        p.qp.w_com_z_velocity = w;
        // the knee reference taken over at once
        p.knee_lead_in = 1e-3;
        let mut t = tracker_with(Mode::Imitation, p);
        let mut f = standing_frame(&t);
        for (k, leg) in f.knee.iter_mut().zip(&ROBOT.legs) {
            *k = [t.q()[leg.knee] - STRETCH, 0.0];
        }
        let (mut z, mut fastest) = (None::<f64>, 0.0f64);
        for _ in 0..3000 {
            let (_, r) = unmeasured_step(&mut t, &f);
            if let Some(z0) = z {
                fastest = fastest.max((r.com[2] - z0).abs() / 0.001);
            }
            z = Some(r.com[2]);
        }
        (z.unwrap(), fastest)
    };
    let (z_free, v_free) = rise(0.0);
    let (z_damped, v_damped) = rise(3000.0);
    println!(
        "COM up to {z_free:.4} m at up to {v_free:.3} m/s free, {z_damped:.4} m at {v_damped:.3} m/s damped"
    );
    assert!(v_free > 0.05, "the knees stretch: {v_free} m/s");
    assert!(v_damped < 0.9 * v_free, "{v_damped} vs {v_free} m/s");
    assert!(
        (z_free - z_damped).abs() < 0.001,
        "{z_free} vs {z_damped} m"
    );
}

#[test]
fn a_command_changed_after_the_tracker_is_where_it_continues() {
    // The host's shaper may hold a joint back (acceleration limit); told
    // so, the tracker starts the next tick from what was commanded, and its
    // feedback brings the joint back to the standing pose.
    let mut t = tracker(Mode::Imitation, 0.95);
    let q0 = *t.q();
    let frame = standing_frame(&t);
    let knee = ROBOT.legs[0].knee;
    let mut sent = q0;
    sent[knee] += 0.01;
    sent[0] = f64::NAN; // kept the tracker's
    sent[1] = 1e3; // out of range: clamped into the limits
    t.commanded(&sent);
    assert_eq!(t.q()[knee], q0[knee] + 0.01);
    assert_eq!(t.q()[0], q0[0]);
    assert_eq!(t.q()[1], MODEL.joints[1].limits.upper);
    // the same command again changes nothing
    let before = *t.q();
    t.commanded(&before);
    assert_eq!(*t.q(), before);
    // from there, back to standing
    let mut restored = before;
    restored[1] = q0[1];
    t.commanded(&restored);
    stand_for(&mut t, &frame, 1000, "after the changed command");
    let off = (t.q()[knee] - q0[knee]).abs();
    assert!(off < 1e-3, "knee {off} rad off after 1 s");
}

#[test]
fn a_planned_swing_ramp_outside_its_range_is_refused_by_name() {
    use walkmimic_core::control::ControlError;
    let com_height = 0.92;
    let (base, q) = standing_pose(com_height).expect("standing pose");
    for ramp in [0.0, -0.1, 0.51, f64::NAN] {
        let mut p = TrackerParams::new(com_height);
        p.planned_swing_ramp = ramp;
        match Tracker::new(Mode::Conventional, p, base, q) {
            Err(ControlError::Parameter { name, .. }) => {
                assert_eq!(name, "planned_swing_ramp")
            }
            other => panic!("ramp {ramp}: {:?}", other.err()),
        }
    }
    type Set = fn(&mut TrackerParams);
    let negative: [(&str, Set); 2] = [
        ("planned_swing_height", |p| p.planned_swing_height = -0.01),
        ("lift_off_margin", |p| p.lift_off_margin = -0.01),
    ];
    for (want, set) in negative {
        let mut p = TrackerParams::new(com_height);
        set(&mut p);
        match Tracker::new(Mode::Conventional, p, base, q) {
            Err(ControlError::Parameter { name, .. }) => assert_eq!(name, want),
            other => panic!("{want} negative: {:?}", other.err()),
        }
    }
}

/// A foot the pattern lifts (`TrackerParams::lift_off_wait`): with the
/// measured ZMP still on it, the tracker keeps it on the ground for the
/// wait and then lifts it; with the ZMP on the new support foot
/// (`TrackerParams::lift_off_margin` inside it), or without a measured ZMP
/// (the pattern's reference, on the support foot, stands in), or without
/// a wait (the conventional baseline's on a physical robot), it lifts at
/// once.
#[test]
fn a_lifting_foot_waits_for_the_measured_zmp() {
    let dt = 0.001;
    let wait = TrackerParams::new(0.95).lift_off_wait;
    assert!(wait > 0.01, "a wait to test ({wait} s)");
    // where the sensors put the ZMP from the end of the shift on
    #[derive(Clone, Copy)]
    enum Zmp {
        OnLifting,
        OnSupport,
        /// On the support sole, 5 mm from its front edge.
        SupportToe,
        Unmeasured,
    }
    let toe = ROBOT.legs[0].sole.x_max - 0.005;
    let source = |z: Zmp, f: &PatternFrame| match z {
        Zmp::OnLifting => ZmpSource::Point(f.footprints[1].position),
        Zmp::OnSupport => ZmpSource::Point(f.footprints[0].position),
        Zmp::SupportToe => {
            let (p, yaw) = (f.footprints[0].position, f.footprints[0].yaw);
            ZmpSource::Point([p[0] + toe * yaw.cos(), p[1] + toe * yaw.sin()])
        }
        Zmp::Unmeasured => ZmpSource::None,
    };
    // (mode, wait, margin, the ZMP, ticks the lifting left foot stays in
    // contact)
    let waits = (wait / dt).round() as usize;
    let cases = [
        (
            Mode::Imitation,
            wait,
            0.0,
            Zmp::OnLifting,
            waits,
            "ZMP on the lifting foot",
        ),
        (
            Mode::Imitation,
            wait,
            0.0,
            Zmp::OnSupport,
            0,
            "ZMP on the support foot",
        ),
        (
            Mode::Imitation,
            wait,
            0.0,
            Zmp::SupportToe,
            0,
            "ZMP 5 mm inside the support foot",
        ),
        (
            Mode::Imitation,
            wait,
            0.0,
            Zmp::Unmeasured,
            0,
            "no measured ZMP (the reference, on the support foot, stands in)",
        ),
        (
            Mode::Conventional,
            wait,
            0.01,
            Zmp::OnLifting,
            waits,
            "conventional, ZMP on the lifting foot",
        ),
        (
            Mode::Conventional,
            wait,
            0.01,
            Zmp::SupportToe,
            waits,
            "conventional, ZMP 5 mm inside the support foot, 1 cm asked",
        ),
        (
            Mode::Conventional,
            wait,
            0.01,
            Zmp::OnSupport,
            0,
            "conventional, ZMP on the support foot",
        ),
        (
            Mode::Conventional,
            0.0,
            0.01,
            Zmp::OnLifting,
            0,
            "conventional without a wait, ZMP on the lifting foot",
        ),
    ];
    for (mode, wait, margin, zmp, expected, what) in cases {
        let mut p = TrackerParams::new(0.95);
        p.lift_off_wait = wait;
        p.lift_off_margin = margin;
        let mut t = tracker_with(mode, p);
        let start = standing_frame(&t);
        let fr = start.footprints[0];
        // the COM moves over the right foot in double support (1 s)
        let shift = 1000;
        for k in 0..shift {
            let (b, ds) = smooth(k as f64 / shift as f64);
            let db = ds / (shift as f64 * dt);
            let mut f = start;
            for a in 0..2 {
                f.com[0][a] = start.com[0][a] + b * (fr.position[a] - start.com[0][a]);
                f.com[1][a] = db * (fr.position[a] - start.com[0][a]);
            }
            f.zmp = f.com[0];
            // the sensors report from the last ticks of the shift on (the
            // tracker judges by the last measured ZMP)
            let m = Measurement {
                q: *t.q(),
                zmp: if k + 10 >= shift {
                    source(zmp, &f)
                } else {
                    ZmpSource::None
                },
            };
            let (_, r) = t.step(&f, &m).expect("tick");
            assert!(!r.fallback, "{what}: shift tick {k}: {:?}", r.status);
        }
        // single support on the right foot: the left foot is lifted
        let mut in_contact = Vec::new();
        for k in 0..3 * waits.max(20) {
            let mut f = start;
            f.com = [fr.position, [0.0; 2], [0.0; 2]];
            f.zmp = fr.position;
            f.support = Support::Single(Side::Right);
            f.phase_elapsed = k as f64 * dt;
            f.phase_duration = 0.8;
            let m = Measurement {
                q: *t.q(),
                zmp: source(zmp, &f),
            };
            let (_, r) = t.step(&f, &m).expect("tick");
            assert!(
                !r.fallback,
                "{what}: single support tick {k}: {:?}",
                r.status
            );
            assert_eq!(r.phases[0], FootPhase::Contact, "{what}: the support foot");
            in_contact.push(r.phases[1] == FootPhase::Contact);
        }
        let held = in_contact.iter().take_while(|c| **c).count();
        assert!(
            in_contact[held..].iter().all(|c| !c),
            "{what}: the left foot came back to the ground after lifting"
        );
        assert!(
            held.abs_diff(expected) <= 1,
            "{what}: the left foot stayed {held} ticks in contact, {expected} expected"
        );
    }
}

#[test]
fn the_com_advance_takes_the_pattern_com_ahead() {
    // TrackerParams::com_advance τ: the balance command's COM error is
    // taken against c_d + τ ċ_d (and its velocity ċ_d + τ c̈_d), so with the
    // pattern's COM moving at a steady ċ_d the command grows by K_c τ ċ_d
    use walkmimic_core::control::controller::{
        CONVENTIONAL_LIFT_OFF_MARGIN, CONVENTIONAL_SWING_RAMP, CONVENTIONAL_ZMP_BACK,
        ControllerParams, IMITATION_ZMP_BACK, PHYSICAL_CONVENTIONAL_LIFT_OFF_WAIT,
        PHYSICAL_CONVENTIONAL_SWING_RAMP, PHYSICAL_IMITATION_K_P,
        PHYSICAL_IMITATION_W_COM_Z_VELOCITY, PHYSICAL_IMITATION_ZMP_FILTER,
    };
    use walkmimic_core::control::stabilizer::StabilizerParams;
    use walkmimic_core::control::{
        ControlError, PHYSICAL_COM_ADVANCE, PHYSICAL_CONVENTIONAL_STABILIZER,
        PHYSICAL_IMITATION_STABILIZER,
    };
    let h = 0.95;
    let tau = 0.02;
    let velocity = [0.1, -0.05];
    let u = |advance: f64| {
        let mut p = TrackerParams::new(h);
        p.com_advance = advance;
        let mut t = tracker_with(Mode::Imitation, p);
        let mut frame = standing_frame(&t);
        frame.com[1] = velocity;
        let m = Measurement {
            q: *t.q(),
            zmp: ZmpSource::None,
        };
        t.step(&frame, &m).expect("tick").1.u
    };
    let (u0, u1) = (u(0.0), u(tau));
    let k_c = TrackerParams::new(h).balance.k_c;
    for k in 0..2 {
        let want = k_c * tau * velocity[k];
        assert!(
            ((u1[k] - u0[k]) - want).abs() < 1e-12,
            "axis {k}: u {:.6} -> {:.6}, K_c tau v = {want:.6}",
            u0[k],
            u1[k]
        );
    }
    // out of range, by name
    let (base, q) = standing_pose(h).expect("standing pose");
    for bad in [-0.01, f64::NAN, f64::INFINITY] {
        let mut p = TrackerParams::new(h);
        p.com_advance = bad;
        match Tracker::new(Mode::Imitation, p, base, q) {
            Err(ControlError::Parameter { name, .. }) => assert_eq!(name, "com_advance"),
            other => panic!("com_advance {bad}: {:?}", other.err()),
        }
    }
    // the kinematic plant's defaults take none; a physical robot's
    // imitation takes PHYSICAL_COM_ADVANCE, its conventional baseline
    // none; each its own stabiliser, on, with the standing stiffness and
    // everything else the defaults'
    let default = StabilizerParams::DEFAULT;
    for (mode, want, stab) in [
        (
            Mode::Imitation,
            PHYSICAL_COM_ADVANCE,
            PHYSICAL_IMITATION_STABILIZER,
        ),
        (Mode::Conventional, 0.0, PHYSICAL_CONVENTIONAL_STABILIZER),
    ] {
        let mut p = ControllerParams::new(mode);
        assert_eq!(p.tracker.com_advance, 0.0);
        assert_eq!(p.tracker.stabilizer, default);
        assert!(!p.tracker.stabilizer.enabled);
        p.on_physical_robot();
        let s = p.tracker.stabilizer;
        assert_eq!(p.tracker.com_advance, want, "{mode:?}");
        assert_eq!(s, stab, "{mode:?}");
        assert!(s.enabled);
        assert_eq!(s.check(), Ok(()));
        assert_eq!(
            (s.standing_force_damping, s.standing_torque_damping),
            (
                default.standing_force_damping,
                default.standing_torque_damping
            )
        );
    }
    // the imitation's ZMP feedback on a physical robot, K_c and the lean
    // untouched; the conventional's swing ramp, its ZMP offset kept
    let mut p = ControllerParams::new(Mode::Imitation);
    let kinematic = p.tracker.balance;
    assert_eq!(p.tracker.qp.w_com_z_velocity, 0.0, "as in [P]");
    assert_eq!(p.pattern.zmp.back, IMITATION_ZMP_BACK);
    p.tracker.balance.k_c *= 1.01;
    p.on_physical_robot();
    let b = p.tracker.balance;
    assert_eq!(
        (b.k_p, b.zmp_filter),
        (PHYSICAL_IMITATION_K_P, PHYSICAL_IMITATION_ZMP_FILTER)
    );
    assert_eq!(
        (b.k_c, b.lean_time),
        (kinematic.k_c * 1.01, kinematic.lean_time)
    );
    assert!(b.validate(p.com_height).is_ok());
    assert_eq!(
        p.tracker.qp.w_com_z_velocity,
        PHYSICAL_IMITATION_W_COM_Z_VELOCITY
    );
    let imitation_wait = (p.tracker.lift_off_wait, p.tracker.lift_off_margin);
    assert!(imitation_wait.0 > 0.0 && imitation_wait.1 == 0.0);
    let mut p = ControllerParams::new(Mode::Conventional);
    assert_eq!(
        (p.pattern.zmp.back, p.tracker.planned_swing_ramp),
        (CONVENTIONAL_ZMP_BACK, CONVENTIONAL_SWING_RAMP)
    );
    assert_eq!(
        (p.tracker.lift_off_wait, p.tracker.lift_off_margin),
        (imitation_wait.0, CONVENTIONAL_LIFT_OFF_MARGIN)
    );
    let balance = p.tracker.balance;
    p.on_physical_robot();
    assert_eq!(
        (p.pattern.zmp.back, p.tracker.planned_swing_ramp),
        (CONVENTIONAL_ZMP_BACK, PHYSICAL_CONVENTIONAL_SWING_RAMP)
    );
    assert_eq!(p.tracker.lift_off_wait, PHYSICAL_CONVENTIONAL_LIFT_OFF_WAIT);
    assert_eq!(p.tracker.balance, balance);
}
