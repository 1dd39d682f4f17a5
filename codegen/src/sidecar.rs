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
    /// The EtherCAT drives of the leg joints (optional; read by the host's
    /// EtherCAT backend, not by the generator).
    #[serde(default)]
    pub ethercat: Option<EthercatSpec>,
}

/// `[ethercat]`: the drive of each leg joint on the EtherCAT ring.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EthercatSpec {
    /// Fault resets the master tries before it reports a drive faulted
    /// (default 0: none).
    #[serde(default)]
    pub fault_resets: u8,
    /// The velocity offset (CiA 402 object 0x60B1) each drive gets in
    /// cyclic synchronous position mode, as a fraction in [0, 1] of the
    /// commanded joint velocity (the difference of consecutive position
    /// commands over the control period). Absent: the host's default, the
    /// same feed-forward its MuJoCo servos have.
    #[serde(default)]
    pub velocity_feedforward: Option<f64>,
    /// Per leg joint (all twelve).
    pub joints: BTreeMap<String, EthercatJoint>,
}

/// `joint = { position = 0, vendor_id = .., product_code = .., counts_per_rad = .., offset = 0, direction = 1 }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EthercatJoint {
    /// The drive's position on the ring (0 = the first SubDevice).
    pub position: u16,
    /// Expected vendor id (EEPROM identity).
    pub vendor_id: u32,
    /// Expected product code.
    pub product_code: u32,
    /// Encoder counts per joint radian (> 0).
    pub counts_per_rad: f64,
    /// Drive position (counts) at joint angle 0 (default 0).
    #[serde(default)]
    pub offset: i32,
    /// +1 if drive counts grow with the joint angle, -1 if not (default +1).
    #[serde(default = "plus_one")]
    pub direction: i8,
}

fn plus_one() -> i8 {
    1
}

impl EthercatSpec {
    /// Checks the section against the leg joints: every leg joint exactly
    /// once, distinct ring positions, counts per radian positive, direction ±1.
    pub fn validate(&self, leg_joints: &[&str], path: &Path) -> Result<(), CodegenError> {
        let err = |key: String, message: String| CodegenError::Sidecar {
            key: format!("{}: {key}", path.display()),
            message,
        };
        for j in leg_joints {
            if !self.joints.contains_key(*j) {
                return Err(err(
                    "ethercat.joints".into(),
                    format!("leg joint {j} has no drive"),
                ));
            }
        }
        if let Some(f) = self.velocity_feedforward
            && !(0.0..=1.0).contains(&f)
        {
            return Err(err(
                "ethercat.velocity_feedforward".into(),
                format!("{f} is not a fraction in [0, 1]"),
            ));
        }
        let mut positions = BTreeMap::new();
        for (name, d) in &self.joints {
            let key = format!("ethercat.joints.{name}");
            if !leg_joints.contains(&name.as_str()) {
                return Err(err(key, "is not a leg joint".into()));
            }
            if !(d.counts_per_rad.is_finite() && d.counts_per_rad > 0.0) {
                return Err(err(
                    key,
                    format!("counts_per_rad = {} is not positive", d.counts_per_rad),
                ));
            }
            if d.direction != 1 && d.direction != -1 {
                return Err(err(
                    key,
                    format!("direction = {} is not 1 or -1", d.direction),
                ));
            }
            if let Some(other) = positions.insert(d.position, name) {
                return Err(err(
                    key,
                    format!("ring position {} is also {other}'s", d.position),
                ));
            }
        }
        Ok(())
    }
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
        let s: Sidecar = toml::from_str(text).map_err(|e| CodegenError::Sidecar {
            key: path.display().to_string(),
            message: e.to_string(),
        })?;
        if let Some(e) = &s.ethercat {
            let legs: Vec<&str> = s
                .legs
                .right
                .joints
                .iter()
                .chain(s.legs.left.joints.iter())
                .map(String::as_str)
                .collect();
            e.validate(&legs, path)?;
        }
        Ok(s)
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
