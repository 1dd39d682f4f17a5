//! TORO stands still on MuJoCo for 10 s, balanced by its own foot sensors,
//! with both controllers: no fall, the whole-body COM and the soles
//! drift less than 1 cm, and the pelvis tilts less than 1 degree. (The pelvis moves too when the imitation
//! controller takes over and straightens the knees — a posture change, not
//! a drift; it is printed with the other physics metrics.)
//!
//! Run with `cargo test -p walkmimic-tests --features mujoco --test mujoco_stand`
//! after `bash host/mujoco-setup.sh`.
mod mujoco_common;
use mujoco_common::{MODES, mujoco, name, summary};
use walkmimic::builtin::standing;
use walkmimic::mujoco::run::PhysicsOptions;

#[test]
fn stands_still_for_10_s_without_drifting() {
    // 10 s of a standing human (plus the runner's tail)
    let rec = standing(10.0).expect("standing recording");
    let mut failures = Vec::new();
    for mode in MODES {
        let run = mujoco(&rec, mode, PhysicsOptions::default());
        let m = &run.metrics;
        let line = summary(&run);
        eprintln!("{}: {line}", name(mode));
        let end = run.ticks.last().map(|t| t.t).unwrap_or(0.0);
        assert!(end >= 10.0, "{}: the run ended at {end} s", name(mode));
        if let Some(f) = &m.fall {
            failures.push(format!(
                "{}: fell at {:.3} s ({})",
                name(mode),
                f.time,
                f.reason
            ));
        }
        if m.com_drift_max >= 0.01 {
            failures.push(format!(
                "{}: the COM drifted {:.4} m",
                name(mode),
                m.com_drift_max
            ));
        }
        // the body stays upright (the IMU): a sole rolling onto its edge
        // would tilt the whole robot
        let tilt = m.pelvis_tilt_max[0].max(m.pelvis_tilt_max[1]);
        if tilt >= 1f64.to_radians() {
            failures.push(format!(
                "{}: the pelvis tilted {:.2} deg",
                name(mode),
                tilt.to_degrees()
            ));
        }
        // on both feet the ZMP, sensed and true, stays inside them
        if m.zmp_outside_ticks > 0 || m.cop_outside_ticks > 0 {
            failures.push(format!(
                "{}: {} ticks with the sensor ZMP and {} with the true centre of pressure outside the feet",
                name(mode),
                m.zmp_outside_ticks,
                m.cop_outside_ticks
            ));
        }
        if m.sole_drift_max >= 0.01 {
            failures.push(format!(
                "{}: a sole drifted {:.4} m",
                name(mode),
                m.sole_drift_max
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
