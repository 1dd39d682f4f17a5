//! The standing pose the controller starts from: both soles flat on the
//! ground (`z = 0`), their centres symmetric about the world origin, the
//! knees bent so the COM is at a requested height, and the COM straight
//! above the midpoint of the soles.
//!
//! The sagittal leg joints are found through the sidecar's human map (so
//! any robot works): with human hip flexion `θ_h`, knee flexion `κ` and
//! ankle dorsiflexion `θ_a = κ − θ_h` the foot keeps the pelvis's pitch
//! (flat on the ground when the pelvis is level). `κ` sets the COM height
//! and `θ_h` its fore-aft position; both are found by a bounded Newton
//! iteration with finite-difference slopes.
use crate::kinematics::{Data, Pose, center_of_mass, forward_kinematics, frame_placement};
use crate::model::HumanDof;
use crate::robot::{MODEL, NQ, NV, ROBOT};
use nalgebra::{Rotation3, SVector, Translation3};

/// Why no standing pose was found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PoseError {
    /// The requested COM height cannot be reached with flat feet within
    /// the joint limits (the height asked, the reachable range).
    Unreachable {
        /// Requested COM height (m).
        requested: f64,
        /// Lowest reachable.
        lowest: f64,
        /// Highest reachable.
        highest: f64,
    },
}

impl core::fmt::Display for PoseError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            PoseError::Unreachable {
                requested,
                lowest,
                highest,
            } => write!(
                f,
                "a standing COM height of {requested:.4} m is out of reach ({lowest:.4} to {highest:.4} m)"
            ),
        }
    }
}

fn joints_for(hip_flexion: f64, knee: f64) -> [f64; NQ] {
    let mut q = [0.0; NQ];
    for (j, m) in ROBOT.human_map.iter().enumerate() {
        let human = match m.human {
            HumanDof::HipFlexion => hip_flexion,
            HumanDof::KneeFlexion => knee,
            HumanDof::AnkleDorsiflexion => knee - hip_flexion,
            _ => 0.0,
        };
        let lim = &MODEL.joints[j].limits;
        q[j] = (m.sign * human + m.offset).clamp(lim.lower, lim.upper);
    }
    q
}

/// The placement that puts the soles flat at `z = 0` with their centres'
/// midpoint at the origin, for joint angles `q`; and the COM there.
pub fn place_on_ground(q: &[f64; NQ], data: &mut Data<NQ, NV>) -> (Pose, [f64; 3]) {
    let qv = SVector::from(*q);
    let _ = forward_kinematics(&MODEL, data, &Pose::identity(), &qv);
    let mut mid = [0.0; 3];
    for leg in &ROBOT.legs {
        if let Ok(s) = frame_placement(&MODEL, data, leg.sole_frame) {
            for (k, m) in mid.iter_mut().enumerate() {
                *m += s.translation.vector[k] / 2.0;
            }
        }
    }
    let base = Pose::from_parts(
        Translation3::new(-mid[0], -mid[1], -mid[2]),
        Rotation3::identity(),
    );
    let _ = forward_kinematics(&MODEL, data, &base, &qv);
    center_of_mass(&MODEL, data);
    (base, [data.com.x, data.com.y, data.com.z])
}

/// A standing pose with the COM `com_height` above the ground and above
/// the soles' midpoint: `(world_from_base, q)`.
pub fn standing_pose(com_height: f64) -> Result<(Pose, [f64; NQ]), PoseError> {
    let mut data: Data<NQ, NV> = Data::new(&MODEL);
    let mut eval = |th: f64, k: f64| place_on_ground(&joints_for(th, k), &mut data).1;
    // reachable heights: knee from 2° to 90°
    let hi = eval(0.0, 2f64.to_radians())[2];
    let lo = eval(0.0, 90f64.to_radians())[2];
    if !(com_height.is_finite() && com_height <= hi && com_height >= lo) {
        return Err(PoseError::Unreachable {
            requested: com_height,
            lowest: lo,
            highest: hi,
        });
    }
    let (mut th, mut k) = (0.2, 0.4);
    let eps = 1e-6;
    for _ in 0..40 {
        let c = eval(th, k);
        let r = [c[0], c[2] - com_height];
        if r[0].abs() < 1e-10 && r[1].abs() < 1e-10 {
            break;
        }
        let ct = eval(th + eps, k);
        let ck = eval(th, k + eps);
        let a = [
            [(ct[0] - c[0]) / eps, (ck[0] - c[0]) / eps],
            [(ct[2] - c[2]) / eps, (ck[2] - c[2]) / eps],
        ];
        let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
        if det.abs() < 1e-12 {
            break;
        }
        let d_th = (a[1][1] * r[0] - a[0][1] * r[1]) / det;
        let d_k = (-a[1][0] * r[0] + a[0][0] * r[1]) / det;
        th = (th - d_th).clamp(-0.5, 1.2);
        k = (k - d_k).clamp(1f64.to_radians(), 1.6);
    }
    let q = joints_for(th, k);
    let (base, _) = place_on_ground(&q, &mut data);
    Ok((base, q))
}
