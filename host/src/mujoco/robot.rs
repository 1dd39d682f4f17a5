//! [`MujocoRobot`]: MuJoCo as a robot the controller drives exactly as it
//! would drive TORO — joint position commands out (to the position servos),
//! joint encoders and foot force/torque sensors in.
//!
//! # The foot wrenches
//! Each ankle sensor (a MuJoCo `force` + `torque` pair at a site on the
//! ankle axes, fixed to the foot body) measures the wrench the leg exerts
//! on the foot, `(f_s, τ_s)` about the site `p_s`, in the site's axes. Like
//! a real robot's driver, [`MujocoRobot::read`] turns it into the wrench
//! the ground exerts on the foot by static compensation of the foot's own
//! weight (mass `m_f`, centre of mass `c_f`, both from the model; the foot
//! body is everything below the sensor), rotates it into world axes with
//! the sole orientation (a perfect IMU + encoder estimate) and reduces it
//! to the sole frame origin `s`:
//! ```text
//! f_g = −R f_s − m_f g,            g = (0, 0, −9.81)
//! τ_g(p_s) = −R τ_s − (c_f − p_s) × m_f g
//! τ_g(s) = τ_g(p_s) + (p_s − s) × f_g
//! ```
//! The controller turns these into the ZMP with
//! [`walkmimic_core::control::balance::zmp_from_wrenches`], exactly as it
//! would TORO's. The foot's inertial force in swing (mass × acceleration,
//! a few newtons) is not compensated, as on the real robot.
//!
//! # Ground truth
//! After every tick the backend also evaluates the contacts themselves
//! ([`ContactState`]): the force on each sole from MuJoCo's contact
//! forces, the centre of pressure, the sole placements, and whether any
//! geom other than the two sole boxes touches the ground — which, with a
//! pelvis lower than [`FALL_PELVIS_HEIGHT`], is a fall ([`Fall`]).
use super::model::{Mjcf, ModelError, PhysicsParams};
use crate::joint::{JointError, JointInterface, JointState, RobotClock, check_command};
use mujoco_rs::prelude::*;
use walkmimic_core::control::balance::{FootWrench, GRAVITY, zmp_from_wrenches};
use walkmimic_core::kinematics::Pose;
use walkmimic_core::robot::{NQ, ROBOT};

/// How long the robot stands, holding its initial pose, before the clock
/// starts (s).
pub const SETTLE_TIME: f64 = 0.5;

/// A pelvis (base body origin) lower than this (m) is a fall.
pub const FALL_PELVIS_HEIGHT: f64 = 0.6;

/// A push on the base body: a force (world axes, at the base body's centre
/// of mass) over a time window, at full strength in between its ramps: it
/// rises linearly over the first `ramp` seconds and falls over the last
/// (`ramp` 0: a constant force, a shove).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Push {
    /// Start (s, simulation time).
    pub start: f64,
    /// Duration (s).
    pub duration: f64,
    /// Force at full strength (N, world axes).
    pub force: [f64; 3],
    /// Rise and fall time (s, at most half the duration).
    pub ramp: f64,
}

impl Push {
    /// A constant force (no ramps).
    pub const fn shove(start: f64, duration: f64, force: [f64; 3]) -> Push {
        Push {
            start,
            duration,
            force,
            ramp: 0.0,
        }
    }

    /// The impulse (N s).
    pub fn impulse(&self) -> [f64; 3] {
        self.force.map(|f| f * (self.duration - self.ramp))
    }

    /// The force at time `t` (N).
    pub fn force_at(&self, t: f64) -> [f64; 3] {
        let (s, e) = (t - self.start, self.start + self.duration - t);
        if s < 0.0 || e <= 0.0 {
            return [0.0; 3];
        }
        let w = if self.ramp > 0.0 {
            (s.min(e) / self.ramp).min(1.0)
        } else {
            1.0
        };
        self.force.map(|f| w * f)
    }
}

