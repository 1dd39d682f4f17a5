//! `walkmimic inspect FILE`: what a recording holds.
use crate::recording::{self, bvh, c3d};
use std::path::PathBuf;

/// Arguments.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Recording (.mvnx, .bvh or .c3d), or `builtin` (the built-in human).
    pub file: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    #[allow(missing_docs)]
    pub bvh: BvhArgs,
}

/// The BVH loading options of every command that reads a recording.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct BvhArgs {
    /// BVH: metres per file unit (default: detected from the leg length).
    #[arg(long)]
    pub units: Option<f64>,
    /// BVH: joint map file (`Segment = JointName` lines).
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// BVH: the file is Z-up (default Y-up).
    #[arg(long)]
    pub z_up: bool,
}

impl BvhArgs {
    /// Loads `file` (or the built-in human for `builtin`) with these options.
    pub fn load(
        &self,
        file: &std::path::Path,
    ) -> Result<recording::Recording, Box<dyn std::error::Error>> {
        if file.as_os_str() == "builtin" && !file.exists() {
            return Ok(crate::builtin::generate(
                &crate::builtin::GaitParams::default(),
            )?);
        }
        let is_bvh = file
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("bvh"));
        if is_bvh {
            let map = match &self.map {
                Some(p) => Some(bvh::JointMap::parse(
                    &p.display().to_string(),
                    &std::fs::read_to_string(p)?,
                )?),
                None => None,
            };
            let opts = bvh::BvhOptions {
                metres_per_unit: self.units,
                up: if self.z_up {
                    bvh::UpAxis::Z
                } else {
                    bvh::UpAxis::Y
                },
                map,
            };
            Ok(bvh::load_bvh(file, &opts)?)
        } else if file
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("c3d"))
        {
            Ok(c3d::load_c3d(file, &c3d::C3dOptions::default())?)
        } else {
            Ok(recording::load(file)?)
        }
    }
}

/// Runs it.
pub fn run(a: Args) -> super::CliResult {
    let rec = a.bvh.load(&a.file)?;
    let s = rec.summary();
    if a.json {
        let v = serde_json::json!({
            "file": a.file.display().to_string(),
            "format": format!("{:?}", rec.format).to_lowercase(),
            "rate_hz": s.rate_hz,
            "duration_s": s.duration_s,
            "frames": s.frames,
            "segments": rec.segments_found.iter().map(|(seg, src)| serde_json::json!({"segment": seg.name(), "source": src})).collect::<Vec<_>>(),
            "joints": rec.joints_found,
            "distance_m": s.distance_m,
            "displacement_m": s.displacement_m,
            "knee_flexion_range_deg": {
                "right": s.knee_flexion_range_deg[0],
                "left": s.knee_flexion_range_deg[1],
            },
            "events": rec.events.iter().map(|e| serde_json::json!({
                "time_s": e.time, "label": e.label,
                "side": e.side.map(|s| format!("{s:?}").to_lowercase()),
            })).collect::<Vec<_>>(),
            "reference_angles": rec.reference_angles.iter().map(|r| r.label.clone()).collect::<Vec<_>>(),
            "notes": rec.notes,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!("{}", a.file.display());
        println!("  format      {:?}", rec.format);
        println!("  rate        {} Hz", s.rate_hz);
        println!("  duration    {:.3} s ({} frames)", s.duration_s, s.frames);
        println!(
            "  distance    {:.2} m walked (straight line {:.2} m)",
            s.distance_m, s.displacement_m
        );
        let [r, l] = s.knee_flexion_range_deg;
        println!(
            "  knee flex   right {:.1} .. {:.1} deg, left {:.1} .. {:.1} deg",
            r[0], r[1], l[0], l[1]
        );
        println!(
            "  segments    {}",
            rec.segments_found
                .iter()
                .map(|(seg, src)| format!("{}<-{}", seg.name(), src))
                .collect::<Vec<_>>()
                .join(", ")
        );
        println!(
            "  joints      {} in file: {}",
            rec.joints_found.len(),
            rec.joints_found.join(" ")
        );
        if !rec.events.is_empty() {
            println!("  events      {}", rec.events.len());
            for e in &rec.events {
                println!(
                    "    {:7.3} s  {} {}",
                    e.time,
                    e.side.map(|s| format!("{s:?}")).unwrap_or_default(),
                    e.label
                );
            }
        }
        if !rec.reference_angles.is_empty() {
            println!(
                "  angles      {}",
                rec.reference_angles
                    .iter()
                    .map(|r| r.label.as_str())
                    .collect::<Vec<_>>()
                    .join(" ")
            );
        }
        for n in &rec.notes {
            println!("  note        {n}");
        }
    }
    Ok(())
}
