//! A short walk on MuJoCo (the built-in human, 6 s, the conventional
//! controller: its take-over from the initial hold is smooth), small enough
//! for CI:
//! the MuJoCo backend as the controller sees it, whatever the walking
//! quality of the controller (the walking requirements are in
//! `mujoco_walk.rs`):
//! * the run goes to its end (and on after a fall, if there is one);
//! * the controller's measured ZMP, from the simulated ankle F/T sensors
//!   through `zmp_from_wrenches` with its own sole estimate, matches the
//!   ZMP of the same sensors at the true sole positions until the first
//!   lift-off (after it, foot slip moves the controller's world);
//! * the sensor ZMP matches the centre of pressure of MuJoCo's contact
//!   forces (foot-inertia error only) while the soles carry load;
//! * the report's physics files and the snapshot strip are written;
//! * a hard shove is detected as a fall, with its time and reason
//!   (standing quietly, nothing falls and no servo reaches its effort
//!   limit).
//!
//! `cargo test -p walkmimic-tests --features mujoco --test mujoco_ci`
//! after `bash host/mujoco-setup.sh`; the snapshots need EGL with an OpenGL
//! driver (Debian: libegl1, libegl-mesa0, libgl1-mesa-dri).
mod mujoco_common;
use mujoco_common::mujoco;
use walkmimic::builtin::{self, GaitParams, standing};
use walkmimic::mujoco::Push;
use walkmimic::mujoco::report::{self, run_one};
use walkmimic::mujoco::run::{PhysicsOptions, zmp_error_rms_until};
use walkmimic::sim::{SimOptions, run_in_thread};
use walkmimic_core::control::imitation::Mode;

fn short_walk() -> walkmimic::recording::Recording {
    builtin::generate(&GaitParams {
        duration: 6.0,
        ..GaitParams::default()
    })
    .expect("built-in human")
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

#[test]
fn a_short_walk_on_mujoco_through_the_joint_interface() {
    let rec = short_walk();
    let span = rec.samples.last().unwrap().time - rec.samples[0].time;
    let dir = walkmimic_tests::ScratchDir::new("mujoco-ci");
    let d2 = dir.path().to_path_buf();
    let (run, physics) = run_in_thread(move || {
        let o = SimOptions::new(Mode::Conventional);
        run_one(&rec, &o, &PhysicsOptions::default(), Some(&d2), |_| {}).expect("MuJoCo run")
    });
    let ticks = &run.result.ticks;
    let o = SimOptions::new(Mode::Conventional);
    assert_eq!(
        ticks.len(),
        ((span + o.tail + PhysicsOptions::default().rest) / o.controller.tracker.qp.dt).ceil()
            as usize,
        "the run must go to its end (and stand on for the rest)"
    );
    assert_eq!(physics.ticks.len(), ticks.len());
    let fall_t = physics
        .metrics
        .fall
        .as_ref()
        .map_or(f64::INFINITY, |f| f.time);
    eprintln!(
        "short walk: fall {:?}; {}",
        physics.metrics.fall,
        report::table(std::slice::from_ref(&physics))
    );
    // the controller's ZMP is the sensors' ZMP
    let mut compared = 0;
    let mut worst: f64 = 0.0;
    let mut cop_worst = Vec::new();
    let mut stepped = false;
    // tick k's controller read the state left by tick k-1's physics
    for (rec, p) in ticks.iter().skip(1).zip(&physics.ticks) {
        if p.t >= fall_t - 0.2 {
            break;
        }
        // until the first lift-off the feet are where the controller
        // believes them (after it, foot slip shifts its world)
        let both_down = p.normal_force.iter().all(|&f| f > 100.0);
        stepped |= rec.walking && !both_down;
        if rec.walking && !stepped && p.zmp_sensor[0].is_finite() {
            worst = worst.max(dist(rec.zmp_measured, p.zmp_sensor));
            compared += 1;
        }
        if p.normal_force[0] + p.normal_force[1] > 200.0 && p.cop[0].is_finite() {
            cop_worst.push(dist(p.zmp_sensor, p.cop));
        }
    }
    // the ZMP error over a span is the run's own over all of it
    let fall = physics.metrics.fall.as_ref();
    let all = physics.metrics.zmp_error_rms;
    let until = zmp_error_rms_until(&physics.ticks, fall, f64::INFINITY);
    assert!((all - until).abs() <= 1e-12 * all, "{all} vs {until}");
    assert!(zmp_error_rms_until(&physics.ticks, fall, 0.0).is_nan());
    eprintln!("controller vs sensor ZMP: {compared} ticks, worst {worst:.5} m");
    assert!(compared > 500, "only {compared} ticks with both feet down");
    assert!(
        worst < 0.002,
        "the controller's measured ZMP is {worst:.4} m from the sensor ZMP at the true soles"
    );
    cop_worst.sort_by(f64::total_cmp);
    let p95 = cop_worst[cop_worst.len() * 95 / 100];
    eprintln!("sensor ZMP vs centre of pressure: p95 {p95:.5} m");
    assert!(
        p95 < 0.01,
        "sensor ZMP vs contact centre of pressure: 95th percentile {p95:.4} m"
    );
    // the report
    let files = report::write(dir.path(), std::slice::from_ref(&physics)).expect("physics report");
    for name in ["physics.json", "physics.csv", "model.xml"] {
        assert!(
            files.iter().any(|f| f.ends_with(name)) && dir.join(name).is_file(),
            "{name} not written"
        );
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("physics.json")).unwrap()).unwrap();
    for key in [
        "fell",
        "zmp_margin_min_steady_m",
        "zmp_outside_ticks",
        "cop_outside_ticks",
        "zmp_error_rms_m",
        "normal_force_max_n",
        "stance_slip_max_m",
        "effort_saturated_share",
        "effort_saturated_share_by_joint",
        "physics_us_per_tick",
    ] {
        assert!(
            json["conventional"].get(key).is_some(),
            "physics.json lacks {key}"
        );
    }
    let strip = physics
        .snapshots
        .as_ref()
        .unwrap_or_else(|e| panic!("no snapshot strip: {e}"));
    let png = std::fs::read(strip).expect("read the strip");
    assert_eq!(&png[1..4], b"PNG");
    let width = u32::from_be_bytes([png[16], png[17], png[18], png[19]]);
    let height = u32::from_be_bytes([png[20], png[21], png[22], png[23]]);
    assert_eq!((width, height), (8 * 320, 480));
}

