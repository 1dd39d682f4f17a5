//! Floating-base kinematics on caller-owned [`Data`] (pinocchio's `Data`
//! half of the Model/Data split). Nothing here allocates.
//!
//! # Coordinates
//! The configuration is the base placement `world_from_base` (position of
//! the base-link origin and orientation body-to-world) and the `NQ` joint
//! angles `q` in controller order. The velocity vector `v` has `NV = 6 + NQ`
//! entries:
//! ```text
//! v = [ ṗ_base (world axes, 3) ; ω_base (world axes, 3) ; q̇ (NQ) ]
//! ```
//! Every Jacobian maps `v` to a velocity in **world axes**: a frame Jacobian
//! `J ∈ R^{6×NV}` gives the linear velocity of the frame origin (rows 0..3)
//! then the angular velocity (rows 3..6), so that for a point `p` on body
//! `b`
//! ```text
//! ṗ = ṗ_base + ω_base × (p − p_base) + Σ_{j ∈ support(b)} q̇_j a_j × (p − o_j)
//! ω = ω_base + Σ_{j ∈ support(b)} q̇_j a_j
//! ```
//! with `a_j`, `o_j` the world axis and origin of joint `j`.
//!
//! The whole-body COM is `c = Σ m_i c_i / M` and `J_com = ∂ċ/∂v`
//! (`3 × NV`). The centroidal momentum `h = [M ċ ; k_G]` (linear, then
//! angular about the COM, world axes) is `h = A_G v` with
//! ```text
//! k_G = Σ_i m_i (c_i − c) × ċ_i + I_i^world ω_i
//! ```
//! (Orin and Goswami's centroidal momentum matrix `A_G ∈ R^{6×NV}`). Its
//! time derivative gives the ZMP of the multibody motion.
use crate::model::{Model, Placement};
use nalgebra::{
    IsometryMatrix3, Matrix3, Rotation3, SMatrix, SVector, Translation3, Unit, Vector3,
};

/// What can be wrong with a kinematics call.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum KinematicsError {
    /// A joint angle is NaN or infinite.
    NonFiniteJoint {
        /// Joint index (controller order).
        joint: usize,
        /// The value.
        value: f64,
    },
    /// The base placement contains NaN or infinity.
    NonFiniteBase,
    /// A frame index beyond the model's frames.
    NoSuchFrame {
        /// The index asked for.
        index: usize,
    },
}

impl core::fmt::Display for KinematicsError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            KinematicsError::NonFiniteJoint { joint, value } => {
                write!(f, "joint {joint} angle is not finite: {value}")
            }
            KinematicsError::NonFiniteBase => write!(f, "base placement is not finite"),
            KinematicsError::NoSuchFrame { index } => write!(f, "no frame with index {index}"),
        }
    }
}

impl core::error::Error for KinematicsError {}

/// A rigid transform with a rotation matrix: `world_from_x`.
pub type Pose = IsometryMatrix3<f64>;

/// Converts a model [`Placement`] to a [`Pose`].
pub fn pose_from_placement(p: &Placement) -> Pose {
    let r = &p.rotation;
    let m = Matrix3::new(
        r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
    );
    Pose::from_parts(
        Translation3::new(p.translation[0], p.translation[1], p.translation[2]),
        Rotation3::from_matrix_unchecked(m),
    )
}

