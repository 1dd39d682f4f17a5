//! The MuJoCo part of a report: `walkmimic sim --physics mujoco` and
//! `walkmimic demo` add to the report directory
//! * `physics.json`: per controller the physics metrics of
//!   [`super::run::PhysicsMetrics`] (fall, ZMP against the support polygon,
//!   ZMP error, contact forces, friction use, foot slip, measured knee μ,
//!   drift, largest pelvis roll/pitch, physics cost per tick) and the
//!   physics settings;
//! * `physics.csv`: per tick and controller the sensor ZMP, the centre of
//!   pressure, the reference ZMP, the margins, the normal force per sole,
//!   the sole positions, pelvis position and roll/pitch (IMU), COM and
//!   measured knees, and how many leg servos are at their effort limit;
//! * `snapshots_<controller>.png`: a strip of offscreen snapshots of the
//!   walking robot (\[P\] Fig. 5), when an OpenGL context can be had;
//! * `model.xml`: the generated MJCF.
use super::render;
use super::run::{PhysicsOptions, PhysicsRun, simulate_mujoco};
use crate::recording::Recording;
use crate::report::{Run, mode_name};
use crate::sim::{SimError, SimOptions, TickRecord};
use serde_json::{Value, json};
use std::io::Write;
use std::path::{Path, PathBuf};

/// A finished MuJoCo run as the report keeps it (the robot itself stays in
/// the simulation thread).
pub struct PhysicsReport {
    /// The controller.
    pub mode: walkmimic_core::control::imitation::Mode,
    /// Knee μ of the commanded knees (the runner's metric).
    pub knee_mu_commanded: f64,
    /// The controller's own tick (ns): median, p99, max.
    pub controller_tick_ns: [u64; 3],
    /// The physics metrics.
    pub metrics: super::run::PhysicsMetrics,
    /// The physics time series.
    pub ticks: Vec<super::run::PhysicsTick>,
    /// The snapshot strip written (or why not).
    pub snapshots: Result<PathBuf, String>,
    /// The MJCF.
    pub mjcf: String,
    /// The settings.
    pub options: PhysicsOptions,
}

/// Runs one controller on MuJoCo (on a simulation thread), renders its
/// snapshot strip into `dir` (when given) and returns the report's parts:
/// the common [`Run`] (metrics.json, timeseries.csv, plots; its "plant"
/// ZMP is the sensor ZMP, its plant COM MuJoCo's) and the physics.
/// `tick` sees every tick (progress).
pub fn run_one(
    recording: &Recording,
    options: &SimOptions,
    physics: &PhysicsOptions,
    dir: Option<&Path>,
    mut tick: impl FnMut(&TickRecord),
) -> Result<(Run, PhysicsReport), SimError> {
    let run: PhysicsRun = simulate_mujoco(recording, options, physics, |rec, _| tick(rec))?;
    let zmp_plant = run.ticks.iter().map(|t| t.zmp_sensor).collect();
    let com_plant = run.ticks.iter().map(|t| t.com).collect();
    let name = mode_name(options.controller.mode);
    let snapshots = match dir {
        None => Err("no report directory".to_string()),
        Some(dir) => {
            let path = dir.join(format!("snapshots_{name}.png"));
            let walking: Vec<f64> = run
                .result
                .ticks
                .iter()
                .filter(|t| t.walking)
                .map(|t| t.t)
                .collect();
            let t0 = walking.first().copied().unwrap_or(0.0);
            let t_end = run
                .metrics
                .fall
                .as_ref()
                .map(|f| f.time + 0.5)
                .or_else(|| walking.last().copied())
                .unwrap_or(0.0);
            std::fs::create_dir_all(dir)
                .map_err(|e| format!("{}: {e}", dir.display()))
                .and_then(|_| {
                    render::snapshot_strip(&run.robot, &path, t0, t_end, 8)
                        .map(|_| path.clone())
                        .map_err(|e| e.to_string())
                })
        }
    };
    let report = PhysicsReport {
        mode: options.controller.mode,
        knee_mu_commanded: run.result.metrics.knee_mu(),
        controller_tick_ns: run.result.tick_ns,
        metrics: run.metrics,
        ticks: run.ticks,
        snapshots,
        mjcf: run.robot.mjcf().xml.clone(),
        options: *physics,
    };
    Ok((
        Run {
            result: run.result,
            zmp_plant,
            com_plant,
        },
        report,
    ))
}

fn num(x: f64) -> Value {
    if x.is_finite() { json!(x) } else { Value::Null }
}