/// Why the robot fell.
#[derive(Clone, Debug, PartialEq)]
pub enum FallReason {
    /// The pelvis came lower than [`FALL_PELVIS_HEIGHT`] (its height, m).
    PelvisLow(f64),
    /// A geom other than the soles touched the ground (its name).
    Contact(String),
}

impl std::fmt::Display for FallReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FallReason::PelvisLow(z) => {
                write!(f, "pelvis at {z:.3} m, below {FALL_PELVIS_HEIGHT} m")
            }
            FallReason::Contact(g) => write!(f, "'{g}' touched the ground"),
        }
    }
}

/// The first fall of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct Fall {
    /// Simulation time (s).
    pub time: f64,
    /// Why.
    pub reason: FallReason,
}

/// The contacts after a tick (ground truth from MuJoCo's contact forces).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactState {
    /// Ground wrench on each sole from the contact forces, about the sole
    /// origin, world axes.
    pub wrench: [FootWrench; 2],
    /// Contact points per sole.
    pub points: [usize; 2],
    /// Sole origin (world) per foot.
    pub sole: [[f64; 3]; 2],
    /// Sole heading (yaw, rad) per foot.
    pub sole_yaw: [f64; 2],
    /// Largest sole tilt from horizontal (rad) per foot.
    pub sole_tilt: [f64; 2],
    /// Sole axes per foot: world from sole, rows as MuJoCo stores them
    /// (`axes[r][c]`, column `c` the sole's axis `c` in the world).
    pub sole_axes: [[[f64; 3]; 3]; 2],
    /// Centre of pressure of each sole's own ground contacts on the ground
    /// plane (None when the sole carries less than
    /// `balance::MIN_NORMAL_FORCE`).
    pub foot_cop: [Option<[f64; 2]>; 2],
    /// Centre of pressure of all ground contacts (None in the air).
    pub cop: Option<[f64; 2]>,
    /// The ZMP from the F/T sensors, with the true sole positions.
    pub zmp_sensor: Option<[f64; 2]>,
    /// Contacts of the ground with anything but the soles.
    pub other_contacts: usize,
    /// Pelvis (base body origin) height (m).
    pub pelvis_z: f64,
    /// Base body origin (world).
    pub pelvis: [f64; 3],
    /// Whole-body centre of mass (world).
    pub com: [f64; 3],
}

#[derive(Clone, Debug)]
struct Indices {
    qpos: [usize; NQ],
    dof: [usize; NQ],
    act: [usize; NQ],
    base_body: usize,
    foot_body: [usize; 2],
    sole_geom: [usize; 2],
    sole_site: [usize; 2],
    ft_site: [usize; 2],
    force_adr: [usize; 2],
    torque_adr: [usize; 2],
    imu_quat: usize,
    imu_gyro: usize,
    imu_acc: usize,
    floor: usize,
}

/// The IMU at the pelvis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Imu {
    /// Orientation (w, x, y, z), world from pelvis.
    pub quat: [f64; 4],
    /// Angular velocity (rad/s, pelvis axes).
    pub gyro: [f64; 3],
    /// Specific force (m/s², pelvis axes).
    pub acc: [f64; 3],
}

/// A recorded frame of the simulation (for snapshots).
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Simulation time (s).
    pub time: f64,
    /// MuJoCo `qpos`.
    pub qpos: Vec<f64>,
}

/// MuJoCo driven like TORO (see the module docs).
pub struct MujocoRobot {
    data: MjData<Box<MjModel>>,
    ix: Indices,
    mjcf: Mjcf,
    params: PhysicsParams,
    dt: f64,
    substeps: usize,
    zmp_feedback: bool,
    push: Option<Push>,
    contact: ContactState,
    fall: Option<Fall>,
    frames: Vec<Frame>,
    frame_every: usize,
    ticks: u64,
    names: Vec<String>,
    time_offset: f64,
    // velocity feed-forward per joint: f · kv / kp (s), controller order
    lead: [f64; NQ],
    // the last command (the feed-forward's velocity)
    last_cmd: [f64; NQ],
}