fn v3(a: &[f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

/// `[ixx, iyy, izz, ixy, ixz, iyz]` as a symmetric matrix.
fn inertia_matrix(i: &[f64; 6]) -> Matrix3<f64> {
    Matrix3::new(i[0], i[3], i[4], i[3], i[1], i[5], i[4], i[5], i[2])
}

/// Everything kinematics computes for one configuration, owned by the
/// caller. `NV` must be `NQ + 6` (checked at compile time by [`Data::new`]).
#[derive(Clone, Debug)]
pub struct Data<const NQ: usize, const NV: usize> {
    /// Bit `j` of `support[i]` is set when joint `j` moves body `i` (joint
    /// `i`'s body); a joint supports its own body.
    support: [u64; NQ],
    /// Base placement.
    pub world_from_base: Pose,
    /// Placement of each joint's body (= joint frame).
    pub world_from_body: [Pose; NQ],
    /// Each joint's axis in world axes.
    pub axis_world: [Vector3<f64>; NQ],
    /// COM of the base body, world.
    pub com_base: Vector3<f64>,
    /// COM of each joint's body, world.
    pub com_body: [Vector3<f64>; NQ],
    /// Total mass.
    pub mass: f64,
    /// Whole-body COM, world (after [`center_of_mass`]).
    pub com: Vector3<f64>,
    /// COM Jacobian (after [`com_jacobian`]).
    pub j_com: SMatrix<f64, 3, NV>,
    /// Centroidal momentum matrix `A_G` (after [`centroidal_map`]).
    pub a_g: SMatrix<f64, 6, NV>,
}

impl<const NQ: usize, const NV: usize> Data<NQ, NV> {
    /// Data for `model`, at the identity configuration until
    /// [`forward_kinematics`] runs.
    pub fn new(model: &Model<NQ>) -> Self {
        const {
            assert!(NV == NQ + 6, "NV must be NQ + 6");
            assert!(NQ <= 64, "at most 64 joints");
        }
        let mut support = [0u64; NQ];
        for (i, s) in support.iter_mut().enumerate() {
            let mut j = Some(i);
            // Bounded walk: generated models have parent < child, but the
            // bound keeps a hand-made cyclic model from hanging.
            for _ in 0..NQ {
                let Some(k) = j else { break };
                *s |= 1 << k;
                j = model
                    .joints
                    .get(k)
                    .and_then(|jt| jt.parent)
                    .filter(|&p| p < k);
            }
        }
        Data {
            support,
            world_from_base: Pose::identity(),
            world_from_body: [Pose::identity(); NQ],
            axis_world: [Vector3::zeros(); NQ],
            com_base: Vector3::zeros(),
            com_body: [Vector3::zeros(); NQ],
            mass: model.total_mass(),
            com: Vector3::zeros(),
            j_com: SMatrix::zeros(),
            a_g: SMatrix::zeros(),
        }
    }

    /// Whether joint `j` moves body `body` (`None` = base, moved by none).
    pub fn supports(&self, j: usize, body: Option<usize>) -> bool {
        match body {
            None => false,
            Some(b) => self
                .support
                .get(b)
                .is_some_and(|s| j < 64 && s & (1 << j) != 0),
        }
    }

    fn body_pose(&self, body: Option<usize>) -> &Pose {
        match body {
            None => &self.world_from_base,
            Some(b) => &self.world_from_body[b],
        }
    }
}

/// Places every body for the configuration (`world_from_base`, `q`).
/// Rejects non-finite input without touching `data`.
pub fn forward_kinematics<const NQ: usize, const NV: usize>(
    model: &Model<NQ>,
    data: &mut Data<NQ, NV>,
    world_from_base: &Pose,
    q: &SVector<f64, NQ>,
) -> Result<(), KinematicsError> {
    if let Some((joint, &value)) = q.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(KinematicsError::NonFiniteJoint { joint, value });
    }
    let t = &world_from_base.translation.vector;
    let r = world_from_base.rotation.matrix();
    if !(t.iter().all(|x| x.is_finite()) && r.iter().all(|x| x.is_finite())) {
        return Err(KinematicsError::NonFiniteBase);
    }
    data.world_from_base = *world_from_base;
    data.com_base = world_from_base
        .transform_point(&v3(&model.base_inertia.com).into())
        .coords;
    for (i, joint) in model.joints.iter().enumerate() {
        let parent = match joint.parent {
            Some(p) if p < i => data.world_from_body[p],
            _ => data.world_from_base,
        };
        let axis = Unit::new_unchecked(v3(&joint.axis));
        let motion = Rotation3::from_axis_angle(&axis, q[i]);
        let pose = parent * pose_from_placement(&joint.parent_from_joint);
        let pose = Pose::from_parts(pose.translation, pose.rotation * motion);
        data.axis_world[i] = pose.rotation * axis.into_inner();
        data.com_body[i] = pose.transform_point(&v3(&joint.inertia.com).into()).coords;
        data.world_from_body[i] = pose;
    }
    Ok(())
}

/// Placement of frame `frame` in the world (after [`forward_kinematics`]).
pub fn frame_placement<const NQ: usize, const NV: usize>(
    model: &Model<NQ>,
    data: &Data<NQ, NV>,
    frame: usize,
) -> Result<Pose, KinematicsError> {
    let f = model
        .frames
        .get(frame)
        .ok_or(KinematicsError::NoSuchFrame { index: frame })?;
    Ok(data.body_pose(f.body) * pose_from_placement(&f.body_from_frame))
}

/// Jacobian of a point `p` (world coordinates) rigidly attached to `body`
/// (`None` = base): 6 × NV, linear rows of the point then angular rows.
pub fn point_jacobian<const NQ: usize, const NV: usize>(
    data: &Data<NQ, NV>,
    body: Option<usize>,
    p: &Vector3<f64>,
    jac: &mut SMatrix<f64, 6, NV>,
) {
    jac.fill(0.0);
    let r = p - data.world_from_base.translation.vector;
    for k in 0..3 {
        jac[(k, k)] = 1.0;
        jac[(3 + k, 3 + k)] = 1.0;
    }
    // column 3+k: e_k × r
    jac[(1, 3)] = -r[2];
    jac[(2, 3)] = r[1];
    jac[(0, 4)] = r[2];
    jac[(2, 4)] = -r[0];
    jac[(0, 5)] = -r[1];
    jac[(1, 5)] = r[0];
    let Some(b) = body else { return };
    let Some(&mask) = data.support.get(b) else {
        return;
    };
    for j in 0..NQ {
        if mask & (1 << j) == 0 {
            continue;
        }
        let a = &data.axis_world[j];
        let lin = a.cross(&(p - data.world_from_body[j].translation.vector));
        for k in 0..3 {
            jac[(k, 6 + j)] = lin[k];
            jac[(3 + k, 6 + j)] = a[k];
        }
    }
}

/// Jacobian of frame `frame`'s origin and orientation, world-aligned
/// (6 × NV; see the module docs).
pub fn frame_jacobian<const NQ: usize, const NV: usize>(
    model: &Model<NQ>,
    data: &Data<NQ, NV>,
    frame: usize,
    jac: &mut SMatrix<f64, 6, NV>,
) -> Result<(), KinematicsError> {
    let f = model
        .frames
        .get(frame)
        .ok_or(KinematicsError::NoSuchFrame { index: frame })?;
    let p = data
        .body_pose(f.body)
        .transform_point(&v3(&f.body_from_frame.translation).into());
    point_jacobian(data, f.body, &p.coords, jac);
    Ok(())
}

/// Whole-body COM into `data.com` (after [`forward_kinematics`]).
pub fn center_of_mass<const NQ: usize, const NV: usize>(
    model: &Model<NQ>,
    data: &mut Data<NQ, NV>,
) {
    let mut s = data.com_base * model.base_inertia.mass;
    for (j, c) in model.joints.iter().zip(&data.com_body) {
        s += c * j.inertia.mass;
    }
    data.com = if data.mass > 0.0 {
        s / data.mass
    } else {
        data.world_from_base.translation.vector
    };
}

/// COM and COM Jacobian into `data.com`, `data.j_com`.
pub fn com_jacobian<const NQ: usize, const NV: usize>(model: &Model<NQ>, data: &mut Data<NQ, NV>) {
    center_of_mass(model, data);
    let m_total = data.mass;
    let jc = &mut data.j_com;
    jc.fill(0.0);
    if m_total <= 0.0 {
        return;
    }
    let r = data.com - data.world_from_base.translation.vector;
    for k in 0..3 {
        jc[(k, k)] = 1.0;
    }
    jc[(1, 3)] = -r[2];
    jc[(2, 3)] = r[1];
    jc[(0, 4)] = r[2];
    jc[(2, 4)] = -r[0];
    jc[(0, 5)] = -r[1];
    jc[(1, 5)] = r[0];
    // Subtree mass and first moment, accumulated leaf to root (parents come
    // first in the joint order).
    let mut sub_m = [0.0; NQ];
    let mut sub_mc = [Vector3::zeros(); NQ];
    for i in (0..NQ).rev() {
        let m = model.joints[i].inertia.mass;
        sub_m[i] += m;
        sub_mc[i] += data.com_body[i] * m;
        if let Some(p) = model.joints[i].parent.filter(|&p| p < i) {
            sub_m[p] += sub_m[i];
            let mc = sub_mc[i];
            sub_mc[p] += mc;
        }
    }
    for j in 0..NQ {
        let o = data.world_from_body[j].translation.vector;
        let col = data.axis_world[j].cross(&(sub_mc[j] - o * sub_m[j])) / m_total;
        for k in 0..3 {
            jc[(k, 6 + j)] = col[k];
        }
    }
}

/// COM, COM Jacobian and the centroidal momentum matrix `A_G` into `data`
/// (after [`forward_kinematics`]).
pub fn centroidal_map<const NQ: usize, const NV: usize>(
    model: &Model<NQ>,
    data: &mut Data<NQ, NV>,
) {
    com_jacobian(model, data);
    let c = data.com;
    let m_total = data.mass;
    let ag = &mut data.a_g;
    ag.fill(0.0);
    // linear momentum rows: M J_com
    for k in 0..3 {
        for col in 0..NV {
            ag[(k, col)] = m_total * data.j_com[(k, col)];
        }
    }
    // angular momentum about the COM
    let add_body =
        |ag: &mut SMatrix<f64, 6, NV>, mass: f64, ci: Vector3<f64>, iw: Matrix3<f64>, mask: u64| {
            let d = ci - c;
            // base angular columns: I_w + m [d]ᵀ[d]
            let dd = d.dot(&d);
            let composite = iw + (Matrix3::identity() * dd - d * d.transpose()) * mass;
            for a in 0..3 {
                for b in 0..3 {
                    ag[(3 + a, 3 + b)] += composite[(a, b)];
                }
            }
            for j in 0..NQ {
                if mask & (1 << j) == 0 {
                    continue;
                }
                let a = &data.axis_world[j];
                let vel = a.cross(&(ci - data.world_from_body[j].translation.vector));
                let k = d.cross(&vel) * mass + iw * a;
                for r in 0..3 {
                    ag[(3 + r, 6 + j)] += k[r];
                }
            }
        };
    let rb = data.world_from_base.rotation.matrix();
    let iw = rb * inertia_matrix(&model.base_inertia.inertia) * rb.transpose();
    add_body(ag, model.base_inertia.mass, data.com_base, iw, 0);
    for i in 0..NQ {
        let ri = data.world_from_body[i].rotation.matrix();
        let iw = ri * inertia_matrix(&model.joints[i].inertia.inertia) * ri.transpose();
        add_body(
            ag,
            model.joints[i].inertia.mass,
            data.com_body[i],
            iw,
            data.support[i],
        );
    }
}

/// The centroidal momentum `h = A_G v` (after [`centroidal_map`]).
pub fn centroidal_momentum<const NQ: usize, const NV: usize>(
    data: &Data<NQ, NV>,
    v: &SVector<f64, NV>,
) -> SVector<f64, 6> {
    data.a_g * v
}