#[test]
fn a_hard_shove_is_a_fall() {
    let rec = standing(5.0).expect("standing recording");
    let push = Push::shove(3.0, 0.1, [0.0, 1500.0, 0.0]);
    let run = mujoco(
        &rec,
        Mode::Conventional,
        PhysicsOptions {
            push: Some(push),
            ..PhysicsOptions::default()
        },
    );
    let fall = run
        .metrics
        .fall
        .as_ref()
        .expect("a 150 N s shove must topple TORO");
    assert!(
        fall.time > 3.0 && fall.time < 6.0,
        "fall at {} s",
        fall.time
    );
    // and nothing falls, nor strains a servo, without the shove
    let quiet = mujoco(&rec, Mode::Conventional, PhysicsOptions::default());
    assert!(quiet.metrics.fall.is_none(), "{:?}", quiet.metrics.fall);
    let q = &quiet.metrics;
    assert!(q.walking_ticks > 4000, "{} walking ticks", q.walking_ticks);
    assert_eq!(
        q.effort_saturated_any_ticks, 0,
        "standing quietly, a servo reached its effort limit ({:?} ticks per joint)",
        q.effort_saturated_ticks
    );
}

#[test]
fn run_options_out_of_range_are_refused_by_name() {
    use walkmimic::mujoco::run::simulate_mujoco;
    use walkmimic::sim::SimError;
    let rec = standing(1.0).expect("standing recording");
    let push = Push::shove(0.5, 0.1, [0.0, f64::NAN, 0.0]);
    let cases = [
        (
            PhysicsOptions {
                rest: -1.0,
                ..PhysicsOptions::default()
            },
            "rest",
        ),
        (
            PhysicsOptions {
                support_change_window: f64::INFINITY,
                ..PhysicsOptions::default()
            },
            "support_change_window",
        ),
        (
            PhysicsOptions {
                push: Some(push),
                ..PhysicsOptions::default()
            },
            "push.force.y",
        ),
        (
            PhysicsOptions {
                push: Some(Push {
                    duration: -0.1,
                    ..push
                }),
                ..PhysicsOptions::default()
            },
            "push.duration",
        ),
    ];
    for (physics, expected) in cases {
        let options = SimOptions::new(Mode::Imitation);
        let err = run_in_thread({
            let rec = rec.clone();
            move || simulate_mujoco(&rec, &options, &physics, |_, _| {}).err()
        });
        match err {
            Some(SimError::BadOption { name, .. }) => assert_eq!(name, expected),
            other => panic!("{expected}: {other:?}"),
        }
    }
}