fn id(model: &MjModel, ty: MjtObjBase, name: &str) -> Result<usize, ModelError> {
    model
        .name_to_id(ty, name)
        .ok_or_else(|| ModelError::Missing(format!("{ty:?} '{name}'")))
}

fn mat(m: &[f64; 9]) -> [[f64; 3]; 3] {
    [[m[0], m[1], m[2]], [m[3], m[4], m[5]], [m[6], m[7], m[8]]]
}

fn mul(r: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [
        r[0][0] * v[0] + r[0][1] * v[1] + r[0][2] * v[2],
        r[1][0] * v[0] + r[1][1] * v[1] + r[1][2] * v[2],
        r[2][0] * v[0] + r[2][1] * v[1] + r[2][2] * v[2],
    ]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

impl MujocoRobot {
    /// Loads the generated model, places the robot at `(base, q)`
    /// (`world_from_base`, joint angles in controller order) at rest and
    /// lets it settle for [`SETTLE_TIME`] holding `q`; the clock then
    /// starts at zero. `dt` is the control period (a whole multiple of the
    /// physics step).
    pub fn new(
        mjcf: Mjcf,
        params: PhysicsParams,
        base: &Pose,
        q: &[f64; NQ],
        dt: f64,
    ) -> Result<Self, ModelError> {
        let mut robot = Self::placed(mjcf, params, base, q, dt)?;
        robot.settle(q);
        Ok(robot)
    }

    /// [`MujocoRobot::new`] without settling: the state is exactly
    /// `(base, q)` at rest, time zero.
    pub fn placed(
        mjcf: Mjcf,
        params: PhysicsParams,
        base: &Pose,
        q: &[f64; NQ],
        dt: f64,
    ) -> Result<Self, ModelError> {
        check_command(q).map_err(|e| ModelError::Compile(format!("initial pose: {e}")))?;
        let ratio = dt / params.timestep;
        let substeps = ratio.round();
        if !(dt > 0.0 && substeps >= 1.0 && (ratio - substeps).abs() < 1e-6) {
            return Err(ModelError::Parameter {
                name: "control period / physics time step (must be a whole number)",
                value: ratio,
            });
        }
        let model =
            MjModel::from_xml_string(&mjcf.xml).map_err(|e| ModelError::Compile(e.to_string()))?;
        let n = &mjcf.names;
        let mut qpos = [0; NQ];
        let mut dof = [0; NQ];
        let mut act = [0; NQ];
        if n.joints.len() != NQ {
            return Err(ModelError::Missing(format!(
                "{} leg joints (the model has {})",
                NQ,
                n.joints.len()
            )));
        }
        for (j, name) in n.joints.iter().enumerate() {
            let jid = id(&model, MjtObjBase::mjOBJ_JOINT, name)?;
            qpos[j] = model.jnt_qposadr()[jid] as usize;
            dof[j] = model.jnt_dofadr()[jid] as usize;
            act[j] = id(&model, MjtObjBase::mjOBJ_ACTUATOR, &format!("{name}_servo"))?;
        }
        let sensor = |name: &str| -> Result<usize, ModelError> {
            let s = id(&model, MjtObjBase::mjOBJ_SENSOR, name)?;
            Ok(model.sensor_adr()[s] as usize)
        };
        let ix = Indices {
            qpos,
            dof,
            act,
            base_body: id(&model, MjtObjBase::mjOBJ_BODY, &n.base_body)?,
            foot_body: [
                id(&model, MjtObjBase::mjOBJ_BODY, &n.foot_bodies[0])?,
                id(&model, MjtObjBase::mjOBJ_BODY, &n.foot_bodies[1])?,
            ],
            sole_geom: [
                id(&model, MjtObjBase::mjOBJ_GEOM, &n.sole_geoms[0])?,
                id(&model, MjtObjBase::mjOBJ_GEOM, &n.sole_geoms[1])?,
            ],
            sole_site: [
                id(&model, MjtObjBase::mjOBJ_SITE, &n.sole_sites[0])?,
                id(&model, MjtObjBase::mjOBJ_SITE, &n.sole_sites[1])?,
            ],
            ft_site: [
                id(&model, MjtObjBase::mjOBJ_SITE, &n.ft_sites[0])?,
                id(&model, MjtObjBase::mjOBJ_SITE, &n.ft_sites[1])?,
            ],
            force_adr: [sensor("r_ft_force")?, sensor("l_ft_force")?],
            torque_adr: [sensor("r_ft_torque")?, sensor("l_ft_torque")?],
            imu_quat: sensor("imu_quat")?,
            imu_gyro: sensor("imu_gyro")?,
            imu_acc: sensor("imu_acc")?,
            floor: id(&model, MjtObjBase::mjOBJ_GEOM, &n.floor)?,
        };
        let ngeom = model.ffi().ngeom as usize;
        let names = (0..ngeom)
            .map(|g| {
                model
                    .id_to_name(MjtObjBase::mjOBJ_GEOM, g)
                    .map(str::to_string)
                    .unwrap_or_else(|| {
                        let b = model.geom_bodyid()[g] as usize;
                        let body = model.id_to_name(MjtObjBase::mjOBJ_BODY, b).unwrap_or("?");
                        format!("a geom of body '{body}'")
                    })
            })
            .collect();
        let mut lead = [0.0; NQ];
        for leg in &ROBOT.legs {
            for (g, &j) in params.gains.iter().zip(&leg.joints) {
                lead[j] = params.velocity_feedforward * g.kv / g.kp;
            }
        }
        let data = MjData::new(Box::new(model));
        let mut robot = MujocoRobot {
            data,
            ix,
            mjcf,
            params,
            dt,
            substeps: substeps as usize,
            zmp_feedback: true,
            push: None,
            contact: ContactState {
                wrench: [FootWrench::ZERO; 2],
                points: [0; 2],
                sole: [[0.0; 3]; 2],
                sole_yaw: [0.0; 2],
                sole_tilt: [0.0; 2],
                sole_axes: [[[0.0; 3]; 3]; 2],
                foot_cop: [None; 2],
                cop: None,
                zmp_sensor: None,
                other_contacts: 0,
                pelvis_z: 0.0,
                pelvis: [0.0; 3],
                com: [0.0; 3],
            },
            fall: None,
            frames: Vec::new(),
            frame_every: 20,
            ticks: 0,
            names,
            time_offset: 0.0,
            lead,
            last_cmd: [0.0; NQ],
        };
        robot.place(base, q);
        Ok(robot)
    }

    /// Puts the robot at `(base, q)` at rest, servos commanding `q`.
    fn place(&mut self, base: &Pose, q: &[f64; NQ]) {
        self.data.reset();
        let t = base.translation.vector;
        let r = nalgebra::UnitQuaternion::from_rotation_matrix(&base.rotation);
        {
            let qpos = self.data.qpos_mut();
            qpos[0] = t.x;
            qpos[1] = t.y;
            qpos[2] = t.z;
            qpos[3] = r.w;
            qpos[4] = r.i;
            qpos[5] = r.j;
            qpos[6] = r.k;
            for (&adr, &qj) in self.ix.qpos.iter().zip(q) {
                qpos[adr] = qj;
            }
        }
        self.set_ctrl(q);
        self.data.forward();
        self.update_contact();
        self.record_frame();
    }

    /// The servo set points (joint positions, controller order), holding
    /// still: no feed-forward.
    fn set_ctrl(&mut self, q: &[f64; NQ]) {
        self.last_cmd = *q;
        self.command(q);
    }

    /// A command with the servos' velocity feed-forward: the set point
    /// `q + f (kv / kp) q̇_cmd` gives `τ = kp (q − q_j) + kv (f q̇_cmd − q̇_j)`
    /// (the actuator clamps it to the joint range).
    fn command(&mut self, q: &[f64; NQ]) {
        let ctrl = self.data.ctrl_mut();
        for (k, (&a, &qj)) in self.ix.act.iter().zip(q).enumerate() {
            ctrl[a] = qj + self.lead[k] * (qj - self.last_cmd[k]) / self.dt;
        }
        self.last_cmd = *q;
    }

    /// Lets the robot settle for [`SETTLE_TIME`] with the servos holding
    /// `q` (the soles sink into the ground and the servos deflect under the
    /// weight), then starts the clock at zero.
    fn settle(&mut self, q: &[f64; NQ]) {
        let steps = (SETTLE_TIME / self.params.timestep).round() as usize;
        self.set_ctrl(q);
        for _ in 0..steps {
            self.data.step();
        }
        self.data.forward();
        self.time_offset = self.data.ffi().time;
        self.fall = None;
        self.frames.clear();
        self.update_contact();
        self.record_frame();
    }

    /// The generated model.
    pub fn mjcf(&self) -> &Mjcf {
        &self.mjcf
    }

    /// The physics parameters.
    pub fn params(&self) -> &PhysicsParams {
        &self.params
    }

    /// The compiled MuJoCo model.
    pub fn model(&self) -> &MjModel {
        self.data.model()
    }

    /// The MuJoCo data (state).
    pub fn data(&self) -> &MjData<Box<MjModel>> {
        &self.data
    }

    /// Simulation time (s).
    pub fn time(&self) -> f64 {
        self.data.ffi().time - self.time_offset
    }

    /// Physics steps per control tick.
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// Whether [`JointInterface::read`] reports the foot wrenches (the
    /// controller's measured ZMP). Off: the controller gets no measured
    /// ZMP, so its balance feedback (\[P\] eq. 15) sees no ZMP error.
    pub fn set_zmp_feedback(&mut self, on: bool) {
        self.zmp_feedback = on;
    }

    /// Schedules a push (replaces any earlier one).
    pub fn set_push(&mut self, push: Option<Push>) {
        self.push = push;
    }

    /// Records a snapshot frame every `ticks` control ticks (0: never).
    pub fn set_frame_interval(&mut self, ticks: usize) {
        self.frame_every = ticks;
    }

    /// The recorded frames.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// The contacts after the last tick.
    pub fn contact(&self) -> &ContactState {
        &self.contact
    }

    /// The first fall, if any.
    pub fn fall(&self) -> Option<&Fall> {
        self.fall.as_ref()
    }

    /// The IMU reading.
    pub fn imu(&self) -> Imu {
        let s = self.data.sensordata();
        let q = self.ix.imu_quat;
        let g = self.ix.imu_gyro;
        let a = self.ix.imu_acc;
        Imu {
            quat: [s[q], s[q + 1], s[q + 2], s[q + 3]],
            gyro: [s[g], s[g + 1], s[g + 2]],
            acc: [s[a], s[a + 1], s[a + 2]],
        }
    }

    /// The pelvis roll and pitch against gravity (rad, `R = R_z R_y R_x`),
    /// from the IMU's orientation.
    pub fn pelvis_tilt(&self) -> [f64; 2] {
        let [w, x, y, z] = self.imu().quat;
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
        let (roll, pitch, _) = q.euler_angles();
        [roll, pitch]
    }

    /// The joint torques the servos apply (N m, controller order).
    pub fn servo_torques(&self) -> [f64; NQ] {
        let f = self.data.actuator_force();
        let mut t = [0.0; NQ];
        for j in 0..NQ {
            t[j] = f[self.ix.act[j]];
        }
        t
    }

    /// The foot wrenches from the F/T sensors (see the module docs).
    pub fn sensor_wrenches(&self) -> [FootWrench; 2] {
        let s = self.data.sensordata();
        let site_xpos = self.data.site_xpos();
        let site_xmat = self.data.site_xmat();
        let xipos = self.data.xipos();
        let mass = self.data.model().body_mass();
        let mut out = [FootWrench::ZERO; 2];
        for i in 0..2 {
            let r = mat(&site_xmat[self.ix.ft_site[i]]);
            let p_s = site_xpos[self.ix.ft_site[i]];
            let sole = site_xpos[self.ix.sole_site[i]];
            let fa = self.ix.force_adr[i];
            let ta = self.ix.torque_adr[i];
            let f_s = mul(&r, [s[fa], s[fa + 1], s[fa + 2]]);
            let t_s = mul(&r, [s[ta], s[ta + 1], s[ta + 2]]);
            let m = mass[self.ix.foot_body[i]];
            let w = [0.0, 0.0, -m * GRAVITY];
            let c = xipos[self.ix.foot_body[i]];
            let f_g = [-f_s[0] - w[0], -f_s[1] - w[1], -f_s[2] - w[2]];
            let tw = cross(sub(c, p_s), w);
            let t_site = [-t_s[0] - tw[0], -t_s[1] - tw[1], -t_s[2] - tw[2]];
            let t_sole = add(t_site, cross(sub(p_s, sole), f_g));
            out[i] = FootWrench {
                force: f_g,
                torque: t_sole,
            };
        }
        out
    }

    /// [`Self::sensor_wrenches`] in each sole's own axes (what
    /// [`JointState::wrenches`] carries).
    pub fn sensor_wrenches_sole_axes(&self) -> [FootWrench; 2] {
        let site_xmat = self.data.site_xmat();
        let mut out = self.sensor_wrenches();
        for (i, w) in out.iter_mut().enumerate() {
            // MuJoCo's row-major world-from-sole, transposed: sole from world
            let world_from_sole =
                nalgebra::Matrix3::from_row_slice(&site_xmat[self.ix.sole_site[i]]);
            *w = w.rotated(&world_from_sole.transpose());
        }
        out
    }

    fn update_contact(&mut self) {
        let site_xpos = self.data.site_xpos();
        let site_xmat = self.data.site_xmat();
        let mut sole = [[0.0; 3]; 2];
        let mut yaw = [0.0; 2];
        let mut tilt = [0.0; 2];
        let mut axes = [[[0.0; 3]; 3]; 2];
        for i in 0..2 {
            sole[i] = site_xpos[self.ix.sole_site[i]];
            let r = mat(&site_xmat[self.ix.sole_site[i]]);
            axes[i] = r;
            yaw[i] = r[1][0].atan2(r[0][0]);
            tilt[i] = r[2][2].clamp(-1.0, 1.0).acos();
        }
        let mut wrench = [FootWrench::ZERO; 2];
        let mut points = [0usize; 2];
        let mut other = 0usize;
        let mut first_other: Option<usize> = None;
        let ncon = self.data.ffi().ncon as usize;
        for c in 0..ncon {
            let con = &self.data.contact()[c];
            let (g1, g2) = (con.geom1 as usize, con.geom2 as usize);
            let (robot_geom, sign) = if g1 == self.ix.floor {
                (g2, 1.0)
            } else if g2 == self.ix.floor {
                (g1, -1.0)
            } else {
                continue;
            };
            let foot = self.ix.sole_geom.iter().position(|&g| g == robot_geom);
            let Some(i) = foot else {
                other += 1;
                first_other.get_or_insert(robot_geom);
                continue;
            };
            let f_local = self.data.contact_force(c);
            let fr = &con.frame;
            // world force on geom2 = frame^T f (rows of `frame` are the axes)
            let mut f = [0.0; 3];
            for k in 0..3 {
                f[k] =
                    sign * (fr[k] * f_local[0] + fr[3 + k] * f_local[1] + fr[6 + k] * f_local[2]);
            }
            let w = &mut wrench[i];
            w.force = add(w.force, f);
            w.torque = add(w.torque, cross(sub(con.pos, sole[i]), f));
            points[i] += 1;
        }
        let cop = zmp_from_wrenches(sole, wrench, 0.0);
        let foot_cop =
            [0, 1].map(|i| zmp_from_wrenches([sole[i]; 2], [wrench[i], FootWrench::ZERO], 0.0));
        let sensor = self.sensor_wrenches();
        let zmp_sensor = zmp_from_wrenches(sole, sensor, 0.0);
        let pelvis = self.data.xpos()[self.ix.base_body];
        let com = self.data.subtree_com()[0];
        self.contact = ContactState {
            wrench,
            points,
            sole,
            sole_yaw: yaw,
            sole_tilt: tilt,
            sole_axes: axes,
            foot_cop,
            cop,
            zmp_sensor,
            other_contacts: other,
            pelvis_z: pelvis[2],
            pelvis,
            com,
        };
        if self.fall.is_none() {
            let time = self.time();
            if pelvis[2] < FALL_PELVIS_HEIGHT {
                self.fall = Some(Fall {
                    time,
                    reason: FallReason::PelvisLow(pelvis[2]),
                });
            } else if let Some(g) = first_other {
                self.fall = Some(Fall {
                    time,
                    reason: FallReason::Contact(
                        self.names
                            .get(g)
                            .cloned()
                            .unwrap_or_else(|| format!("geom {g}")),
                    ),
                });
            }
        }
    }

    fn record_frame(&mut self) {
        self.frames.push(Frame {
            time: self.time(),
            qpos: self.data.qpos().to_vec(),
        });
    }

    /// Advances the physics by one control period with the current
    /// commands (and the push, when one is due).
    fn advance(&mut self) {
        for _ in 0..self.substeps {
            let t = self.time();
            let force = self.push.map_or([0.0; 3], |p| p.force_at(t));
            {
                let x = &mut self.data.xfrc_applied_mut()[self.ix.base_body];
                x[0] = force[0];
                x[1] = force[1];
                x[2] = force[2];
            }
            self.data.step();
        }
        self.ticks += 1;
        self.update_contact();
        if self.frame_every > 0 && self.ticks.is_multiple_of(self.frame_every as u64) {
            self.record_frame();
        }
    }

    /// The joint positions and velocities (encoders, controller order).
    pub fn joints(&self) -> ([f64; NQ], [f64; NQ]) {
        let qpos = self.data.qpos();
        let qvel = self.data.qvel();
        let mut q = [0.0; NQ];
        let mut qd = [0.0; NQ];
        for j in 0..NQ {
            q[j] = qpos[self.ix.qpos[j]];
            qd[j] = qvel[self.ix.dof[j]];
        }
        (q, qd)
    }

    /// The control period (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }
}

impl JointInterface for MujocoRobot {
    fn read(&mut self) -> Result<JointState, JointError> {
        let (q, qd) = self.joints();
        if let Some(j) = q.iter().chain(&qd).position(|v| !v.is_finite()) {
            return Err(JointError::Backend(format!(
                "MuJoCo state is not finite (joint {}) at t = {:.3} s: the simulation diverged",
                j % NQ,
                self.time()
            )));
        }
        let (wrenches, zmp) = if self.zmp_feedback {
            (Some(self.sensor_wrenches_sole_axes()), self.contact.cop)
        } else {
            (None, None)
        };
        Ok(JointState {
            q,
            qd,
            wrenches,
            zmp,
        })
    }

    fn write(&mut self, q_cmd: &[f64; NQ]) -> Result<(), JointError> {
        check_command(q_cmd)?;
        self.command(q_cmd);
        self.advance();
        Ok(())
    }

    fn name(&self) -> &str {
        "mujoco"
    }

    fn clock(&self) -> RobotClock {
        RobotClock::Steps
    }
}
