//! The walking-imitation QP (\[P\] eq. 4–14) and the conventional baseline
//! (\[P\] V-A), assembled each tick from the kinematics and the references.
//!
//! # Problem
//! The variables are the generalised velocities `v = [ṗ_base; ω_base; q̇]`
//! (`NV = 18` for TORO; base velocities in world axes, see
//! [`crate::kinematics`]). The imitation QP is
//! ```text
//! min_v  w₁‖ω_ref,body − J_body,ori v‖² + w₂‖q̇_ref,knee − S_knee v‖²
//!        + w₃‖ẋ_ref,swing,xz − J_swing,xz v‖² + λ‖v‖²                  [P] (4)
//!        + w_k‖A_G,ang v‖² + w_s‖q̇ − q̇_prev‖²   (momentum, smoothing; not in [P])
//! s.t.   J_com,xy v = u                         (balance, [P] eq. 15)
//!        J_foot,y,ori v = ẋ_ref,foot,y,ori      (both feet)
//!        J_foot,xz v = h ẋ_ref,xz + (1 − h) J_foot,xz v_static
//!                                               (dynamic, [P] eq. 14)
//!        z̈_min Δt + ż_prev ≤ J_com,z v ≤ z̈_max Δt + ż_prev   ([P] eq. 11, 13)
//!        J_foot,z v ≥ −√(2 a_f (z − z_ground))  (each foot with h < 1)
//!        n_e · p_ZMP(v) ≥ n_e · a_e + m,  f_z(v) ≥ 0.2 M g
//!                                               (each support polygon edge e; not in [P])
//!        lb ≤ v ≤ ub  (joint velocity and position limits, knee [P] eq. 7,
//!                      body roll/pitch within ±θ_max, joint accelerations
//!                      |q̇ − q̇_prev| ≤ a Δt; not in [P])
//! ```
//! Every velocity reference carries a position feedback term so the tasks
//! do not drift: `ẋ_ref = ẋ_d + K (x_d − x)` (for orientations the error
//! is the rotation vector of `R_d Rᵀ`). A foot's x/z rows use the axes of
//! its target footprint (x along the footprint heading, z up), so turning
//! walks need no special case. A foot in contact has `h = 1` and a zero
//! velocity target: it stays where its footprint is.
//!
//! Knee bound (\[P\] eq. 7, with the minus sign eq. 6 lacks as printed):
//! `max(q̇_min, (q_s − q)/Δt, −sqrt(2 (q − q_s) q̈_max)) ≤ q̇_knee`.
//! Every joint also has `(q_min − q)/Δt ≤ q̇ ≤ (q_max − q)/Δt`, so the
//! integrated command never leaves the position limits, and approaches
//! them no faster than `√(2 a (q − q_min))` ([`QpParams::limit_deceleration`]).
//!
//! Terms beyond \[P\], found necessary on the kinematic plant,
//! whose multibody ZMP shows what the paper's kinematic tasks leave open:
//! - **Floor.** A foot whose x/z target is off (swing, and while `h`
//!   switches) has no height task; the knee-led swing dipped it up to
//!   0.5 mm under the ground, where a real floor takes the weight (the
//!   plant then hangs the robot from that foot, and the ZMP leaves the
//!   stance foot). The row keeps it above ground, approaching it with at
//!   most [`QpParams::floor_acc_max`]. Every foot off the ground has it,
//!   also with its x/z target on (a relaxed landing went 4.6 mm under),
//!   then never asking more than the target's own vertical velocity,
//!   which in turn is held to what reaches the floor within the tick. In
//!   an imitation swing the floor is raised to a clearance profile
//!   ([`TrackerParams::swing_clearance`](super::TrackerParams::swing_clearance)),
//!   and through a swing at least to the height the foot stood at: the
//!   soles of the reference state stand some 20–40 µm above the pattern's
//!   ground, and a released trailing foot whose rows the ladder relaxed
//!   came down those micrometres within three ticks, which on the
//!   kinematic plant lifts the robot off the other foot (dataset 1: a
//!   multibody ZMP 48 m out for a tick).
//! - **Angular momentum.** Knee tracking with the COM and the feet
//!   prescribed moves the legs and the trunk against each other; the rate
//!   of the resulting centroidal angular momentum `k` shifts the ZMP by
//!   `k̇ / (M g)`. [`QpParams::w_momentum`] pulls `k` toward zero (humans
//!   keep theirs small while walking). On the built-in walk it raises the
//!   share of steady ticks with the ZMP 1 cm inside the feet from 67 % to
//!   92 % (knee μ 0.209 → 0.184).
//! - **Smoothing.** `w_s` (default 100) ties each joint velocity to the
//!   previous tick's, which softens what a lifted row or a relaxation does
//!   to the command (balanced share 91.2 % → 92.1 %, largest jump 3.07 →
//!   3.02 rad/s on the built-in walk).
//! - **ZMP rows.** The multibody ZMP of the command itself, from the rate
//!   of `A_G v` over the tick, stays [`QpParams::zmp_margin`] inside the
//!   polygon of the feet in contact (see `zmp_rows`: the condition times
//!   `f_z` is linear in `v`). The momentum cost only discourages what these
//!   rows forbid. With them (and the pattern's step limit) the share of
//!   steady ticks balanced on the built-in walk went from 97.2 % to 99.2 %,
//!   and on the recordings from 29–59 % to 62–98 %.
//! - **Body tilt.** With the ZMP rows hard, the trunk's angular momentum
//!   is the cheapest way to move the ZMP, and the trunk tipped up to 84°
//!   on the recordings; [`QpParams::body_tilt_max`] (1.5°) bounds roll and
//!   pitch as velocity bounds on the base, around the tilt reference
//!   (upright but when the hip strategy swings the trunk of a shoved
//!   robot, `control::hip`).
//!
//! - **Joint accelerations.** [`QpParams::acceleration_max`] (default
//!   100 rad/s², the limit `walkmimic run` shapes every command to) bounds
//!   each joint's change from the previous command. Without it the
//!   command jumped by up to 6 rad/s in a tick on 8–20 % of the walking
//!   ticks (the active set of the ZMP, floor and limit rows switching),
//!   which the live run's shaper clamped, so that run and simulation
//!   parted (ZMP within 2 cm of the polygon on 50–67 % of a live run's
//!   ticks).
//!
//! When a QP is infeasible, the first thing given up (imitation, with
//! acceleration bounds) is the COM x/y equality: it becomes a cost of
//! weight [`TrackerParams::com_relaxation_weight`](super::TrackerParams::com_relaxation_weight),
//! but only while the reference-state COM is within
//! [`TrackerParams::com_yield`](super::TrackerParams::com_yield) of the
//! pattern's (a COM allowed to yield for good drifted 3–14 cm in MuJoCo
//! and the robot fell). The ZMP rows bound how fast the COM velocity may
//! change; with the accelerations bounded too, the balance command `u`
//! often asks for more (it was infeasible on about half the ticks).
//! Then the COM-height row is lifted
//! ([`release_com_height`]), then a foot off the ground (swinging or
//! landing) gives up its
//! equalities as a cost ([`relax_foot`];
//! [`TrackerParams::swing_relaxation_weight`](super::TrackerParams::swing_relaxation_weight)),
//! then the ZMP rows' margin is spent (their
//! edges moved out onto the polygon's, [`widen_zmp`]), then the ZMP rows
//! are lifted ([`release_zmp`]; the normal-force row with them), and only
//! then are the acceleration bounds widened four-fold and dropped: a
//! command beyond them is clamped by the live run's shaper anyway (with
//! the bounds given up before the ZMP rows, a live run's ZMP was within
//! 2 cm of the polygon on 80–99.5 % of its ticks; after them, 88–99.7 %).
//! If that does not help, the equalities except those of the feet in contact
//! become weighted costs
//! ([`relax_equalities_except`]), and only then all of them
//! ([`relax_equalities`]), which can let a stance foot move. Keeping the
//! contact feet hard took the largest stance slip on the recordings from
//! 3–15 cm to at most 2.5 cm (imitation; 0 on the built-in walk).
//!
//! COM height acceleration (\[P\] eq. 10–11): with `e_m` the largest ZMP
//! error the vertical COM motion may cause (per axis, from the sole size),
//! `−e_m g² / (c_z |ẍ| + e_m g) ≤ z̈`, and `z̈ ≤ e_m g² / (c_z |ẍ| − e_m g)`
//! only when `c_z |ẍ| > e_m g`; otherwise eq. 10 does not bound `z̈` from
//! above (the upper side is `+∞`). The tighter of the x and y limits is used.
//!
//! The conventional baseline has the same footprints and COM pattern, the
//! COM height fixed, the body orientation fixed, no knee tracking, and all
//! tasks as equalities (COM x, y, z; body orientation; both feet's six
//! coordinates): 18 equalities for 18 variables.
use super::balance::{GRAVITY, SupportPolygon};
use crate::kinematics::{Data, frame_jacobian};
use crate::model::Side;
use crate::qp::Problem;
use crate::robot::{MODEL, NQ, NV, ROBOT};
use nalgebra::{Matrix3, Rotation3, SMatrix, SVector, Vector3};

/// Capacity of equality rows (the conventional QP needs `NV`).
pub const ME: usize = NV;
/// Capacity of general rows (the COM-height row, a floor row per foot, the
/// normal-force row and one row per edge of the support polygon, at most 8).
pub const MI: usize = 12;

