//! The robot sidecar (`robots/NAME.toml`): what a URDF cannot say.
//! The format is documented in `robots/README.md`.
use crate::CodegenError;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A parsed sidecar file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sidecar {
    /// Robot name.
    pub name: String,
    /// URDF path, relative to the sidecar file (or absolute).
    pub urdf: PathBuf,
    /// The two legs.
    pub legs: Legs,
    /// Every non-fixed joint that is not a leg joint, with its held angle (rad).
    #[serde(default)]
    pub held: BTreeMap<String, f64>,
    /// Per leg joint: which human angle it follows.
    pub human_map: BTreeMap<String, HumanMapEntry>,
}

/// Right and left leg.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Legs {
    /// Right leg.
    pub right: LegSpec,
    /// Left leg.
    pub left: LegSpec,
}

/// One leg in the sidecar.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LegSpec {
    /// Six joint names, hip to ankle (parent before child).
    pub joints: Vec<String>,
    /// The knee joint (one of `joints`).
    pub knee: String,
    /// The sole frame (a URDF link).
    pub sole_frame: String,
    /// Support rectangle in the sole frame.
    pub sole: SoleSpec,
}

/// Sole rectangle (m) in the sole frame.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SoleSpec {
    /// Heel edge.
    pub x_min: f64,
    /// Toe edge.
    pub x_max: f64,
    /// Right edge.
    pub y_min: f64,
    /// Left edge.
    pub y_max: f64,
}

/// `joint = { human = "...", sign = ±1, offset = rad }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HumanMapEntry {
    /// Human DoF name, e.g. `hip_flexion`.
    pub human: String,
    /// +1 or -1.
    pub sign: f64,
    /// Offset (rad), default 0.
    #[serde(default)]
    pub offset: f64,
}

/// The human DoF names of the sidecar, in `HumanDof` order, with the
/// variant names of `walkmimic_core::model::HumanDof`.
pub const HUMAN_DOFS: [(&str, &str); 6] = [
    ("hip_flexion", "HipFlexion"),
    ("hip_abduction", "HipAbduction"),
    ("hip_internal_rotation", "HipInternalRotation"),
    ("knee_flexion", "KneeFlexion"),
    ("ankle_dorsiflexion", "AnkleDorsiflexion"),
    ("ankle_inversion", "AnkleInversion"),
];

impl Sidecar {
    /// Reads and parses a sidecar file.
    pub fn read(path: &Path) -> Result<Sidecar, CodegenError> {
        let text = std::fs::read_to_string(path).map_err(|e| CodegenError::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        Self::parse(&text, path)
    }

    /// Parses sidecar text (`path` is only used in messages).
    pub fn parse(text: &str, path: &Path) -> Result<Sidecar, CodegenError> {
        toml::from_str(text).map_err(|e| CodegenError::Sidecar {
            key: path.display().to_string(),
            message: e.to_string(),
        })
    }

    /// The URDF path, resolved against the sidecar's directory.
    pub fn urdf_path(&self, sidecar_path: &Path) -> PathBuf {
        if self.urdf.is_absolute() {
            self.urdf.clone()
        } else {
            sidecar_path
                .parent()
                .unwrap_or(Path::new("."))
                .join(&self.urdf)
        }
    }
}
