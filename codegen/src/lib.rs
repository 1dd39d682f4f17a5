//! # walkmimic-codegen
//!
//! Turns a robot's URDF plus its sidecar (`robots/NAME.toml`, documented in
//! `robots/README.md`) into plain, allocation-free Rust source for
//! `walkmimic-core`: sizes as constants (`NQ`, `NV`, `NF`), the joints with
//! parent indices, placements, axes, limits and body inertias, every named
//! frame, and the controller's leg information. The file is stamped
//! `// generated, do not edit` with the URDF's sha256.
//!
//! Pipeline: [`urdf_rs`] parses the URDF; [`analyze::describe`] validates it
//! (one tree, known links, supported joint types, finite numbers, inertia on
//! every moving body) and merges every fixed joint and every *held* joint
//! (a joint the controller never moves, held at the sidecar's angle) into
//! rigid bodies with combined mass, COM and inertia; [`emit::emit`] writes
//! the source. `core/build.rs` is a thin call to [`build_script_main`].
pub mod analyze;
pub mod emit;
mod math;
pub mod sidecar;

pub use analyze::Description;
pub use sidecar::Sidecar;

use sha2::{Digest, Sha256};
use std::fmt;
use std::path::{Path, PathBuf};

/// Everything that can be wrong with a robot description. Each variant names
/// the offending element.
#[derive(Debug, Clone, PartialEq)]
pub enum CodegenError {
    /// A file could not be read or written.
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        message: String,
    },
    /// The URDF is not valid XML / URDF.
    Urdf {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// The sidecar is malformed or inconsistent with the URDF.
    Sidecar {
        /// The file, or the key within it (e.g. `legs.right.knee`).
        key: String,
        /// What is wrong.
        message: String,
    },
    /// A joint refers to a link that does not exist.
    MissingLink {
        /// The joint.
        joint: String,
        /// `parent` or `child`.
        role: &'static str,
        /// The missing link's name.
        link: String,
    },
    /// The joints do not form one tree.
    NotATree {
        /// A link where the problem shows.
        link: String,
        /// What is wrong.
        message: String,
    },
    /// A joint type the generator does not support.
    UnsupportedJoint {
        /// The joint.
        joint: String,
        /// Its type (or feature).
        kind: String,
    },
    /// NaN or infinity where a number must be finite.
    NotFinite {
        /// The element, e.g. `joint 'r_knee' <origin>`.
        element: String,
        /// The offending value(s).
        value: String,
    },
    /// A moving body without mass.
    MissingInertia {
        /// The joint that moves the body.
        joint: String,
        /// The links merged into it.
        links: String,
    },
    /// Any other invalid element.
    Invalid {
        /// The element.
        element: String,
        /// What is wrong.
        message: String,
    },
}

impl fmt::Display for CodegenError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use CodegenError::*;
        match self {
            Io { path, message } => write!(f, "{}: {message}", path.display()),
            Urdf { path, message } => write!(f, "URDF {}: {message}", path.display()),
            Sidecar { key, message } => write!(f, "sidecar {key}: {message}"),
            MissingLink { joint, role, link } => write!(
                f,
                "joint '{joint}': its {role} link '{link}' does not exist"
            ),
            NotATree { link, message } => write!(f, "link '{link}': {message}"),
            UnsupportedJoint { joint, kind } => {
                write!(f, "joint '{joint}': unsupported joint type {kind}")
            }
            NotFinite { element, value } => {
                write!(f, "{element}: not a finite number: {value}")
            }
            MissingInertia { joint, links } => write!(
                f,
                "joint '{joint}' moves a body without inertia (links: {links}); \
                 give its link an <inertial> with a positive mass"
            ),
            Invalid { element, message } => write!(f, "{element}: {message}"),
        }
    }
}

impl std::error::Error for CodegenError {}

