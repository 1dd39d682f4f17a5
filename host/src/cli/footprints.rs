//! `walkmimic footprints FILE`: the recognised stance phases, strikes and
//! robot footprints of a recording ([`walkmimic_core::pattern`]), on the
//! recording's own clock (for C3D the capture clock its events use, where
//! the first stored frame is at `(first_frame − 1) / rate`).
use super::CliResult;
use crate::patterns::{PatternRun, run};
use crate::recording::{self, Format, Recording};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use walkmimic_core::model::Side;
use walkmimic_core::pattern::PatternParams;

/// Arguments of `walkmimic footprints`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The recording (.bvh, .c3d, .mvnx).
    file: PathBuf,
    /// Print JSON: `{"stance": [...], "strikes": [...], "footprints": [...]}`.
    #[arg(long)]
    json: bool,
}

/// Name of a side in the JSON.
pub(crate) fn foot_name(s: Side) -> &'static str {
    match s {
        Side::Left => "left",
        Side::Right => "right",
    }
}

/// Time of the recording's first sample on the file's own clock: for C3D
/// the capture clock of its events (`(first_frame − 1) / rate`), else 0.
pub(crate) fn clock_offset(
    path: &Path,
    rec: &Recording,
) -> Result<f64, Box<dyn std::error::Error>> {
    if rec.format != Format::C3d {
        return Ok(0.0);
    }
    let bytes = std::fs::read(path)?;
    let c3d = c3dio::C3d::from_bytes(&bytes).map_err(|e| format!("C3D: {e}"))?;
    let rate = f64::from(c3d.points.frame_rate);
    if !(rate.is_finite() && rate > 0.0) {
        return Err(format!("C3D: bad frame rate {rate}").into());
    }
    Ok((f64::from(c3d.points.first_frame) - 1.0) / rate)
}

/// The JSON document of a run (times shifted by `offset`).
pub(crate) fn to_json(run: &PatternRun, t_last: f64, offset: f64) -> Value {
    let stance: Vec<Value> = run
        .stance_intervals(t_last)
        .iter()
        .map(|(s, a, b)| json!({"state": s.label(), "t_start": a + offset, "t_end": b + offset}))
        .collect();
    let strikes: Vec<Value> = run
        .strikes()
        .iter()
        .map(|s| json!({"foot": foot_name(s.side), "t": s.time + offset}))
        .collect();
    let footprints: Vec<Value> = run
        .footprints()
        .iter()
        .map(|f| {
            json!({
                "foot": foot_name(f.side),
                "t": f.time + offset,
                "position": [f.position[0], f.position[1]],
                "yaw": f.yaw,
            })
        })
        .collect();
    json!({"stance": stance, "strikes": strikes, "footprints": footprints})
}

/// Loads and runs a recording with the default pattern.
pub(crate) fn load_and_run(
    path: &Path,
) -> Result<(Recording, PatternRun, f64), Box<dyn std::error::Error>> {
    let rec = recording::load(path)?;
    let offset = clock_offset(path, &rec)?;
    let run = run(&rec, &PatternParams::DEFAULT)?;
    Ok((rec, run, offset))
}

/// Runs `walkmimic footprints`.
pub fn run_cli(args: Args) -> CliResult {
    let (rec, run, offset) = load_and_run(&args.file)?;
    let t_last = rec.samples.last().map_or(0.0, |s| s.time);
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&to_json(&run, t_last, offset))?
        );
        return Ok(());
    }
    println!(
        "{} (times on the recording's clock, +{offset:.3} s)",
        args.file.display()
    );
    println!("stance:");
    for (s, a, b) in run.stance_intervals(t_last) {
        println!(
            "  {:>3}  {:8.3} .. {:8.3} s",
            s.label(),
            a + offset,
            b + offset
        );
    }
    println!("footprints:");
    for f in run.footprints() {
        println!(
            "  {:>5}  t {:8.3} s  at ({:7.3}, {:7.3}) m  yaw {:7.1} deg",
            foot_name(f.side),
            f.time + offset,
            f.position[0],
            f.position[1],
            f.yaw.to_degrees()
        );
    }
    Ok(())
}