/// The smallest ground reaction the ZMP rows allow by default, as a share
/// of the weight (`f_z ≥ 0.2 M g`, i.e. the COM falls at most at 0.8 g):
/// the rows are the ZMP condition multiplied by `f_z`, which holds only
/// while `f_z > 0` (and feet cannot pull on the ground). See
/// [`QpParams::min_normal_force_share`].
pub const MIN_NORMAL_FORCE_SHARE: f64 = 0.2;
/// Default joint acceleration limit (rad/s²) of every joint: URDFs carry
/// none. 100 rad/s² is within what a humanoid leg drive delivers unloaded
/// and above the peak joint accelerations of human walking (knee about
/// 60 rad/s² at normal speed). The host's command shaper holds the same
/// limit by default.
pub const DEFAULT_JOINT_ACCELERATION: f64 = 100.0;

/// The QP type of the controller.
pub type Qp = Problem<NV, ME, MI>;

/// Which controller builds the QP.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// \[P\] IV: knee tracking, free COM height, dynamic foot targets.
    Imitation,
    /// \[P\] V-A: everything an equality, COM height fixed.
    Conventional,
}

/// Tunable parameters of the QP, with documented defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QpParams {
    /// Body-orientation weight `w₁` (default 3000; \[P\] V-C uses 500).
    /// With both feet flat in double support, knees that follow the human
    /// give the two legs different vertical extents, which the trunk takes
    /// up as roll: with 500 it rolled up to 6.3° on the built-in walk;
    /// with 3000 the body error stays under 1.8° while walking (2.2° on the
    /// stopping step) at knee μ 0.184 (0.152 with 500).
    pub w_body: f64,
    /// Knee-tracking weight `w₂` (\[P\] V-C: 50).
    pub w_knee: f64,
    /// Swing-foot x/z weight `w₃ < w₂` (default 5).
    pub w_foot: f64,
    /// Weight of the centroidal angular momentum `k = A_G,ang v` toward
    /// zero (imitation only; default 100, 0 = off). The ZMP moves by `k̇ / (M g)`;
    /// humans keep their whole-body angular momentum small while walking.
    pub w_momentum: f64,
    /// Weight of a soft pull of the COM height toward the cart-table
    /// height of the pattern, `w ‖J_com,z v − k_com_z (c_z,ref − c_z)‖²`
    /// (imitation only; default 0, off: \[P\] IV-C leaves the height to
    /// the knees and only bounds its acceleration). With the feet and the
    /// trunk held, the stance knee sets the COM height, so a flatter COM
    /// costs knee tracking. Built-in walk (COM height range, knee μ): 0:
    /// 4.78 cm, 0.174; 3000: 3.97 cm, 0.196; 10⁴: 2.86 cm, 0.226;
    /// 3·10⁴: 2.11 cm, 0.311; 5·10⁴: 1.60 cm, 0.373 — \[P\] Table I's
    /// μ ≤ 0.2154 and a range under 2 cm do not hold together on TORO at
    /// its velocity limits.
    pub w_com_height: f64,
    /// Weight of a damping of the COM's vertical velocity,
    /// `w ‖J_com,z v‖²` (imitation only; default 0, off; on a physical
    /// robot [`crate::control::controller::PHYSICAL_IMITATION_W_COM_Z_VELOCITY`]).
    /// Unlike `w_com_height` it pulls toward no height: the stance knee
    /// still sets where the COM goes, only not as fast.
    pub w_com_z_velocity: f64,
    /// Regularisation `λ` of every velocity (default 1e-3).
    pub regularisation: f64,
    /// Position feedback gain of the foot tasks (1/s, default 20).
    pub k_foot: f64,
    /// Orientation feedback gain of the body (1/s, default 20).
    pub k_body: f64,
    /// Knee position feedback gain (1/s, default 20).
    pub k_knee: f64,
    /// COM height feedback gain of the conventional controller (1/s, default 20).
    pub k_com_z: f64,
    /// Knee singularity margin `q_s` (rad, \[P\]: 5°).
    pub knee_min: f64,
    /// Largest knee deceleration `q̈_knee,max` of \[P\] eq. 6 (rad/s², default 30).
    pub knee_acc_max: f64,
    /// Largest ZMP error allowed from the vertical COM motion, x (m; default:
    /// half the sole length minus 2 cm).
    pub e_pxm: f64,
    /// The same in y (m; default: half the sole width minus 1 cm).
    pub e_pym: f64,
    /// Deceleration (rad/s², default 40) with which a joint may approach
    /// its position limits: `√(2 a (q − q_lower)) ≥ −q̇` and the mirror,
    /// besides the one-tick bound `(q_lower − q)/Δt`. Without it a joint
    /// runs into its limit at full speed and stops within one tick.
    pub limit_deceleration: f64,
    /// Weight of the change of each joint velocity from the previous
    /// tick's, `w_s ‖q̇ − q̇_prev‖²` (default 100): smooths what a change of
    /// the active constraints (a relaxation, a lifted row) would make a
    /// jump.
    pub w_smooth: f64,
    /// Weight of the change of the command's own ZMP from the previous
    /// tick's, `w_p ‖Δp‖²` (imitation only; m⁻², default 1e4 on the
    /// kinematic plant, 0 = off; [`crate::control::controller::PHYSICAL_IMITATION_W_ZMP_CHANGE`]
    /// on a physical robot). The ZMP rows keep the command's multibody
    /// ZMP inside the polygon, and wherever they bind the QP's optimum
    /// sits at one of the polygon's corners; along an edge little else in
    /// the cost tells the corners apart, and the command jumped between
    /// two of them from one tick to the next (16 cm apart in the left
    /// turn, 30 cm across a double support of dataset-2 walk 2). The
    /// `Δp` here is that ZMP linearised about `f_z = M g`:
    /// `p_x = c_x − (c_z ḣ_x + k̇_y) / (M g)` (`p_y` likewise with
    /// `−k̇_x`), its rates over this tick and the previous one, so it is
    /// linear in `v`. On the seven walks (steady ticks with the measured
    /// ZMP under 1 cm inside / tick-to-tick reversals of the ZMP by more
    /// than 1 cm): 0: 51 / 4 918; 1e3: 29 / 453; 3e3: 27 / 330; 1e4:
    /// 12 / 272; 2e4: 34 / 298; 3e4: 136 / 1 638, knee μ 0-2.5 % higher
    /// with 1e4 (the turns 2.6 %). On MuJoCo 1e4 made the robot fall (`K_c`
    /// moved by 0.2 %) and 1e3 moved the sensor ZMP's outside ticks from
    /// 558 to 512 but the true centre of pressure's from 250 to 343: a
    /// robot with its own dynamics needs the command's ZMP free to answer
    /// the measured one.
    pub w_zmp_change: f64,
    /// Largest downward deceleration of a foot whose x/z target is off
    /// (m/s², default 5): its sole never goes below the ground, through
    /// the row `ż ≥ −√(2 a (z − z_ground))` (and `ż ≥ k_foot (z_ground − z)`
    /// once below). Without it the knee-led swing dips the foot under the
    /// ground, where on a real floor it would carry the robot.
    pub floor_acc_max: f64,
    /// Scale of the joint velocity limits (1 = the URDF's; \[P\]'s
    /// simulation released them; default 1).
    pub velocity_limit_scale: f64,
    /// Control period `Δt` (s, default 0.001).
    pub dt: f64,
    /// Whether the COM-height acceleration row (\[P\] eq. 13) is in the
    /// imitation QP (default true; off only for ablation studies).
    pub com_height_constraint: bool,
    /// Margin (m) the multibody ZMP of the commanded motion keeps inside
    /// the support polygon of the feet in contact (imitation only; default
    /// 0.015; `None`: no ZMP rows). See [`assemble`].
    pub zmp_margin: Option<f64>,
    /// Largest body roll/pitch error (rad; imitation only; default 1.5°;
    /// `None`: none): bounds on the base angular velocity,
    /// `θ̇_ref + k_body (−θ_max − θ) ≤ ω ≤ θ̇_ref + k_body (θ_max − θ)` per
    /// horizontal axis (`θ` the current error against the tilt reference,
    /// upright but for the hip strategy's [`TaskReference::body_tilt`],
    /// `θ̇_ref` its rate), so the ZMP rows cannot buy balance with an
    /// ever-growing trunk tilt.
    pub body_tilt_max: Option<f64>,
    /// Largest body yaw error against the feet's mean heading (rad;
    /// imitation only; default 1.5°; `None`: none): bounds on the base yaw
    /// rate, its reference `ψ̇_ref + k_body (ψ_ref − ψ)` `± k_body ψ_max`.
    /// With the yaw a cost only, the pelvis turned up to 10° away from the
    /// feet on the recordings (whole-leg hip-yaw rotations at the velocity
    /// limit when a knee-led swing saturated). With the bound the body
    /// error stays under 1.7° on every walk (1.44° on the built-in one;
    /// `table_one_body_orientation_on_every_walk`).
    pub body_yaw_max: Option<f64>,
    /// Largest joint acceleration of the command (rad/s², imitation only;
    /// default [`DEFAULT_JOINT_ACCELERATION`]; `None`: none): bounds
    /// `q̇_prev ± a Δt` on every joint velocity, intersected with the
    /// limits above. A QP infeasible within them first lets the COM x/y
    /// rows become a cost, then gives up the COM-height row, an airborne
    /// foot's equalities and the ZMP rows, and only then widens the bounds
    /// four-fold and drops them (the tracker's fallback ladder). Without
    /// them the QP's command jumped by up to 6 rad/s within a tick (the
    /// active set of the ZMP,
    /// floor and limit rows switching), which no drive follows and which
    /// `walkmimic run` had to clamp.
    pub acceleration_max: Option<f64>,
    /// The smallest ground reaction the imitation's ZMP rows allow, as a
    /// share of the weight (at least 0, below 1; default
    /// [`MIN_NORMAL_FORCE_SHARE`]): the row `f_z ≥ share · M g` bounds how
    /// fast the commanded COM may fall (`z̈ ≥ −(1 − share) g`), which
    /// \[P\] eq. 11 leaves free while the COM hardly accelerates
    /// horizontally. A physical robot holds more
    /// ([`crate::control::controller::PHYSICAL_IMITATION_MIN_NORMAL_FORCE_SHARE`]).
    pub min_normal_force_share: f64,
}