/// Hex sha256 of bytes.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let digest = Sha256::digest(bytes);
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// Reads the sidecar at `sidecar_path` and the URDF it names (or `urdf`
/// when given), validates them and returns the description.
pub fn describe_files(
    sidecar_path: &Path,
    urdf: Option<&Path>,
) -> Result<(Sidecar, PathBuf, Description), CodegenError> {
    let sidecar = Sidecar::read(sidecar_path)?;
    let urdf_path = urdf
        .map(Path::to_path_buf)
        .unwrap_or_else(|| sidecar.urdf_path(sidecar_path));
    let bytes = std::fs::read(&urdf_path).map_err(|e| CodegenError::Io {
        path: urdf_path.clone(),
        message: e.to_string(),
    })?;
    let text = String::from_utf8(bytes.clone()).map_err(|e| CodegenError::Urdf {
        path: urdf_path.clone(),
        message: e.to_string(),
    })?;
    let description = describe_str(&sidecar, &text, &urdf_path, sha256_hex(&bytes))?;
    Ok((sidecar, urdf_path, description))
}

/// Validates URDF text against a sidecar (`urdf_path` names the file in
/// messages and the stamp).
pub fn describe_str(
    sidecar: &Sidecar,
    urdf_text: &str,
    urdf_path: &Path,
    urdf_sha256: String,
) -> Result<Description, CodegenError> {
    let robot = urdf_rs::read_from_string(urdf_text).map_err(|e| CodegenError::Urdf {
        path: urdf_path.to_path_buf(),
        message: e.to_string(),
    })?;
    let file = urdf_path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    analyze::describe(&robot, sidecar, urdf_sha256, file)
}

/// Generates the Rust source for the robot of `sidecar_path`; returns it
/// with the URDF path used (for `rerun-if-changed`).
pub fn generate(
    sidecar_path: &Path,
    urdf: Option<&Path>,
) -> Result<(String, PathBuf), CodegenError> {
    let (_, urdf_path, d) = describe_files(sidecar_path, urdf)?;
    let name = sidecar_path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    Ok((emit::emit(&d, &name), urdf_path))
}

/// The default sidecar, relative to the workspace root.
pub const DEFAULT_ROBOT: &str = "robots/toro.toml";

/// The environment variable that selects the robot at build time.
pub const ROBOT_ENV: &str = "WALKMIMIC_ROBOT";

/// The body of `core/build.rs`: generates `$OUT_DIR/robot.rs` for the robot
/// named by `WALKMIMIC_ROBOT` (a sidecar path; relative paths are taken from
/// the workspace root), default [`DEFAULT_ROBOT`], and prints the cargo
/// `rerun-if-*` lines.
pub fn build_script_main() -> Result<(), CodegenError> {
    let manifest_dir = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_default());
    let workspace = manifest_dir.parent().unwrap_or(&manifest_dir).to_path_buf();
    println!("cargo:rerun-if-env-changed={ROBOT_ENV}");
    let chosen = std::env::var_os(ROBOT_ENV)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(DEFAULT_ROBOT));
    let sidecar = if chosen.is_absolute() {
        chosen
    } else {
        workspace.join(chosen)
    };
    println!("cargo:rerun-if-changed={}", sidecar.display());
    let out_dir = PathBuf::from(std::env::var_os("OUT_DIR").ok_or_else(|| CodegenError::Io {
        path: "OUT_DIR".into(),
        message: "not set (run from a build script)".into(),
    })?);
    // Name the URDF for rerun-if-changed even when validation fails, so
    // that fixing it triggers a rebuild.
    if let Ok(s) = Sidecar::read(&sidecar) {
        println!("cargo:rerun-if-changed={}", s.urdf_path(&sidecar).display());
    }
    let (source, _) = generate(&sidecar, None)?;
    let out = out_dir.join("robot.rs");
    std::fs::write(&out, source).map_err(|e| CodegenError::Io {
        path: out,
        message: e.to_string(),
    })
}