/// The physics metrics of one controller as JSON.
pub fn physics_json(r: &PhysicsReport) -> Value {
    let m = &r.metrics;
    let p = &r.options.physics;
    json!({
        "fell": m.fall.is_some(),
        "fall_time_s": m.fall.as_ref().map(|f| num(f.time)).unwrap_or(Value::Null),
        "fall_reason": m.fall.as_ref().map(|f| json!(f.reason.to_string())).unwrap_or(Value::Null),
        "zmp_margin_min_steady_m": num(m.zmp_margin_min_steady),
        "zmp_margin_min_steady_time_s": num(m.zmp_margin_min_steady_t),
        "zmp_margin_min_m": num(m.zmp_margin_min),
        "zmp_outside_ticks": m.zmp_outside_ticks,
        "cop_outside_ticks": m.cop_outside_ticks,
        "zmp_margin_loaded_min_m": num(m.zmp_margin_loaded_min),
        "support_change_window_s": r.options.support_change_window,
        "zmp_error_rms_m": num(m.zmp_error_rms),
        "zmp_error_max_m": num(m.zmp_error_max),
        "normal_force_max_n": [num(m.normal_force_max[0]), num(m.normal_force_max[1])],
        "friction_use_max": [num(m.friction_use_max[0]), num(m.friction_use_max[1])],
        "stance_slip_max_m": [num(m.slip_max[0]), num(m.slip_max[1])],
        "sole_travel_max_m": [num(m.sole_travel_max[0]), num(m.sole_travel_max[1])],
        "knee_mu_measured": num(m.knee.knee_mu()),
        "knee_mu_commanded": num(r.knee_mu_commanded),
        "com_drift_max_m": num(m.com_drift_max),
        "pelvis_drift_max_m": num(m.pelvis_drift_max),
        "pelvis_roll_pitch_max_rad": [num(m.pelvis_tilt_max[0]), num(m.pelvis_tilt_max[1])],
        "sole_drift_max_m": num(m.sole_drift_max),
        "effort_saturated_share": num(m.effort_saturated_share()),
        "effort_saturated_share_by_joint": walkmimic_core::robot::MODEL
            .joints
            .iter()
            .enumerate()
            .map(|(j, joint)| (joint.name.to_string(), num(m.effort_saturated_share_of(j))))
            .collect::<serde_json::Map<_, _>>(),
        "physics_us_per_tick": {
            "p50": m.step_ns[0] as f64 / 1e3,
            "p99": m.step_ns[1] as f64 / 1e3,
            "max": m.step_ns[2] as f64 / 1e3,
        },
        "controller_tick_us": {
            "p50": r.controller_tick_ns[0] as f64 / 1e3,
            "p99": r.controller_tick_ns[1] as f64 / 1e3,
            "max": r.controller_tick_ns[2] as f64 / 1e3,
        },
        "balance_feedback": r.options.zmp_feedback,
        "push": r.options.push.map(|p| json!({
            "start_s": p.start, "duration_s": p.duration, "force_n": p.force, "impulse_ns": p.impulse(),
        })).unwrap_or(Value::Null),
        "snapshots": match &r.snapshots {
            Ok(p) => json!(p.file_name().map(|n| n.to_string_lossy().into_owned())),
            Err(e) => json!({"error": e}),
        },
        "physics": {
            "timestep_s": p.timestep,
            "substeps_per_tick": m.substeps,
            "servo_kp": p.gains.iter().map(|g| g.kp).collect::<Vec<_>>(),
            "servo_kv": p.gains.iter().map(|g| g.kv).collect::<Vec<_>>(),
            "servo_velocity_feedforward": p.velocity_feedforward,
            "armature": p.armature,
            "joint_damping": p.joint_damping,
            "friction": p.friction,
            "sole_thickness_m": p.sole_thickness,
            "contact_solref": p.solref,
        },
    })
}