impl Default for QpParams {
    fn default() -> Self {
        let sole = ROBOT.legs[0].sole;
        QpParams {
            w_body: 3000.0,
            w_knee: 50.0,
            w_foot: 5.0,
            w_momentum: 100.0,
            w_smooth: 100.0,
            w_zmp_change: 1e4,
            w_com_height: 0.0,
            w_com_z_velocity: 0.0,
            regularisation: 1e-3,
            k_foot: 20.0,
            k_body: 20.0,
            k_knee: 20.0,
            k_com_z: 20.0,
            knee_min: 5.0_f64.to_radians(),
            knee_acc_max: 30.0,
            limit_deceleration: 40.0,
            floor_acc_max: 5.0,
            e_pxm: ((sole.x_max - sole.x_min) / 2.0 - 0.02).max(0.01),
            e_pym: ((sole.y_max - sole.y_min) / 2.0 - 0.01).max(0.005),
            velocity_limit_scale: 1.0,
            dt: 0.001,
            com_height_constraint: true,
            zmp_margin: Some(0.015),
            body_tilt_max: Some(1.5_f64.to_radians()),
            body_yaw_max: Some(1.5_f64.to_radians()),
            acceleration_max: Some(DEFAULT_JOINT_ACCELERATION),
            min_normal_force_share: MIN_NORMAL_FORCE_SHARE,
        }
    }
}

/// A parameter out of its range, with the value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum QpParamError {
    /// A weight or gain must be positive and finite.
    NotPositive {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// [`QpParams::min_normal_force_share`] must be at least 0 and below 1.
    NormalForceShare {
        /// Its value.
        value: f64,
    },
    /// `w₃` must be below `w₂` (\[P\] IV-B).
    FootWeightNotBelowKnee {
        /// `w₃`.
        w_foot: f64,
        /// `w₂`.
        w_knee: f64,
    },
}

impl core::fmt::Display for QpParamError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            QpParamError::NotPositive { name, value } => {
                write!(
                    f,
                    "QP parameter {name} = {value} must be positive and finite"
                )
            }
            QpParamError::NormalForceShare { value } => write!(
                f,
                "QP parameter min_normal_force_share = {value} must be at least 0 and below 1"
            ),
            QpParamError::FootWeightNotBelowKnee { w_foot, w_knee } => {
                write!(
                    f,
                    "foot weight w3 = {w_foot} must be below the knee weight w2 = {w_knee}"
                )
            }
        }
    }
}

impl QpParams {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), QpParamError> {
        let not_positive = |(name, value)| QpParamError::NotPositive { name, value };
        crate::param::positive(&[
            ("w_body", self.w_body),
            ("w_knee", self.w_knee),
            ("w_foot", self.w_foot),
            ("regularisation", self.regularisation),
            ("k_foot", self.k_foot),
            ("k_body", self.k_body),
            ("k_knee", self.k_knee),
            ("k_com_z", self.k_com_z),
            ("knee_min", self.knee_min),
            ("knee_acc_max", self.knee_acc_max),
            ("floor_acc_max", self.floor_acc_max),
            ("limit_deceleration", self.limit_deceleration),
            ("e_pxm", self.e_pxm),
            ("e_pym", self.e_pym),
            ("velocity_limit_scale", self.velocity_limit_scale),
            ("dt", self.dt),
        ])
        .map_err(not_positive)?;
        crate::param::nonnegative(&[
            ("w_momentum", self.w_momentum),
            ("w_smooth", self.w_smooth),
            ("w_zmp_change", self.w_zmp_change),
            ("w_com_height", self.w_com_height),
            ("w_com_z_velocity", self.w_com_z_velocity),
        ])
        .map_err(not_positive)?;
        if let Some(a) = self.acceleration_max {
            crate::param::positive(&[("acceleration_max", a)]).map_err(not_positive)?;
        }
        let share = self.min_normal_force_share;
        if !(0.0..1.0).contains(&share) {
            return Err(QpParamError::NormalForceShare { value: share });
        }
        if self.w_foot >= self.w_knee {
            return Err(QpParamError::FootWeightNotBelowKnee {
                w_foot: self.w_foot,
                w_knee: self.w_knee,
            });
        }
        Ok(())
    }
}

/// What one foot should do this tick (world frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootTarget {
    /// Desired sole-frame origin.
    pub position: [f64; 3],
    /// Its desired velocity.
    pub velocity: [f64; 3],
    /// Desired heading (the sole is kept parallel to the ground).
    pub yaw: f64,
    /// Desired yaw rate.
    pub yaw_rate: f64,
    /// Axis of the foot's x/z rows: the target footprint's heading.
    pub task_yaw: f64,
    /// Position and velocity the soft x/z cost (`w₃`, while `h < 1`)
    /// tracks; the x/z equality (while `h > 0`) tracks `position` and
    /// `velocity`. They differ at the start of a swing: the equality
    /// switches off from the contact's hold target (no jump), the soft
    /// cost follows the swing via points.
    pub soft: [[f64; 3]; 2],
    /// Activation `h` of the x/z equality (1: on, 0: off).
    pub h: f64,
    /// The foot gets the floor row: its x/z task is off or switching
    /// (`h < 1`), or it is off the ground at all (its x/z rows are
    /// equalities then, but relaxation may free them: a landing foot whose
    /// rows were relaxed went 4.6 mm under the floor on a recording, and
    /// the kinematic plant rolled onto it while it still moved forward).
    /// While the x/z target is on, the row never asks for more than the
    /// target's own vertical velocity.
    pub floor: bool,
    /// Height above the ground the floor row keeps the sole at, and its
    /// rate (m, m/s; zero but in an imitation swing, see
    /// [`TrackerParams::swing_clearance`](super::TrackerParams::swing_clearance)).
    pub clearance: [f64; 2],
    /// Roll and pitch of the sole against the floor, in the sole's axes
    /// (rad; the foot stabiliser's, zero otherwise).
    pub tilt: [f64; 2],
}

/// Everything the QP needs from the pattern, foot control and balance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskReference {
    /// Right, left (index [`Side::index`]).
    pub feet: [FootTarget; 2],
    /// Commanded horizontal COM velocity `u` (\[P\] eq. 15).
    pub com_velocity_xy: [f64; 2],
    /// Reference horizontal COM acceleration (for \[P\] eq. 11).
    pub com_acceleration_xy: [f64; 2],
    /// Fixed COM height of the conventional controller (m, world z).
    pub com_height: f64,
    /// Desired body heading (roll and pitch: [`TaskReference::body_tilt`]).
    pub body_yaw: f64,
    /// Desired body yaw rate.
    pub body_yaw_rate: f64,
    /// Desired body tilt away from upright (rad; rotation vector x, y in
    /// world axes, applied after the heading): the hip strategy's, zero
    /// but when a standing robot is shoved (see `control::hip`).
    pub body_tilt: [f64; 2],
    /// Its rate (rad/s).
    pub body_tilt_rate: [f64; 2],
    /// Knee references `(q, q̇)` per side (robot joint coordinates).
    pub knee: [[f64; 2]; 2],
    /// Support polygon of the feet in contact (world x, y).
    pub support: SupportPolygon,
    /// Ground height under the robot (world z): the lower of the two foot
    /// targets before the foot stabiliser raised either.
    pub ground: f64,
}

/// The current (reference-state) quantities the rows are built from.
pub struct Rows<'a> {
    /// Kinematics at the reference state (FK and COM Jacobian done).
    pub data: &'a Data<NQ, NV>,
    /// Both soles at the reference state (world; index [`Side::index`]):
    /// computed once per tick, shared by every QP of the tick.
    pub soles: &'a SoleKinematics,
    /// The Jacobians the foot rows use (those of `soles`, or a contact
    /// foot's over the tick).
    pub feet: &'a FootJacobians,
    /// Joint positions of the reference state.
    pub q: &'a [f64; NQ],
    /// The previous tick's commanded COM vertical velocity (eq. 12).
    pub com_z_velocity_prev: f64,
    /// The previous tick's commanded velocities ([`QpParams::w_smooth`]).
    pub v_prev: &'a [f64; NV],
    /// The centroidal momentum `h = A_G v` of the previous tick's command
    /// (linear, then angular about the COM; world axes).
    pub momentum_prev: &'a [f64; 6],
    /// Its rate over the previous tick, `(h_prev − h_prev,2) / Δt`
    /// ([`QpParams::w_zmp_change`]).
    pub momentum_rate_prev: &'a [f64; 6],
}

