//! `walkmimic-codegen`: inspect a robot description or print its generated
//! source.
//!
//! ```text
//! walkmimic-codegen inspect  SIDECAR.toml [--urdf FILE.urdf]
//! walkmimic-codegen generate SIDECAR.toml [--urdf FILE.urdf] [-o OUT.rs]
//! ```
use std::path::PathBuf;
use std::process::ExitCode;

const USAGE: &str =
    "usage: walkmimic-codegen (inspect|generate) SIDECAR.toml [--urdf FILE.urdf] [-o OUT.rs]";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(cmd), Some(sidecar)) = (args.first(), args.get(1)) else {
        eprintln!("{USAGE}");
        return ExitCode::from(2);
    };
    let mut urdf: Option<PathBuf> = None;
    let mut out: Option<PathBuf> = None;
    let mut rest = args[2..].iter();
    while let Some(a) = rest.next() {
        match (a.as_str(), rest.next()) {
            ("--urdf", Some(v)) => urdf = Some(v.into()),
            ("-o", Some(v)) => out = Some(v.into()),
            _ => {
                eprintln!("unexpected argument '{a}'\n{USAGE}");
                return ExitCode::from(2);
            }
        }
    }
    let sidecar = PathBuf::from(sidecar);
    let result = match cmd.as_str() {
        "inspect" => walkmimic_codegen::describe_files(&sidecar, urdf.as_deref()).map(|(_, p, d)| {
            println!("robot {} from {} (sha256 {})", d.name, p.display(), d.urdf_sha256);
            println!("base body '{}': {:.4} kg, links: {}", d.base_link, d.base_inertia.mass, d.base_links.join(", "));
            for (i, j) in d.joints.iter().enumerate() {
                println!(
                    "joint {i:2} {:<16} parent {:<4} axis [{:+.3} {:+.3} {:+.3}] limits [{:+.4}, {:+.4}] vel {:.4} effort {:.1}  body {:.4} kg ({})",
                    j.name,
                    j.parent.map_or("base".to_string(), |p| p.to_string()),
                    j.axis[0], j.axis[1], j.axis[2],
                    j.limits[0], j.limits[1], j.limits[2], j.limits[3],
                    j.inertia.mass,
                    j.links.join(", ")
                );
            }
            println!("held: {}", d.held.iter().map(|(n, a)| format!("{n}={a}")).collect::<Vec<_>>().join(", "));
            println!("frames: {}", d.frames.len());
            println!("total mass: {:.4} kg", d.total_mass());
        }),
        "generate" => walkmimic_codegen::generate(&sidecar, urdf.as_deref()).and_then(|(src, _)| match &out {
            Some(o) => std::fs::write(o, src).map_err(|e| walkmimic_codegen::CodegenError::Io {
                path: o.clone(),
                message: e.to_string(),
            }),
            None => {
                print!("{src}");
                Ok(())
            }
        }),
        _ => {
            eprintln!("{USAGE}");
            return ExitCode::from(2);
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("walkmimic-codegen: {e}");
            ExitCode::FAILURE
        }
    }
}