#[test]
fn slip_is_measured_at_the_contacts() {
    // A sideways push (30 N s) on a slippery floor (sliding friction 0.05)
    // slides the flat feet: the slip at the contacts sees it, as much as
    // the soles' travel. On the default floor the same push slides the
    // feet less than a fifth of that (MuJoCo's soft contacts creep a
    // little).
    let rec = standing(4.0).expect("standing recording");
    let push = Push::shove(2.0, 0.3, [0.0, 100.0, 0.0]);
    let run_on = |sliding: f64| {
        let mut physics = PhysicsOptions {
            push: Some(push),
            ..PhysicsOptions::default()
        };
        physics.physics.friction[0] = sliding;
        mujoco(&rec, Mode::Conventional, physics).metrics
    };
    let ice = run_on(0.05);
    let floor = run_on(PhysicsOptions::default().physics.friction[0]);
    for (n, m) in [("ice", &ice), ("floor", &floor)] {
        eprintln!(
            "{n}: slip {:.4} / {:.4} m, sole travel {:.4} / {:.4} m, fall {:?}",
            m.slip_max[0], m.slip_max[1], m.sole_travel_max[0], m.sole_travel_max[1], m.fall
        );
    }
    let travel =
        |m: &walkmimic::mujoco::run::PhysicsMetrics| m.sole_travel_max[0].max(m.sole_travel_max[1]);
    assert!(ice.slip() > 0.01, "slip on ice {} m", ice.slip());
    assert!(
        (ice.slip() - travel(&ice)).abs() < 0.25 * travel(&ice),
        "a foot sliding flat: slip {} m, sole travel {} m",
        ice.slip(),
        travel(&ice)
    );
    assert!(
        floor.slip() < 0.2 * ice.slip(),
        "slip on the floor {} m, on ice {} m",
        floor.slip(),
        ice.slip()
    );
}

#[test]
fn the_servo_velocity_feedforward_is_a_fraction() {
    use walkmimic::mujoco::model::{ModelError, PhysicsParams};
    assert_eq!(PhysicsParams::default().velocity_feedforward, 0.85);
    for f in [0.0, 0.5, 1.0] {
        let p = PhysicsParams {
            velocity_feedforward: f,
            ..PhysicsParams::default()
        };
        assert_eq!(p.validate(), Ok(()), "{f}");
    }
    for f in [-0.1, 1.5, f64::NAN, f64::INFINITY] {
        let p = PhysicsParams {
            velocity_feedforward: f,
            ..PhysicsParams::default()
        };
        match p.validate() {
            Err(ModelError::Parameter { name, value }) => {
                assert!(name.starts_with("velocity_feedforward"), "{name}");
                assert!(value.to_bits() == f.to_bits(), "{value} for {f}");
            }
            other => panic!("{f}: {other:?}"),
        }
    }
}

#[test]
fn the_servo_velocity_feedforward_takes_out_the_servo_lag() {
    // The plain PD servo lags a moving command by kv / kp = 25 ms; with
    // the full feed-forward the knees follow their commands more closely.
    use walkmimic::mujoco::model::PhysicsParams;
    use walkmimic_core::robot::ROBOT;
    let rec = short_walk();
    let knee_lag = |f: f64| {
        let physics = PhysicsOptions {
            physics: PhysicsParams {
                velocity_feedforward: f,
                ..PhysicsParams::default()
            },
            frame_interval: 0,
            ..PhysicsOptions::default()
        };
        let r = mujoco(&rec, Mode::Imitation, physics);
        let end = r.metrics.fall.as_ref().map_or(f64::INFINITY, |f| f.time);
        let (mut sum, mut n) = (0.0, 0usize);
        for (t, p) in r.result.ticks.iter().zip(&r.ticks) {
            if !t.walking || p.t >= end {
                continue;
            }
            for (leg, knee) in ROBOT.legs.iter().zip(p.knee) {
                sum += (t.q[leg.knee] - knee).powi(2);
                n += 1;
            }
        }
        assert!(n > 2000, "{n} knee samples with feed-forward {f}");
        (sum / n as f64).sqrt()
    };
    let (plain, fed) = (knee_lag(0.0), knee_lag(1.0));
    eprintln!("knee command - measured rms: plain PD {plain:.4} rad, feed-forward {fed:.4} rad");
    assert!(
        fed < 0.5 * plain,
        "feed-forward {fed:.4} rad against the plain servo's {plain:.4} rad"
    );
}