/// Placement and world-aligned frame Jacobian of each sole frame
/// (index [`Side::index`]) at one configuration.
#[derive(Clone, Copy, Debug)]
pub struct SoleKinematics {
    /// Sole placements (world from sole).
    pub pose: [crate::kinematics::Pose; 2],
    /// Sole frame Jacobians (6 × NV, see [`crate::kinematics`]).
    pub jacobian: [SMatrix<f64, 6, NV>; 2],
}

impl SoleKinematics {
    /// Both soles at rest at the origin (before the first update).
    pub fn new() -> Self {
        SoleKinematics {
            pose: [crate::kinematics::Pose::identity(); 2],
            jacobian: [SMatrix::zeros(); 2],
        }
    }

    /// Both soles of the configuration in `data` (after forward kinematics).
    pub fn update(
        &mut self,
        data: &Data<NQ, NV>,
    ) -> Result<(), crate::kinematics::KinematicsError> {
        for side in Side::BOTH {
            let i = side.index();
            let frame = ROBOT.legs[i].sole_frame;
            self.pose[i] = crate::kinematics::frame_placement(&MODEL, data, frame)?;
            frame_jacobian(&MODEL, data, frame, &mut self.jacobian[i])?;
        }
        Ok(())
    }
}

impl Default for SoleKinematics {
    fn default() -> Self {
        Self::new()
    }
}

/// The Jacobians the foot rows are written with, and what their velocity
/// targets add (see [`super::TrackerParams::contact_over_tick`]).
///
/// A command `v` holds for the whole tick, so a sole moves over it by
/// `∫ J(q(t)) v dt ≈ J(q + ½ v Δt) v Δt`, not by `J(q) v Δt`: the
/// difference `½ Δt ∂J/∂q (v, v)` is second order, but its change from
/// tick to tick follows every jump of `v`. For a foot in contact, whose
/// sole must not move over the tick, the rows use the midpoint Jacobian
/// linearised in `v` about the previous command `v⁻`: with `J⁺` the
/// Jacobian at the configuration a tick ahead on `v⁻` (`q + v⁻ Δt`),
/// ```text
/// J(q + ½ v Δt) v ≈ J⁺ v − ½ (J⁺ − J) v⁻
/// ```
/// to first order in `v − v⁻`, exactly so for the sole's position (a
/// function of `q`, whose second derivative is symmetric); the orientation
/// rows gain less, the angular Jacobian's derivative not being symmetric
/// (in the unit test, with `v` 0.1 rad/s off `v⁻` on every joint, the
/// position rows miss the sole's motion over the tick by 1/170 of what
/// rows at the tick's start miss, the orientation rows by 1/4). The rows
/// are then `J⁺ v = ẋ_ref + d` with the drift `d = ½ (J⁺ − J) v⁻`.
#[derive(Clone, Copy, Debug)]
pub struct FootJacobians {
    /// Each foot's Jacobian (6 × NV, world-aligned, index [`Side::index`]).
    pub jacobian: [SMatrix<f64, 6, NV>; 2],
    /// Each foot's drift `d` (linear, then angular; world axes).
    pub drift: [[f64; 6]; 2],
}

impl FootJacobians {
    /// Both feet rowed at the tick's start: the soles' Jacobians, no drift.
    pub fn at_start(soles: &SoleKinematics) -> Self {
        FootJacobians {
            jacobian: soles.jacobian,
            drift: [[0.0; 6]; 2],
        }
    }

    /// Rows `side`'s foot over the tick from its Jacobian `ahead` at the
    /// configuration a tick ahead on the previous command `v_prev` (its
    /// Jacobian at the tick's start is the one held so far).
    pub fn over_tick(&mut self, side: Side, ahead: &SMatrix<f64, 6, NV>, v_prev: &[f64; NV]) {
        let i = side.index();
        let d = (ahead - self.jacobian[i]) * SVector::<f64, NV>::from(*v_prev) * 0.5;
        for (o, x) in self.drift[i].iter_mut().zip(d.iter()) {
            *o = *x;
        }
        self.jacobian[i] = *ahead;
    }
}

fn rz(yaw: f64) -> Matrix3<f64> {
    let (s, c) = (libm::sin(yaw), libm::cos(yaw));
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Rotation vector of `R` (log map), accurate for small and large angles.
pub fn rotation_vector(r: &Matrix3<f64>) -> Vector3<f64> {
    let v = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    );
    let s = v.norm() / 2.0; // sin θ
    let c = ((r.trace() - 1.0) / 2.0).clamp(-1.0, 1.0); // cos θ
    let theta = libm::atan2(s, c);
    if s < 1e-9 {
        if c > 0.0 {
            return v / 2.0;
        }
        // θ ≈ π: axis from the diagonal
        let mut axis = Vector3::new(
            libm::sqrt(((r[(0, 0)] + 1.0) / 2.0).max(0.0)),
            libm::sqrt(((r[(1, 1)] + 1.0) / 2.0).max(0.0)),
            libm::sqrt(((r[(2, 2)] + 1.0) / 2.0).max(0.0)),
        );
        if r[(0, 1)] < 0.0 {
            axis[1] = -axis[1];
        }
        if r[(0, 2)] < 0.0 {
            axis[2] = -axis[2];
        }
        return axis * theta;
    }
    v * (theta / (2.0 * s))
}

/// The limits of `z̈` from \[P\] eq. 11 for horizontal COM acceleration
/// `acc` (per axis) at height `c_z`: `(lower, upper)`, `upper = +∞` when
/// eq. 10 sets none.
pub fn com_height_acceleration_limits(params: &QpParams, c_z: f64, acc: [f64; 2]) -> (f64, f64) {
    let g = GRAVITY;
    let mut lo = f64::NEG_INFINITY;
    let mut hi = f64::INFINITY;
    for (e, a) in [(params.e_pxm, acc[0]), (params.e_pym, acc[1])] {
        let a = libm::fabs(a);
        lo = lo.max(-e * g * g / (c_z * a + e * g));
        if c_z * a > e * g {
            hi = hi.min(e * g * g / (c_z * a - e * g));
        }
    }
    (lo, hi)
}

/// The velocity bounds of \[P\] eq. 7 and the position limits at velocity
/// level for joint `j` at position `q`.
pub fn joint_velocity_bounds(params: &QpParams, j: usize, q: f64) -> (f64, f64) {
    let Some(joint) = MODEL.joints.get(j) else {
        return (0.0, 0.0);
    };
    let vmax = joint.limits.velocity * params.velocity_limit_scale;
    let mut lo = -vmax;
    let mut hi = vmax;
    let a = params.limit_deceleration;
    if joint.limits.lower.is_finite() {
        lo = lo.max((joint.limits.lower - q) / params.dt);
        if q > joint.limits.lower {
            lo = lo.max(-libm::sqrt(2.0 * (q - joint.limits.lower) * a));
        }
    }
    if joint.limits.upper.is_finite() {
        hi = hi.min((joint.limits.upper - q) / params.dt);
        if q < joint.limits.upper {
            hi = hi.min(libm::sqrt(2.0 * (joint.limits.upper - q) * a));
        }
    }
    if ROBOT.legs.iter().any(|l| l.knee == j) {
        let qs = params.knee_min;
        lo = lo.max((qs - q) / params.dt);
        if q > qs {
            lo = lo.max(-libm::sqrt(2.0 * (q - qs) * params.knee_acc_max));
        }
    }
    if lo > hi {
        // Only reachable when q is already outside its limits: move back
        // toward the allowed range as fast as allowed, never further out.
        if q > joint.limits.upper {
            (-vmax, -vmax)
        } else {
            (vmax, vmax)
        }
    } else {
        (lo, hi)
    }
}

/// Sets the joint velocity bounds of `p`: the limits of
/// [`joint_velocity_bounds`], narrowed to `q̇_prev ± s a Δt` with `a` the
/// [`QpParams::acceleration_max`] and `s` the `scale` (`∞` or no limit:
/// not narrowed). A joint whose limits leave no room within that keeps
/// its limits: they come first.
pub fn joint_bounds(params: &QpParams, rows: &Rows<'_>, scale: f64, p: &mut Qp) {
    let dv = params
        .acceleration_max
        .filter(|_| scale.is_finite())
        .map(|a| scale * a * params.dt);
    for j in 0..NQ {
        let (mut lo, mut hi) = joint_velocity_bounds(params, j, rows.q[j]);
        if let Some(dv) = dv {
            let prev = rows.v_prev[6 + j];
            let (l, h) = (lo.max(prev - dv), hi.min(prev + dv));
            if l <= h {
                (lo, hi) = (l, h);
            }
        }
        p.lb[6 + j] = lo;
        p.ub[6 + j] = hi;
    }
}

fn add_cost_rows<const R: usize>(p: &mut Qp, w: f64, jac: &SMatrix<f64, R, NV>, target: &[f64; R]) {
    for r in 0..R {
        for i in 0..NV {
            let ji = jac[(r, i)];
            if ji == 0.0 {
                continue;
            }
            p.f[i] -= w * ji * target[r];
            for k in 0..=i {
                p.h[i][k] += w * ji * jac[(r, k)];
            }
        }
    }
}

fn push_eq(p: &mut Qp, row: &[f64; NV], b: f64) {
    if p.me < ME {
        p.a_eq[p.me] = *row;
        p.b_eq[p.me] = b;
        p.me += 1;
    }
}

