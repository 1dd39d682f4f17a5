//! The kinematic plant: the simulation's built-in robot.
//!
//! Joint commands are integrated exactly (the joints are where they are
//! commanded). The floating base follows from the support foot staying
//! put: the base hangs from an *anchor* sole fixed in the world; when the
//! other foot would sink below the anchor's height, that foot becomes the
//! anchor (the robot rolls onto the lower foot); and while both feet are
//! on the ground (within 0.5 mm), the one the ZMP has moved onto becomes
//! the anchor (the loaded foot stays put, the unloaded one may move). The "measured" ZMP is that
//! of the multibody motion: from the rate of the centroidal momentum
//! `h = A_G v` (linear `l`, angular `k` about the COM `c`) with the ground
//! reaction `f = l̇ + M g e_z`,
//! ```text
//! p_x = c_x − (c_z f_x + k̇_y) / f_z,     p_y = c_y − (c_z f_y − k̇_x) / f_z
//! ```
//! (ground at `z = 0`), optionally with Gaussian sensor noise and a delay
//! of whole ticks.
//!
//! The plant reports this as a robot's foot sensors would: the ground
//! reaction wrench on the anchor foot (force `f`, torque `(p − s) × f`
//! about its sole origin `s`, in the sole's own axes), the other foot
//! unloaded. A controller then finds the ZMP from the wrench and its *own*
//! estimate of where the soles are and how they are turned, exactly as from
//! TORO's force/torque sensors, so a difference between the plant's world
//! and the controller's (the base is integrated differently, and on a turn
//! the two headings drift apart) does not leak into the balance feedback.
use crate::joint::{JointError, JointInterface, JointState, RobotClock, check_command};
use nalgebra::{Matrix3, SVector, Vector3};
use walkmimic_core::control::balance::{FootWrench, GRAVITY, multibody_zmp};
use walkmimic_core::control::imitation::rotation_vector;
use walkmimic_core::kinematics::{Data, Pose, centroidal_map, forward_kinematics, frame_placement};
use walkmimic_core::robot::{MODEL, NQ, NV, ROBOT};

/// Height difference (m) under which both feet count as on the ground.
const GROUND_CONTACT: f64 = 5e-4;

/// Sensor imperfections of the plant's ZMP.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantNoise {
    /// Standard deviation of white noise added to each ZMP axis (m).
    pub zmp_std: f64,
    /// Delay of the ZMP measurement (ticks, at most [`MAX_DELAY`]).
    pub zmp_delay_ticks: usize,
    /// Seed of the noise generator.
    pub seed: u64,
}

impl Default for PlantNoise {
    fn default() -> Self {
        PlantNoise {
            zmp_std: 0.0,
            zmp_delay_ticks: 0,
            seed: 1,
        }
    }
}

/// Longest ZMP delay (ticks).
pub const MAX_DELAY: usize = 64;

#[derive(Clone, Copy, Debug)]
struct Sensed {
    zmp: [f64; 2],
    force: [f64; 3],
    sole: [f64; 3],
    /// The anchor sole's rotation (world from sole).
    sole_axes: Matrix3<f64>,
    anchor: usize,
}

/// The kinematic plant (see the module docs).
pub struct KinematicPlant {
    dt: f64,
    q: [f64; NQ],
    qd: [f64; NQ],
    base: Pose,
    anchor: usize,
    world_from_anchor: Pose,
    data: Data<NQ, NV>,
    h_prev: Option<SVector<f64, 6>>,
    zmp_true: [f64; 2],
    force: [f64; 3],
    /// Delay line of (ZMP, ground reaction force, anchor sole origin, anchor).
    delay: [Sensed; MAX_DELAY + 1],
    delay_head: usize,
    noise: PlantNoise,
    rng: u64,
    ticks: u64,
}

