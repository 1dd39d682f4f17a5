//! Shared helpers of the MuJoCo tests (`tests/tests/mujoco_*.rs`).
#![allow(dead_code)]
use walkmimic::mujoco::run::{PhysicsOptions, PhysicsRun, simulate_mujoco};
use walkmimic::recording::Recording;
use walkmimic::sim::{SimOptions, SimResult, run_in_thread, simulate};
use walkmimic_core::control::imitation::Mode;

/// Both controllers.
pub const MODES: [Mode; 2] = [Mode::Imitation, Mode::Conventional];

/// The controller's name.
pub fn name(mode: Mode) -> &'static str {
    match mode {
        Mode::Imitation => "imitation",
        Mode::Conventional => "conventional",
    }
}

/// `recording` through `mode` on MuJoCo.
pub fn mujoco(recording: &Recording, mode: Mode, physics: PhysicsOptions) -> PhysicsRun {
    mujoco_with(recording, SimOptions::new(mode), physics)
}

/// `recording` with `options` on MuJoCo.
pub fn mujoco_with(
    recording: &Recording,
    options: SimOptions,
    physics: PhysicsOptions,
) -> PhysicsRun {
    let rec = recording.clone();
    run_in_thread(move || simulate_mujoco(&rec, &options, &physics, |_, _| {}).expect("MuJoCo run"))
}

/// `recording` through `mode` on the kinematic plant.
pub fn kinematic(recording: &Recording, mode: Mode) -> SimResult {
    let rec = recording.clone();
    run_in_thread(move || simulate(&rec, &SimOptions::new(mode)).expect("kinematic run"))
}

/// One line of the physics metrics.
pub fn summary(run: &PhysicsRun) -> String {
    let m = &run.metrics;
    format!(
        "fall {}; ZMP margin steady {:.4} m (at {:.2} s, {} ticks outside; true CoP {} ticks), all {:.4} m, loaded soles {:.4} m; \
         ZMP error rms {:.4} m max {:.4} m; slip {:.4} / {:.4} m (sole travel {:.4} / {:.4} m); normal force max {:.0} / {:.0} N; \
         friction use {:.2} / {:.2}; knee mu (measured) {:.4} rad; drift COM {:.4} pelvis {:.4} soles {:.4} m; \
         pelvis roll/pitch max {:.2} / {:.2} deg; servos at effort limit {:.1} % of walking ticks; physics per tick p50 {:.1} us",
        m.fall
            .as_ref()
            .map(|f| format!("at {:.3} s ({})", f.time, f.reason))
            .unwrap_or_else(|| "none".into()),
        m.zmp_margin_min_steady,
        m.zmp_margin_min_steady_t,
        m.zmp_outside_ticks,
        m.cop_outside_ticks,
        m.zmp_margin_min,
        m.zmp_margin_loaded_min,
        m.zmp_error_rms,
        m.zmp_error_max,
        m.slip_max[0],
        m.slip_max[1],
        m.sole_travel_max[0],
        m.sole_travel_max[1],
        m.normal_force_max[0],
        m.normal_force_max[1],
        m.friction_use_max[0],
        m.friction_use_max[1],
        m.knee.knee_mu(),
        m.com_drift_max,
        m.pelvis_drift_max,
        m.sole_drift_max,
        m.pelvis_tilt_max[0].to_degrees(),
        m.pelvis_tilt_max[1].to_degrees(),
        100.0 * m.effort_saturated_share(),
        m.step_ns[0] as f64 / 1e3,
    )
}