/// Foot rows in the task axes: `[x, y, z, ωx, ωy, ωz]` (x, y along and
/// across the task heading) and their reference velocities.
struct FootRows {
    jac: SMatrix<f64, 6, NV>,
    vel: [f64; 6],
    /// Reference velocity of the soft x/z cost (task x, z).
    soft_vel: [f64; 2],
    /// Current sole height (world z).
    z: f64,
}

fn foot_rows(params: &QpParams, rows: &Rows<'_>, side: Side, t: &FootTarget) -> FootRows {
    let j = &rows.feet.jacobian[side.index()];
    let d = &rows.feet.drift[side.index()];
    let pose = &rows.soles.pose[side.index()];
    let axes = rz(t.task_yaw);
    let mut jt = SMatrix::<f64, 6, NV>::zeros();
    let lin = axes.transpose() * j.fixed_rows::<3>(0);
    jt.fixed_rows_mut::<3>(0).copy_from(&lin);
    jt.fixed_rows_mut::<3>(3).copy_from(&j.fixed_rows::<3>(3));
    let p = pose.translation.vector;
    let pd = Vector3::new(t.position[0], t.position[1], t.position[2]);
    let vd = Vector3::new(t.velocity[0], t.velocity[1], t.velocity[2]);
    let v_ref = axes.transpose() * (vd + (pd - p) * params.k_foot + Vector3::new(d[0], d[1], d[2]));
    let [sp, sv] = t.soft;
    let v_soft = axes.transpose()
        * (Vector3::new(sv[0], sv[1], sv[2])
            + (Vector3::new(sp[0], sp[1], sp[2]) - p) * params.k_foot);
    let tilt = Rotation3::from_euler_angles(t.tilt[0], t.tilt[1], 0.0);
    let r_err = rz(t.yaw) * tilt.matrix() * pose.rotation.matrix().transpose();
    let w_ref =
        Vector3::new(d[3], d[4], d[5] + t.yaw_rate) + rotation_vector(&r_err) * params.k_foot;
    FootRows {
        jac: jt,
        vel: [v_ref[0], v_ref[1], v_ref[2], w_ref[0], w_ref[1], w_ref[2]],
        soft_vel: [v_soft[0], v_soft[2]],
        z: p.z,
    }
}

fn row_of(m: &SMatrix<f64, 6, NV>, r: usize) -> [f64; NV] {
    let mut out = [0.0; NV];
    for (i, o) in out.iter_mut().enumerate() {
        *o = m[(r, i)];
    }
    out
}

/// How the dynamic x/z rows of the feet enter a QP.
#[derive(Clone, Copy, Debug)]
pub enum Dynamic<'a> {
    /// Static constraints only: no x/z rows for feet with `h < 1`.
    StaticOnly,
    /// \[P\] eq. 14: `J_xz v = h ẋ + (1 − h) J_xz v_static`.
    Blended(&'a [f64; NV]),
}

/// The equality rows `start..end` of each foot (index [`Side::index`]).
pub type FootEqualityRows = [(usize, usize); 2];

/// The task rows (of a foot's 6-row Jacobian: x, y, z, angular x, y, z)
/// that [`assemble`] always makes equalities, in the order it pushes them.
const FOOT_ALWAYS_EQUAL: [usize; 4] = [1, 3, 4, 5];
/// The task rows that follow them when the foot's x/z targets are
/// equalities.
const FOOT_XZ: [usize; 2] = [0, 2];

/// Where a foot's z row is in its equality range when its x and z are
/// equalities (after the four rows always equal, x, then z).
pub const FOOT_Z_ROW: usize = FOOT_ALWAYS_EQUAL.len() + 1;

/// Where [`assemble`] put the rows a fallback may give up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Assembled {
    /// The balance equality rows `start..end`: the COM x, y (and, in the
    /// conventional QP, the body's three angular velocities and the COM
    /// height); the first ones.
    pub balance: (usize, usize),
    /// Each foot's equality rows.
    pub feet: FootEqualityRows,
    /// The ZMP rows `start..end` (general rows, the last ones).
    pub zmp: (usize, usize),
    /// Whether the joint velocity bounds hold the accelerations
    /// ([`QpParams::acceleration_max`], imitation only).
    pub acceleration_bounded: bool,
}

/// Turns the balance rows of `p` (`rows.balance`, the first equalities)
/// into the cost `w ‖a v − b‖²` and moves `rows`' foot ranges up with the
/// rows that follow them. Returns whether there were balance rows.
pub fn relax_balance(p: &mut Qp, w: f64, rows: &mut Assembled) -> bool {
    let range = rows.balance;
    relax_rows(p, w, rows, range)
}

/// Turns the equality rows of `side`'s foot into the cost `w ‖a v − b‖²`
/// and moves `rows`' other ranges with the rows that follow them. Returns
/// whether the foot had rows.
pub fn relax_foot(p: &mut Qp, w: f64, rows: &mut Assembled, side: Side) -> bool {
    let range = rows.feet[side.index()];
    relax_rows(p, w, rows, range)
}

/// Relaxes the equality rows `s..e` of `p` and keeps the ranges of `rows`
/// pointing at the same rows (the relaxed range becomes empty).
fn relax_rows(p: &mut Qp, w: f64, rows: &mut Assembled, (s, e): (usize, usize)) -> bool {
    if e <= s {
        return false;
    }
    relax_equalities_except(p, w, &[(0, s), (e, ME)]);
    let n = e - s;
    // where row index i (or a range's end) is after the compaction
    let map = |i: usize| {
        if i <= s {
            i
        } else if i >= e {
            i - n
        } else {
            s
        }
    };
    let shift = |r: &mut (usize, usize)| *r = (map(r.0), map(r.1));
    shift(&mut rows.balance);
    for f in rows.feet.iter_mut() {
        shift(f);
    }
    true
}