impl KinematicPlant {
    /// A plant standing at `(base, q)`, ticking every `dt` seconds.
    pub fn new(base: Pose, q: [f64; NQ], dt: f64, noise: PlantNoise) -> Result<Self, JointError> {
        check_command(&q)?;
        if noise.zmp_delay_ticks > MAX_DELAY
            || noise.zmp_std.is_nan()
            || noise.zmp_std < 0.0
            || dt.is_nan()
            || dt <= 0.0
        {
            return Err(JointError::Backend(format!(
                "plant settings out of range: delay {} ticks (max {MAX_DELAY}), noise {} m, dt {dt}",
                noise.zmp_delay_ticks, noise.zmp_std
            )));
        }
        let mut data = Data::new(&MODEL);
        forward_kinematics(&MODEL, &mut data, &base, &SVector::from(q))
            .map_err(|e| JointError::Backend(e.to_string()))?;
        centroidal_map(&MODEL, &mut data);
        let anchor = 0;
        let world_from_anchor = frame_placement(&MODEL, &data, ROBOT.legs[anchor].sole_frame)
            .map_err(|e| JointError::Backend(e.to_string()))?;
        let zmp = [data.com.x, data.com.y];
        let weight = [0.0, 0.0, data.mass * GRAVITY];
        let s0 = world_from_anchor.translation.vector;
        let sensed = Sensed {
            zmp,
            force: weight,
            sole: [s0.x, s0.y, s0.z],
            sole_axes: *world_from_anchor.rotation.matrix(),
            anchor,
        };
        Ok(KinematicPlant {
            dt,
            q,
            qd: [0.0; NQ],
            base,
            anchor,
            world_from_anchor,
            data,
            h_prev: None,
            zmp_true: zmp,
            force: weight,
            delay: [sensed; MAX_DELAY + 1],
            delay_head: 0,
            noise,
            rng: noise.seed.max(1),
            ticks: 0,
        })
    }

    /// Base placement.
    pub fn base(&self) -> &Pose {
        &self.base
    }

    /// Kinematics of the plant's current state.
    pub fn data(&self) -> &Data<NQ, NV> {
        &self.data
    }

    /// The noiseless multibody ZMP of the last tick.
    pub fn zmp_true(&self) -> [f64; 2] {
        self.zmp_true
    }

    /// The foot the base hangs from (0 right, 1 left).
    pub fn anchor(&self) -> usize {
        self.anchor
    }

    fn gaussian(&mut self) -> f64 {
        // xorshift64* and Box–Muller
        let mut next = || {
            self.rng ^= self.rng >> 12;
            self.rng ^= self.rng << 25;
            self.rng ^= self.rng >> 27;
            ((self.rng.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5)
                / (1u64 << 53) as f64
        };
        let (u1, u2) = (next(), next());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }

    fn hang_from(&mut self, anchor: usize, q: &[f64; NQ]) -> Result<Pose, JointError> {
        let e = |e: walkmimic_core::kinematics::KinematicsError| JointError::Backend(e.to_string());
        forward_kinematics(
            &MODEL,
            &mut self.data,
            &Pose::identity(),
            &SVector::from(*q),
        )
        .map_err(e)?;
        let base_from_sole =
            frame_placement(&MODEL, &self.data, ROBOT.legs[anchor].sole_frame).map_err(e)?;
        Ok(self.world_from_anchor * base_from_sole.inverse())
    }
}

impl JointInterface for KinematicPlant {
    fn read(&mut self) -> Result<JointState, JointError> {
        let idx = (self.delay_head + MAX_DELAY + 1 - self.noise.zmp_delay_ticks) % (MAX_DELAY + 1);
        let sensed = self.delay[idx];
        let mut zmp = sensed.zmp;
        if self.noise.zmp_std > 0.0 {
            zmp[0] += self.noise.zmp_std * self.gaussian();
            zmp[1] += self.noise.zmp_std * self.gaussian();
        }
        // the wrench on the anchor foot about its sole origin
        let f = sensed.force;
        let r = [
            zmp[0] - sensed.sole[0],
            zmp[1] - sensed.sole[1],
            -sensed.sole[2],
        ];
        let torque = [
            r[1] * f[2] - r[2] * f[1],
            r[2] * f[0] - r[0] * f[2],
            r[0] * f[1] - r[1] * f[0],
        ];
        // in the sole's own axes, as the foot's sensor measures it
        let mut wrenches = [FootWrench::ZERO; 2];
        wrenches[sensed.anchor.min(1)] =
            FootWrench { force: f, torque }.rotated(&sensed.sole_axes.transpose());
        Ok(JointState {
            q: self.q,
            qd: self.qd,
            wrenches: Some(wrenches),
            zmp: Some(zmp),
        })
    }