/// Writes `physics.json`, `physics.csv`, `model.xml` into `dir`; returns
/// the files written (with the snapshot strips).
pub fn write(dir: &Path, runs: &[PhysicsReport]) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut files = Vec::new();
    let mut obj = serde_json::Map::new();
    for r in runs {
        obj.insert(mode_name(r.mode).to_string(), physics_json(r));
    }
    let path = dir.join("physics.json");
    let text = serde_json::to_string_pretty(&Value::Object(obj)).map_err(|e| e.to_string())?;
    std::fs::write(&path, text + "\n").map_err(|e| format!("{}: {e}", path.display()))?;
    files.push(path);
    let path = dir.join("physics.csv");
    let f = std::fs::File::create(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut w = std::io::BufWriter::new(f);
    let io = |e: std::io::Error| format!("physics.csv: {e}");
    writeln!(
        w,
        "controller,t,zmp_sensor_x,zmp_sensor_y,cop_x,cop_y,zmp_ref_x,zmp_ref_y,margin_planned,\
         margin_loaded,fz_right,fz_left,sole_right_x,sole_right_y,sole_right_z,sole_left_x,\
         sole_left_y,sole_left_z,pelvis_x,pelvis_y,pelvis_z,pelvis_roll,pelvis_pitch,com_x,com_y,com_z,\
         knee_right,knee_left,effort_saturated,physics_ns"
    )
    .map_err(io)?;
    for r in runs {
        let name = mode_name(r.mode);
        for t in &r.ticks {
            writeln!(
                w,
                "{name},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                t.t,
                t.zmp_sensor[0],
                t.zmp_sensor[1],
                t.cop[0],
                t.cop[1],
                t.zmp_ref[0],
                t.zmp_ref[1],
                t.margin_planned,
                t.margin_loaded,
                t.normal_force[0],
                t.normal_force[1],
                t.sole[0][0],
                t.sole[0][1],
                t.sole[0][2],
                t.sole[1][0],
                t.sole[1][1],
                t.sole[1][2],
                t.pelvis[0],
                t.pelvis[1],
                t.pelvis[2],
                t.pelvis_tilt[0],
                t.pelvis_tilt[1],
                t.com[0],
                t.com[1],
                t.com[2],
                t.knee[0],
                t.knee[1],
                t.effort_saturated,
                t.step_ns
            )
            .map_err(io)?;
        }
    }
    w.flush().map_err(io)?;
    files.push(path);
    if let Some(r) = runs.first() {
        let path = dir.join("model.xml");
        std::fs::write(&path, &r.mjcf).map_err(|e| format!("{}: {e}", path.display()))?;
        files.push(path);
    }
    for r in runs {
        if let Ok(p) = &r.snapshots {
            files.push(p.clone());
        }
    }
    Ok(files)
}

/// The physics rows of the summary table (one column per controller).
pub fn table(runs: &[PhysicsReport]) -> String {
    let mut s = String::new();
    let row = |s: &mut String, label: &str, f: &dyn Fn(&PhysicsReport) -> String| {
        s.push_str(&format!("{label:<40}"));
        for r in runs {
            s.push_str(&format!(" {:>20}", f(r)));
        }
        s.push('\n');
    };
    let g = |x: f64, p: usize| {
        if x.is_finite() {
            format!("{x:.p$}")
        } else {
            "-".into()
        }
    };
    s.push_str(&format!("{:<40}", "MuJoCo physics"));
    for r in runs {
        s.push_str(&format!(" {:>20}", mode_name(r.mode)));
    }
    s.push('\n');
    row(&mut s, "fell", &|r| {
        r.metrics
            .fall
            .as_ref()
            .map(|f| format!("at {:.2} s", f.time))
            .unwrap_or_else(|| "no".into())
    });
    row(&mut s, "ZMP margin min, steady (m)", &|r| {
        g(r.metrics.zmp_margin_min_steady, 4)
    });
    row(&mut s, "ticks outside, sensor ZMP / CoP", &|r| {
        let m = &r.metrics;
        format!("{} / {}", m.zmp_outside_ticks, m.cop_outside_ticks)
    });
    row(&mut s, "ZMP error rms / max (m)", &|r| {
        format!(
            "{} / {}",
            g(r.metrics.zmp_error_rms, 3),
            g(r.metrics.zmp_error_max, 3)
        )
    });
    row(&mut s, "normal force max R / L (N)", &|r| {
        format!(
            "{:.0} / {:.0}",
            r.metrics.normal_force_max[0], r.metrics.normal_force_max[1]
        )
    });
    row(&mut s, "friction use max R / L", &|r| {
        format!(
            "{:.2} / {:.2}",
            r.metrics.friction_use_max[0], r.metrics.friction_use_max[1]
        )
    });
    row(&mut s, "stance slip max (m)", &|r| g(r.metrics.slip(), 4));
    row(&mut s, "sole travel max (m)", &|r| {
        g(
            r.metrics.sole_travel_max[0].max(r.metrics.sole_travel_max[1]),
            4,
        )
    });
    row(&mut s, "knee mu measured (rad)", &|r| {
        g(r.metrics.knee.knee_mu(), 4)
    });
    row(&mut s, "servos at effort limit (% walking)", &|r| {
        g(100.0 * r.metrics.effort_saturated_share(), 1)
    });
    row(&mut s, "physics per tick p50 / p99 (us)", &|r| {
        format!(
            "{:.1} / {:.1}",
            r.metrics.step_ns[0] as f64 / 1e3,
            r.metrics.step_ns[1] as f64 / 1e3
        )
    });
    row(&mut s, "snapshots", &|r| match &r.snapshots {
        Ok(p) => p
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        Err(_) => "none".into(),
    });
    for r in runs {
        if let Err(e) = &r.snapshots {
            s.push_str(&format!("({} snapshots: {e})\n", mode_name(r.mode)));
        }
        if let Some(f) = &r.metrics.fall {
            s.push_str(&format!(
                "({} fell at {:.3} s: {}; its physics metrics stop there)\n",
                mode_name(r.mode),
                f.time,
                f.reason
            ));
        }
    }
    s
}