/// Fills `p` with the QP of `mode` for this tick; returns where each
/// foot's equality rows and the ZMP rows are.
pub fn assemble(
    mode: Mode,
    params: &QpParams,
    rows: &Rows<'_>,
    reference: &TaskReference,
    dynamic: Dynamic<'_>,
    p: &mut Qp,
) -> Assembled {
    p.n = NV;
    p.me = 0;
    p.mi = 0;
    for i in 0..NV {
        p.h[i] = [0.0; NV];
        p.h[i][i] = params.regularisation;
        p.f[i] = 0.0;
        p.lb[i] = f64::NEG_INFINITY;
        p.ub[i] = f64::INFINITY;
    }
    let data = rows.data;

    // Smoothing toward the previous command.
    if params.w_smooth > 0.0 {
        for j in 0..NQ {
            p.h[6 + j][6 + j] += params.w_smooth;
            p.f[6 + j] -= params.w_smooth * rows.v_prev[6 + j];
        }
    }

    // Bounds: joint velocity and position limits, knee constraint (and,
    // in the imitation QP, the joint accelerations).
    let acceleration_bounded = mode == Mode::Imitation && params.acceleration_max.is_some();
    joint_bounds(
        params,
        rows,
        if acceleration_bounded {
            1.0
        } else {
            f64::INFINITY
        },
        p,
    );

    // COM x, y (balance).
    let mut com_row = [0.0; NV];
    for k in 0..2 {
        for (i, c) in com_row.iter_mut().enumerate() {
            *c = data.j_com[(k, i)];
        }
        push_eq(p, &com_row, reference.com_velocity_xy[k]);
    }

    // Body orientation: base angular velocity rows are the identity.
    let base_rot = data.world_from_base.rotation.matrix();
    let tilt_ref = Rotation3::from_scaled_axis(Vector3::new(
        reference.body_tilt[0],
        reference.body_tilt[1],
        0.0,
    ));
    let body_err =
        rotation_vector(&(tilt_ref.matrix() * rz(reference.body_yaw) * base_rot.transpose()));
    let body_ref = Vector3::new(
        reference.body_tilt_rate[0],
        reference.body_tilt_rate[1],
        reference.body_yaw_rate,
    ) + body_err * params.k_body;

    match mode {
        Mode::Imitation => {
            if let Some(tilt) = params.body_tilt_max {
                // body_err rotates the body onto the reference (upright but
                // for the hip strategy's tilt): θ = −body_err
                for k in 0..2 {
                    p.lb[3 + k] =
                        reference.body_tilt_rate[k] + params.k_body * (-tilt + body_err[k]);
                    p.ub[3 + k] =
                        reference.body_tilt_rate[k] + params.k_body * (tilt + body_err[k]);
                }
            }
            if let Some(yaw) = params.body_yaw_max {
                p.lb[5] = body_ref[2] - params.k_body * yaw;
                p.ub[5] = body_ref[2] + params.k_body * yaw;
            }
            let mut jb = SMatrix::<f64, 3, NV>::zeros();
            for k in 0..3 {
                jb[(k, 3 + k)] = 1.0;
            }
            add_cost_rows(
                p,
                params.w_body,
                &jb,
                &[body_ref[0], body_ref[1], body_ref[2]],
            );
            // Centroidal angular momentum toward zero.
            if params.w_momentum > 0.0 {
                let ka = data.a_g.fixed_rows::<3>(3).into_owned();
                add_cost_rows(p, params.w_momentum, &ka, &[0.0; 3]);
            }
            if params.w_zmp_change > 0.0 {
                zmp_change_cost(params, rows, reference.ground, p);
            }
            // Knee tracking.
            for side in Side::BOTH {
                let leg = &ROBOT.legs[side.index()];
                let k = leg.knee;
                let mut s = SMatrix::<f64, 1, NV>::zeros();
                s[(0, 6 + k)] = 1.0;
                let [qk, qdk] = reference.knee[side.index()];
                let target = qdk + params.k_knee * (qk - rows.q[k]);
                add_cost_rows(p, params.w_knee, &s, &[target]);
            }
            if params.w_com_height > 0.0 || params.w_com_z_velocity > 0.0 {
                let jz = data.j_com.fixed_rows::<1>(2).into_owned();
                if params.w_com_height > 0.0 {
                    let target = params.k_com_z * (reference.com_height - data.com.z);
                    add_cost_rows(p, params.w_com_height, &jz, &[target]);
                }
                if params.w_com_z_velocity > 0.0 {
                    add_cost_rows(p, params.w_com_z_velocity, &jz, &[0.0]);
                }
            }
            // COM height acceleration (eq. 13).
            let c_z = (data.com.z - reference.ground).max(0.1);
            let (zmin, zmax) =
                com_height_acceleration_limits(params, c_z, reference.com_acceleration_xy);
            if params.com_height_constraint {
                debug_assert_eq!(p.mi, COM_HEIGHT_ROW);
                let mut row = [0.0; NV];
                for (i, c) in row.iter_mut().enumerate() {
                    *c = data.j_com[(2, i)];
                }
                p.a[p.mi] = row;
                p.l[p.mi] = rows.com_z_velocity_prev + zmin * params.dt;
                p.u[p.mi] = rows.com_z_velocity_prev + zmax * params.dt;
                p.mi += 1;
            }
        }
        Mode::Conventional => {
            for k in 0..3 {
                let mut row = [0.0; NV];
                row[3 + k] = 1.0;
                push_eq(p, &row, body_ref[k]);
            }
            let mut row = [0.0; NV];
            for (i, c) in row.iter_mut().enumerate() {
                *c = data.j_com[(2, i)];
            }
            push_eq(
                p,
                &row,
                params.k_com_z * (reference.com_height - data.com.z),
            );
        }
    }

    let balance = (0, p.me);

    // Feet.
    let mut ranges = [(0, 0); 2];
    for side in Side::BOTH {
        let t = &reference.feet[side.index()];
        let mut fr = foot_rows(params, rows, side, t);
        if t.floor {
            // a target coming down faster than the foot can follow (the
            // foot lags below it) must not take the sole through the
            // floor within the tick
            let gap = fr.z - reference.ground;
            fr.vel[2] = fr.vel[2].max((-gap / params.dt).min(0.0));
        }
        let first = p.me;
        // y and orientation: always equalities.
        for r in FOOT_ALWAYS_EQUAL {
            push_eq(p, &row_of(&fr.jac, r), fr.vel[r]);
        }
        let xz = FOOT_XZ;
        if t.floor && p.mi < MI {
            // the foot stays above the ground (and its clearance)
            let [c, c_rate] = t.clearance;
            let gap = fr.z - reference.ground - c;
            let lower = if gap > 0.0 {
                c_rate - libm::sqrt(2.0 * params.floor_acc_max * gap)
            } else {
                c_rate - params.k_foot * gap
            };
            // never against the foot's own x/z target while it is on: a
            // landing may come down faster than `floor_acc_max` allows
            let lower = if t.h > 0.0 {
                lower.min(fr.vel[2])
            } else {
                lower
            };
            p.a[p.mi] = row_of(&fr.jac, 2);
            p.l[p.mi] = lower;
            p.u[p.mi] = f64::INFINITY;
            p.mi += 1;
        }
        match mode {
            Mode::Conventional => {
                for r in xz {
                    push_eq(p, &row_of(&fr.jac, r), fr.vel[r]);
                }
            }
            Mode::Imitation => {
                // soft x/z tracking (w₃) for a foot whose target is not fully on
                if t.h < 1.0 {
                    let mut jxz = SMatrix::<f64, 2, NV>::zeros();
                    jxz.set_row(0, &fr.jac.row(0));
                    jxz.set_row(1, &fr.jac.row(2));
                    add_cost_rows(p, params.w_foot, &jxz, &fr.soft_vel);
                }
                if t.h >= 1.0 {
                    for r in xz {
                        push_eq(p, &row_of(&fr.jac, r), fr.vel[r]);
                    }
                } else if let Dynamic::Blended(v_static) = dynamic
                    && t.h > 0.0
                {
                    for r in xz {
                        let row = row_of(&fr.jac, r);
                        let js: f64 = row.iter().zip(v_static.iter()).map(|(a, b)| a * b).sum();
                        push_eq(p, &row, t.h * fr.vel[r] + (1.0 - t.h) * js);
                    }
                }
            }
        }
        ranges[side.index()] = (first, p.me);
    }
    let zmp_start = p.mi;
    if mode == Mode::Imitation
        && let Some(margin) = params.zmp_margin
    {
        zmp_rows(
            params,
            rows,
            &reference.support,
            margin,
            reference.ground,
            p,
        );
    }
    Assembled {
        balance,
        feet: ranges,
        zmp: (zmp_start, p.mi),
        acceleration_bounded,
    }
}

/// Lifts the ZMP rows (the fallback when even the QP with every equality
/// but the contact feet relaxed is infeasible).
pub fn release_zmp(p: &mut Qp, zmp: (usize, usize)) -> bool {
    let (s, e) = (zmp.0.min(MI), zmp.1.min(MI));
    for r in s..e {
        p.l[r] = f64::NEG_INFINITY;
        p.u[r] = f64::INFINITY;
    }
    e > s
}

/// Moves every support-polygon edge of the ZMP rows `zmp` (as
/// [`assemble`] returned them) `delta` metres outward: the margin of
/// `zmp_rows` becomes `margin − delta`. The normal-force row stays.
///
/// An edge row is `n·(p − a) ≥ m` multiplied by `f_z`, so widening it
/// adds `δ f_z` to it (in the rows' scale `Δt / (M g)`: `δ (r_z v + Δt −
/// l_z,prev / (M g))`, `r_z` the normal-force row, the first ZMP row).
/// Returns whether there was an edge row to widen.
pub fn widen_zmp(p: &mut Qp, zmp: (usize, usize), delta: f64, params: &QpParams) -> bool {
    let (s, e) = (zmp.0.min(MI), zmp.1.min(MI));
    if e <= s + 1 || !delta.is_finite() {
        return false;
    }
    // the normal-force row is r_z v ≥ (share − 1) Δt + l_z,prev / (M g),
    // so Δt − l_z,prev / (M g) = share Δt − its bound
    let fz = p.a[s];
    let fz_const = params.min_normal_force_share * params.dt - p.l[s];
    for r in s + 1..e {
        for (a, z) in p.a[r].iter_mut().zip(fz.iter()) {
            *a += delta * z;
        }
        p.l[r] -= delta * fz_const;
    }
    true
}

/// The ZMP rows of an imitation QP: the multibody ZMP of the commanded
/// motion stays `margin` inside every edge of `support`, and the ground
/// reaction at least [`QpParams::min_normal_force_share`] of the weight.
///
/// With `h = A_G v` (linear `l`, angular `k` about the COM `c`), its rate
/// over the tick `ḣ = (A_G v − h_prev)/Δt` and the ground reaction
/// `f = l̇ + M g e_z`, the ZMP is `p = c − (c_z f_xy + (k̇_y, −k̇_x)) / f_z`
/// (`c_z` above the ground), the same formula the kinematic plant measures
/// with. For an edge through `a` with inner unit normal `n`, `n·(p − a) ≥ m`
/// multiplied by `f_z > 0` is linear in `v`:
/// ```text
/// (n·(c − a) − m) f_z − c_z (n_x f_x + n_y f_y) − n_x k̇_y + n_y k̇_x ≥ 0.
/// ```
/// The COM velocity is an equality (balance), so these rows bound the
/// angular-momentum rate the swing leg and the trunk may produce: the
/// ZMP shift `k̇ / f_z` that [`QpParams::w_momentum`] only discourages.
/// (`A_G` is taken at this tick's state for both ticks: the `Ȧ_G v` term
/// is dropped.)
fn zmp_rows(
    params: &QpParams,
    rows: &Rows<'_>,
    support: &SupportPolygon,
    margin: f64,
    ground: f64,
    p: &mut Qp,
) {
    let data = rows.data;
    let c = data.com;
    let cz = c.z - ground;
    let mg = data.mass * GRAVITY;
    let dt = params.dt;
    let hp = rows.momentum_prev;
    if support.len < 3 || p.mi >= MI {
        return;
    }
    // f_z ≥ share · M g, in the same scale (Δt / (M g)):
    // A_z v / (M g) ≥ (share − 1) Δt + l_z,prev / (M g)
    let mut row = [0.0; NV];
    for (i, r) in row.iter_mut().enumerate() {
        *r = data.a_g[(2, i)] / mg;
    }
    p.a[p.mi] = row;
    p.l[p.mi] = (params.min_normal_force_share - 1.0) * dt + hp[2] / mg;
    p.u[p.mi] = f64::INFINITY;
    p.mi += 1;
    // edges of a micrometre and less give no usable normal
    for edge in support.edges().filter(|e| e.len > 1e-9) {
        if p.mi >= MI {
            break;
        }
        let (a, [nx, ny]) = (edge.a, edge.normal);
        let s = nx * (c.x - a[0]) + ny * (c.y - a[1]) - margin;
        // g(v) = s f_z − c_z (n_x f_x + n_y f_y) − n_x k̇_y + n_y k̇_x
        // with f = (A_lin v − l_prev)/Δt + M g e_z, k̇ = (A_ang v − k_prev)/Δt
        let mut row = [0.0; NV];
        for (i, r) in row.iter_mut().enumerate() {
            let a_g = |k: usize| data.a_g[(k, i)];
            *r = (s * a_g(2) - cz * (nx * a_g(0) + ny * a_g(1)) - nx * a_g(4) + ny * a_g(3)) / mg;
        }
        // g0 · Δt / (M g): the row in metres of ZMP margin, like its
        // coefficients (scaled by Δt / (M g) for the solver's conditioning)
        let g0 = s * (dt - hp[2] / mg) + cz * (nx * hp[0] + ny * hp[1]) / mg + nx * hp[4] / mg
            - ny * hp[3] / mg;
        if !g0.is_finite() || row.iter().any(|x| !x.is_finite()) {
            continue;
        }
        p.a[p.mi] = row;
        p.l[p.mi] = -g0;
        p.u[p.mi] = f64::INFINITY;
        p.mi += 1;
    }
}

