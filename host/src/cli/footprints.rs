//! `walkmimic footprints FILE`: the recognised stance phases, strikes and
//! robot footprints of a recording ([`walkmimic_core::pattern`]), on the
//! recording's own clock (for C3D the capture clock its events use, where
//! the first stored frame is at `(first_frame − 1) / rate`).
use super::CliResult;
use crate::patterns::footprints_json;
pub(crate) use crate::patterns::{foot_name, load_and_run};
use std::path::PathBuf;

/// Arguments of `walkmimic footprints`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The recording (.bvh, .c3d, .mvnx).
    file: PathBuf,
    /// Print JSON: `{"stance": [...], "strikes": [...], "footprints": [...]}`.
    #[arg(long)]
    json: bool,
}

/// Runs `walkmimic footprints`.
pub fn run_cli(args: Args) -> CliResult {
    let (rec, run, offset) = load_and_run(&args.file)?;
    let t_last = rec.samples.last().map_or(0.0, |s| s.time);
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&footprints_json(&run, t_last, offset))?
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