    fn write(&mut self, q_cmd: &[f64; NQ]) -> Result<(), JointError> {
        check_command(q_cmd)?;
        let e = |e: walkmimic_core::kinematics::KinematicsError| JointError::Backend(e.to_string());
        let mut base = self.hang_from(self.anchor, q_cmd)?;
        // does the other foot sink below the anchor? then it carries the robot
        let other = 1 - self.anchor;
        forward_kinematics(&MODEL, &mut self.data, &base, &SVector::from(*q_cmd)).map_err(e)?;
        let other_pose =
            frame_placement(&MODEL, &self.data, ROBOT.legs[other].sole_frame).map_err(e)?;
        let dz = other_pose.translation.vector.z - self.world_from_anchor.translation.vector.z;
        // both feet on the ground: the one under the ZMP carries the weight
        // and stays put (the other, unloaded, may slide or lift)
        let on = |pose: &Pose, side: usize| {
            let sole = &ROBOT.legs[side].sole;
            let l = pose.inverse_transform_point(&nalgebra::Point3::new(
                self.zmp_true[0],
                self.zmp_true[1],
                pose.translation.vector.z,
            ));
            l.x >= sole.x_min && l.x <= sole.x_max && l.y >= sole.y_min && l.y <= sole.y_max
        };
        let load_moved = dz.abs() < GROUND_CONTACT
            && on(&other_pose, other)
            && !on(&self.world_from_anchor, self.anchor);
        if dz < -1e-4 || load_moved {
            self.anchor = other;
            self.world_from_anchor = other_pose;
            base = self.hang_from(other, q_cmd)?;
        }
        // generalised velocity by differences
        let mut v = SVector::<f64, NV>::zeros();
        let dp = (base.translation.vector - self.base.translation.vector) / self.dt;
        let dr = base.rotation * self.base.rotation.inverse();
        let w: Vector3<f64> = rotation_vector(dr.matrix()) / self.dt;
        for k in 0..3 {
            v[k] = dp[k];
            v[3 + k] = w[k];
        }
        for j in 0..NQ {
            self.qd[j] = (q_cmd[j] - self.q[j]) / self.dt;
            v[6 + j] = self.qd[j];
        }
        self.q = *q_cmd;
        self.base = base;
        forward_kinematics(&MODEL, &mut self.data, &base, &SVector::from(self.q)).map_err(e)?;
        centroidal_map(&MODEL, &mut self.data);
        let h = self.data.a_g * v;
        if let Some(h_prev) = self.h_prev {
            let hd: [f64; 6] = ((h - h_prev) / self.dt).into();
            // ground at z = 0
            if let Some((f, p)) = multibody_zmp(self.data.mass, self.data.com.into(), 0.0, &hd) {
                self.force = f;
                self.zmp_true = p;
            }
        }
        self.h_prev = Some(h);
        self.delay_head = (self.delay_head + 1) % (MAX_DELAY + 1);
        let s0 = self.world_from_anchor.translation.vector;
        self.delay[self.delay_head] = Sensed {
            zmp: self.zmp_true,
            force: self.force,
            sole: [s0.x, s0.y, s0.z],
            sole_axes: *self.world_from_anchor.rotation.matrix(),
            anchor: self.anchor,
        };
        self.ticks += 1;
        Ok(())
    }

    fn name(&self) -> &str {
        "kinematic"
    }

    fn clock(&self) -> RobotClock {
        RobotClock::Steps
    }
}