/// The cost [`QpParams::w_zmp_change`] on the change of the command's
/// ZMP from the previous tick's, linearised about `f_z = M g`.
///
/// With `h = A_G v` and its rate over this tick `(A_G v − h_prev) / Δt`,
/// the ZMP's x is `c_x − (c_z ḣ_x + k̇_y) / (M g)` and its y is
/// `c_y − (c_z ḣ_y − k̇_x) / (M g)`; their change from the previous tick's
/// (the COM's own move over a tick, micrometres, left out) is
/// `−(c_z Δḣ_x + Δk̇_y) / (M g)` and `−(c_z Δḣ_y − Δk̇_x) / (M g)`, with
/// `Δḣ = (A_G v − h_prev) / Δt − ḣ_prev`. Each is one cost row.
fn zmp_change_cost(params: &QpParams, rows: &Rows<'_>, ground: f64, p: &mut Qp) {
    if let Some((jac, target)) = zmp_change_rows(params, rows, ground) {
        add_cost_rows(p, params.w_zmp_change, &jac, &target);
    }
}

/// The rows of [`zmp_change_cost`]: `jac v − target` is minus the change
/// of the linearised ZMP (x, y; m); `None` when not finite.
fn zmp_change_rows(
    params: &QpParams,
    rows: &Rows<'_>,
    ground: f64,
) -> Option<(SMatrix<f64, 2, NV>, [f64; 2])> {
    let data = rows.data;
    let mg = data.mass * GRAVITY;
    let cz = (data.com.z - ground).max(0.1);
    let dt = params.dt;
    let (hp, hd) = (rows.momentum_prev, rows.momentum_rate_prev);
    let mut jac = SMatrix::<f64, 2, NV>::zeros();
    for i in 0..NV {
        let a = |k: usize| data.a_g[(k, i)];
        jac[(0, i)] = (cz * a(0) + a(4)) / (mg * dt);
        jac[(1, i)] = (cz * a(1) - a(3)) / (mg * dt);
    }
    let target = [
        (cz * hp[0] + hp[4]) / (mg * dt) + (cz * hd[0] + hd[4]) / mg,
        (cz * hp[1] - hp[3]) / (mg * dt) + (cz * hd[1] - hd[3]) / mg,
    ];
    target
        .iter()
        .chain(jac.iter())
        .all(|x| x.is_finite())
        .then_some((jac, target))
}

/// The general row of the COM-height acceleration constraint (\[P\] eq.
/// 13) in an imitation QP: it is added first.
pub const COM_HEIGHT_ROW: usize = 0;

/// Lifts the COM-height acceleration row of an imitation QP (when it has
/// one): the first fallback when the QP is infeasible, before any
/// equality is relaxed. Returns whether there was a row to lift.
pub fn release_com_height(mode: Mode, params: &QpParams, p: &mut Qp) -> bool {
    if mode != Mode::Imitation || !params.com_height_constraint || p.mi < COM_HEIGHT_ROW + 1 {
        return false;
    }
    p.l[COM_HEIGHT_ROW] = f64::NEG_INFINITY;
    p.u[COM_HEIGHT_ROW] = f64::INFINITY;
    true
}

/// Turns every equality row of `p` into the cost `w ‖a v − b‖²` (the
/// fallback when the hard QP is infeasible).
pub fn relax_equalities(p: &mut Qp, w: f64) {
    relax_equalities_except(p, w, &[]);
}

/// Scales the equality row `r` of `p` by `√k`: the same equality while it
/// holds, `k` times the weight of the others once relaxed into a cost
/// ([`relax_equalities_except`]). Does nothing to a row `p` lacks.
pub fn weigh_equality(p: &mut Qp, r: usize, k: f64) {
    if r >= p.me.min(ME) {
        return;
    }
    let scale = libm::sqrt(k);
    for a in p.a_eq[r].iter_mut() {
        *a *= scale;
    }
    p.b_eq[r] *= scale;
}

/// Like [`relax_equalities`], but the rows in the ranges `keep` stay
/// equalities (the feet in contact: a relaxed stance foot slips).
pub fn relax_equalities_except(p: &mut Qp, w: f64, keep: &[(usize, usize)]) {
    let mut kept = 0;
    for r in 0..p.me.min(ME) {
        let (a, b) = (p.a_eq[r], p.b_eq[r]);
        if keep.iter().any(|&(s, e)| (s..e).contains(&r)) {
            p.a_eq[kept] = a;
            p.b_eq[kept] = b;
            kept += 1;
            continue;
        }
        for i in 0..NV {
            if a[i] == 0.0 {
                continue;
            }
            p.f[i] -= w * a[i] * b;
            for k in 0..=i {
                p.h[i][k] += w * a[i] * a[k];
            }
        }
    }
    p.me = kept;
}

