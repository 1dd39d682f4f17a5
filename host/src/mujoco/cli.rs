//! `walkmimic sim --physics mujoco` (and `walkmimic demo` with MuJoCo):
//! the controllers drive MuJoCo; the report holds the common files
//! (metrics.json, timeseries.csv, plots — the "plant" ZMP there is the
//! sensor ZMP) and the physics files of [`super::report`].
use super::Push;
use super::report::{self, PhysicsReport};
use super::run::PhysicsOptions;
use crate::cli::sim::Job;
use crate::recording::Recording;
use crate::report::{self as common, Run, RunInfo, mode_name};
use crate::sim::{SimError, SimOptions, run_in_thread};
use std::path::PathBuf;

/// Runs `options` (one per controller) on MuJoCo, writes and prints the
/// report as `job` asks.
pub fn execute(
    job: &Job,
    recording: Recording,
    input: String,
    options: Vec<SimOptions>,
) -> Result<(), Box<dyn std::error::Error>> {
    if job.plant.zmp_noise != 0.0 || job.plant.zmp_delay_ms != 0 {
        return Err(
            "--zmp-noise and --zmp-delay-ms shape the kinematic plant's ZMP; on MuJoCo the ZMP \
             comes from the simulated foot force/torque sensors"
                .into(),
        );
    }
    let physics = PhysicsOptions {
        push: job
            .plant
            .push
            .map(|[start, duration, fx, fy]| Push::shove(start, duration, [fx, fy, 0.0])),
        zmp_feedback: !job.plant.no_balance_feedback,
        ..PhysicsOptions::default()
    };
    physics.check()?;
    let dir = job.report.clone();
    let quiet = job.json;
    let results = run_in_thread(move || -> Result<Vec<(Run, PhysicsReport)>, SimError> {
        options
            .iter()
            .map(|o| {
                let start = std::time::Instant::now();
                let r = report::run_one(&recording, o, &physics, dir.as_deref(), |_| {})?;
                if !quiet {
                    eprintln!(
                        "{}: {:.1} s simulated on MuJoCo in {:.1} s",
                        mode_name(o.controller.mode),
                        r.1.ticks.last().map(|t| t.t).unwrap_or(0.0),
                        start.elapsed().as_secs_f64()
                    );
                }
                Ok(r)
            })
            .collect()
    })?;
    let (runs, physics): (Vec<Run>, Vec<PhysicsReport>) = results.into_iter().unzip();
    let info = RunInfo {
        input,
        zmp_noise_m: 0.0,
        zmp_delay_ms: 0.0,
    };
    let mut files: Vec<PathBuf> = Vec::new();
    if let Some(dir) = &job.report {
        files.extend(common::write_report(dir, &runs, &info)?);
        files.extend(report::write(dir, &physics)?);
    }
    if job.json {
        let mut summary = common::summary_json(&runs, &info);
        let mut p = serde_json::Map::new();
        for r in &physics {
            p.insert(mode_name(r.mode).to_string(), report::physics_json(r));
        }
        if let serde_json::Value::Object(o) = &mut summary {
            o.insert("physics".into(), serde_json::Value::Object(p));
        }
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        println!("input: {}", info.input);
        println!("robot: MuJoCo 3.17 (model generated from the URDF + sidecar), 1 kHz control");
        print!("{}", common::summary_table(&runs));
        print!("{}", report::table(&physics));
        if let Some(dir) = &job.report {
            let names: Vec<String> = files
                .iter()
                .filter_map(|f| f.file_name().map(|n| n.to_string_lossy().into_owned()))
                .collect();
            println!("report: {}/ ({})", dir.display(), names.join(", "));
        }
    }
    Ok(())
}