/// Whether `assemble` needs the cascade this tick (some foot strictly
/// between off and on).
pub fn needs_cascade(mode: Mode, reference: &TaskReference) -> bool {
    mode == Mode::Imitation && reference.feet.iter().any(|f| f.h > 0.0 && f.h < 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::pose::standing_pose;
    use crate::kinematics::{Pose, centroidal_map, forward_kinematics, frame_placement};

    #[test]
    fn relaxing_a_foot_keeps_the_other_ranges_on_their_rows() {
        // rows: balance 0..2, right foot 2..6, left foot 6..12; row r has a
        // 1 in column r and target r
        let mut p = Qp::new();
        p.me = 12;
        for r in 0..12 {
            p.a_eq[r] = [0.0; NV];
            p.a_eq[r][r] = 1.0;
            p.b_eq[r] = r as f64;
        }
        let mut rows = Assembled {
            balance: (0, 2),
            feet: [(2, 6), (6, 12)],
            zmp: (0, 0),
            acceleration_bounded: true,
        };
        assert!(relax_foot(&mut p, 10.0, &mut rows, Side::Right));
        assert_eq!(p.me, 8);
        assert_eq!((rows.balance, rows.feet), ((0, 2), [(2, 2), (2, 8)]));
        // the left foot's rows moved down with their targets
        for (k, r) in (6..12).enumerate() {
            assert_eq!(p.a_eq[2 + k][r], 1.0);
            assert_eq!(p.b_eq[2 + k], r as f64);
        }
        // the right foot's rows are a cost now: w a'a on the diagonal
        assert_eq!(p.h[3][3], 10.0);
        assert_eq!(p.f[3], -30.0);
        // nothing left to relax
        assert!(!relax_foot(&mut p, 10.0, &mut rows, Side::Right));
        assert!(relax_balance(&mut p, 10.0, &mut rows));
        assert_eq!(
            (rows.balance, rows.feet, p.me),
            ((0, 0), [(0, 0), (0, 6)], 6)
        );
        assert_eq!(p.b_eq[0], 6.0);
    }

    /// The standing robot's kinematics and centroidal map, its joints,
    /// and soles and foot rows at rest: what [`Rows`] borrows.
    struct Standing {
        data: Data<NQ, NV>,
        q: [f64; NQ],
        soles: SoleKinematics,
        feet: FootJacobians,
    }

    impl Standing {
        fn new() -> Self {
            let (base, q) = standing_pose(0.9).expect("standing pose");
            let mut data = Data::new(&MODEL);
            forward_kinematics(&MODEL, &mut data, &base, &SVector::from(q)).expect("fk");
            centroidal_map(&MODEL, &mut data);
            let soles = SoleKinematics::new();
            let feet = FootJacobians::at_start(&soles);
            Standing {
                data,
                q,
                soles,
                feet,
            }
        }

        /// The rows after a previous command `v_prev` with momentum
        /// `momentum_prev` and its rate `rate_prev`.
        fn rows<'a>(
            &'a self,
            v_prev: &'a [f64; NV],
            momentum_prev: &'a [f64; 6],
            rate_prev: &'a [f64; 6],
        ) -> Rows<'a> {
            Rows {
                data: &self.data,
                soles: &self.soles,
                feet: &self.feet,
                q: &self.q,
                com_z_velocity_prev: 0.0,
                v_prev,
                momentum_prev,
                momentum_rate_prev: rate_prev,
            }
        }
    }

    #[test]
    fn the_zmp_change_rows_are_the_change_of_the_multibody_zmp_linearised() {
        use crate::control::balance::multibody_zmp;
        let standing = Standing::new();
        let data = &standing.data;
        let params = QpParams::default();
        // the previous command and its momentum, a small change of it now
        let v_a: [f64; NV] = core::array::from_fn(|i| 0.05 * libm::sin(i as f64));
        let v: [f64; NV] = core::array::from_fn(|i| v_a[i] + 2e-4 * libm::cos(3.0 * i as f64));
        let momentum_prev: [f64; 6] = (data.a_g * SVector::from(v_a)).into();
        let rate_prev = [4.0, -2.5, 6.0, 0.4, -0.3, 0.1];
        let rows = standing.rows(&v_a, &momentum_prev, &rate_prev);
        let (jac, target) = zmp_change_rows(&params, &rows, 0.0).expect("finite");
        let h: [f64; 6] = (data.a_g * SVector::from(v)).into();
        let rate: [f64; 6] = core::array::from_fn(|k| (h[k] - momentum_prev[k]) / params.dt);
        let com = [data.com.x, data.com.y, data.com.z];
        let (_, now) = multibody_zmp(data.mass, com, 0.0, &rate).expect("loaded");
        let (_, before) = multibody_zmp(data.mass, com, 0.0, &rate_prev).expect("loaded");
        let lin = jac * SVector::from(v);
        // linearised about f_z = M g: each ZMP's offset from the COM is off
        // by the factor M g / f_z − 1
        let mg = data.mass * GRAVITY;
        let off = |r: &[f64; 6], p: [f64; 2], k: usize| {
            let f_z = r[2] + mg;
            ((p[k] - com[k]) * f_z / mg * (mg / f_z - 1.0)).abs()
        };
        for k in 0..2 {
            let change = now[k] - before[k];
            let row = lin[k] - target[k];
            let bound = off(&rate, now, k) + off(&rate_prev, before, k) + 1e-9;
            assert!(change.abs() > 1e-3, "axis {k}: the ZMP moved {change} m");
            assert!(bound < 0.05 * change.abs(), "axis {k}: bound {bound} m");
            assert!(
                (row + change).abs() <= bound,
                "axis {k}: row {row} m, ZMP change {change} m (bound {bound})"
            );
        }
    }

    #[test]
    fn a_contact_foot_rowed_over_the_tick_moves_as_its_sole_does() {
        let (base, q) = standing_pose(0.9).expect("standing pose");
        let dt = 1e-3;
        let frame = ROBOT.legs[Side::Right.index()].sole_frame;
        // the previous command a brisk stride, this tick's a jump from it
        // as large as the acceleration bounds allow (0.1 rad/s)
        let v_prev: [f64; NV] = core::array::from_fn(|i| match i {
            0..3 => 0.3 * libm::sin(1.7 * i as f64 + 0.3),
            3..6 => 0.5 * libm::sin(1.7 * i as f64 + 0.3),
            _ => 2.0 * libm::sin(1.7 * i as f64 + 0.3),
        });
        let v: [f64; NV] = core::array::from_fn(|i| v_prev[i] + 0.1 * libm::cos(2.3 * i as f64));
        // where the tracker's integration takes the robot on `v`
        let after = |v: &[f64; NV]| {
            let q1: [f64; NQ] = core::array::from_fn(|j| q[j] + v[6 + j] * dt);
            (super::super::integrate_base(&base, v, dt), q1)
        };
        let mut data = Data::new(&MODEL);
        let mut kin = |b: &Pose, q: &[f64; NQ]| {
            forward_kinematics(&MODEL, &mut data, b, &SVector::from(*q)).expect("fk");
            let mut jac = SMatrix::<f64, 6, NV>::zeros();
            frame_jacobian(&MODEL, &data, frame, &mut jac).expect("jacobian");
            (frame_placement(&MODEL, &data, frame).expect("sole"), jac)
        };
        let (p0, j0) = kin(&base, &q);
        let (b1, q1) = after(&v);
        let (p1, _) = kin(&b1, &q1);
        let (ba, qa) = after(&v_prev);
        let (_, j_ahead) = kin(&ba, &qa);
        // the sole's motion over the tick, as a velocity
        let lin = (p1.translation.vector - p0.translation.vector) / dt;
        let ang = rotation_vector(&(p1.rotation * p0.rotation.inverse()).into_inner()) / dt;
        let moved = [lin.x, lin.y, lin.z, ang.x, ang.y, ang.z];
        let mut feet = FootJacobians {
            jacobian: [j0; 2],
            drift: [[0.0; 6]; 2],
        };
        feet.over_tick(Side::Right, &j_ahead, &v_prev);
        let vs = SVector::<f64, NV>::from(v);
        let at_start = j0 * vs;
        let over = feet.jacobian[Side::Right.index()] * vs;
        let d = feet.drift[Side::Right.index()];
        // largest miss over the rows `r` (m/s or rad/s)
        let miss = |r: core::ops::Range<usize>, rows: &dyn Fn(usize) -> f64| {
            r.map(|k| libm::fabs(rows(k) - moved[k]))
                .fold(0.0, f64::max)
        };
        let start = |k: usize| at_start[k];
        let tick = |k: usize| over[k] - d[k];
        let (lin_start, lin_over) = (miss(0..3, &start), miss(0..3, &tick));
        let (ang_start, ang_over) = (miss(3..6, &start), miss(3..6, &tick));
        assert!(
            lin_start > 1e-3,
            "at the tick's start the rows miss by {lin_start} only"
        );
        assert!(
            lin_over < lin_start / 100.0,
            "position rows: over the tick {lin_over} m/s, at its start {lin_start}"
        );
        assert!(
            ang_over < ang_start / 3.0,
            "orientation rows: over the tick {ang_over} rad/s, at its start {ang_start}"
        );
        // the other foot is untouched
        assert_eq!(feet.drift[Side::Left.index()], [0.0; 6]);
    }

    #[test]
    fn a_negative_zmp_change_weight_is_refused_by_name() {
        let params = QpParams {
            w_zmp_change: -1.0,
            ..QpParams::default()
        };
        match params.validate() {
            Err(QpParamError::NotPositive { name, .. }) => assert_eq!(name, "w_zmp_change"),
            other => panic!("{other:?}"),
        }
    }

    /// The ZMP rows of the standing robot over a 20 cm square around its
    /// COM, with a previous momentum that is not zero (so every term of
    /// the rows counts), at `margin`.
    fn rows_at(params: &QpParams, margin: f64) -> Qp {
        let standing = Standing::new();
        let data = &standing.data;
        let momentum_prev = [3.0, -1.5, 20.0, 0.8, -0.6, 0.3];
        let rows = standing.rows(&[0.0; NV], &momentum_prev, &[0.0; 6]);
        let (x, y) = (data.com.x + 0.03, data.com.y - 0.02);
        let mut support = SupportPolygon {
            vertices: [[0.0; 2]; 8],
            len: 4,
        };
        support.vertices[..4].copy_from_slice(&[
            [x - 0.1, y - 0.1],
            [x + 0.1, y - 0.1],
            [x + 0.1, y + 0.1],
            [x - 0.1, y + 0.1],
        ]);
        let mut p = Qp::new();
        zmp_rows(params, &rows, &support, margin, 0.0, &mut p);
        assert_eq!(p.mi, 5, "a normal-force row and four edges");
        p
    }

    #[test]
    fn widening_the_zmp_rows_is_assembling_them_with_less_margin() {
        let physical = QpParams {
            min_normal_force_share: 0.6,
            ..QpParams::default()
        };
        for (params, margin, delta) in [
            (QpParams::default(), 0.015, 0.015),
            (QpParams::default(), 0.015, 0.04),
            (QpParams::default(), 0.0, 0.01),
            (physical, 0.015, 0.015),
        ] {
            let mut widened = rows_at(&params, margin);
            assert!(widen_zmp(&mut widened, (0, 5), delta, &params));
            let direct = rows_at(&params, margin - delta);
            for r in 0..5 {
                assert!(
                    (widened.l[r] - direct.l[r]).abs() <= 1e-12,
                    "row {r} bound {} vs {}",
                    widened.l[r],
                    direct.l[r]
                );
                for i in 0..NV {
                    assert!(
                        (widened.a[r][i] - direct.a[r][i]).abs() <= 1e-12,
                        "row {r} coefficient {i}: {} vs {}",
                        widened.a[r][i],
                        direct.a[r][i]
                    );
                }
            }
        }
        // nothing to widen without edge rows
        let mut p = rows_at(&QpParams::default(), 0.015);
        assert!(!widen_zmp(&mut p, (0, 1), 0.01, &QpParams::default()));
    }

    #[test]
    fn a_normal_force_share_outside_0_to_1_is_refused() {
        for share in [-0.1, 1.0, f64::NAN] {
            let params = QpParams {
                min_normal_force_share: share,
                ..QpParams::default()
            };
            match params.validate() {
                Err(QpParamError::NormalForceShare { value }) => {
                    assert!(value == share || value.is_nan() && share.is_nan())
                }
                other => panic!("{share}: {other:?}"),
            }
        }
    }

    #[test]
    fn the_normal_force_row_holds_the_share_of_the_weight() {
        // the first ZMP row is f_z >= share M g: with the previous momentum's
        // rate of the rows' helper, its bound moves with the share as
        // (share - 1) dt
        let lo = |share: f64| {
            let params = QpParams {
                min_normal_force_share: share,
                ..QpParams::default()
            };
            rows_at(&params, 0.015).l[0]
        };
        let dt = QpParams::default().dt;
        assert!((lo(0.6) - lo(0.2) - 0.4 * dt).abs() < 1e-15);
    }
}
