//! [`Controller::step`]: the whole 1 kHz tick in one allocation-free call —
//! the walking pattern of \[P\] III (adaptation, stance, footprints, ZMP
//! reference, preview control; 1.6 s behind the human) feeding the QP
//! tracker of \[P\] IV.
//!
//! Until the pattern has filled its delay line the robot holds its initial
//! standing pose. The pattern's world (the human's, mapped through the
//! marionette) is aligned once with the robot's: the planar rigid motion
//! that takes the midpoint and heading of the first footprints onto the
//! midpoint of the robot's soles, heading zero.
use super::balance::BalanceGains;
use super::imitation::Mode;
use super::pose::{PoseError, standing_pose};
use super::{
    ControlError, Footprint, Measurement, PatternFrame, Support, TickReport, Tracker, TrackerParams,
};
use crate::human::HumanSample;
use crate::kinematics::{Data, Pose};
use crate::model::Side;
use crate::pattern::{
    Abduction, FootYaw, Pattern, PatternError, PatternOutput, PatternParams, Stance, StepLimit,
    Swing, ZmpParams,
};
use crate::robot::{MODEL, NQ, NV, ROBOT};

/// Everything that configures a [`Controller`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerParams {
    /// Imitation (\[P\] IV) or the conventional baseline (\[P\] V-A).
    pub mode: Mode,
    /// Standing COM height at the start, which is also the cart-table
    /// height of the preview control (m). The conventional controller
    /// keeps it fixed.
    pub com_height: f64,
    /// The pattern generator's parameters (its `dt` and cart-table height
    /// are set from the tracker's and `com_height`; its step limit too,
    /// when `limit_steps`).
    pub pattern: PatternParams,
    /// Whether the footprints are limited to what the robot can step
    /// (default true): [`StepLimit::for_robot`] at the tracker's velocity
    /// limit scale replaces `pattern.step_limit`. With `false` the pattern's
    /// own `step_limit` is used (default: none, the human's footprints).
    pub limit_steps: bool,
    /// Whether the walk-in stands the feet as far apart as the robot's
    /// standing pose does (default true): its sole spacing replaces
    /// `pattern.stance_width`, so the pattern's first footprints are the
    /// robot's soles. With `false`, `pattern.stance_width` is used (default
    /// 0: the person's).
    pub stand_as_robot: bool,
    /// The tracker's parameters.
    pub tracker: TrackerParams,
}

impl ControllerParams {
    /// Defaults for `mode`: the imitation stands with its COM at
    /// [`IMITATION_COM_HEIGHT`], the conventional controller at
    /// [`CONVENTIONAL_COM_HEIGHT`] (\[P\] V-A: 0.92 m for TORO); each
    /// has its balance gains ([`BalanceGains::IMITATION`],
    /// [`BalanceGains::CONVENTIONAL`]).
    pub fn new(mode: Mode) -> Self {
        let (com_height, balance) = match mode {
            Mode::Imitation => (IMITATION_COM_HEIGHT, BalanceGains::IMITATION),
            Mode::Conventional => (CONVENTIONAL_COM_HEIGHT, BalanceGains::CONVENTIONAL),
        };
        let tracker = TrackerParams::new(com_height);
        let (zmp_back, swing_ramp, lift_off_margin) = match mode {
            Mode::Imitation => (
                IMITATION_ZMP_BACK,
                tracker.planned_swing_ramp,
                tracker.lift_off_margin,
            ),
            Mode::Conventional => (
                CONVENTIONAL_ZMP_BACK,
                CONVENTIONAL_SWING_RAMP,
                CONVENTIONAL_LIFT_OFF_MARGIN,
            ),
        };
        ControllerParams {
            mode,
            com_height,
            pattern: PatternParams {
                zmp: ZmpParams {
                    back: zmp_back,
                    ..ZmpParams::DEFAULT
                },
                walk_in: ROBOT_WALK_IN,
                min_double_support: ROBOT_MIN_DOUBLE_SUPPORT,
                foot_yaw: FootYaw::Turning,
                abduction: Abduction::LegLine,
                lateral_from_stride: true,
                ..PatternParams::DEFAULT
            },
            limit_steps: true,
            stand_as_robot: true,
            tracker: TrackerParams {
                balance,
                planned_swing_ramp: swing_ramp,
                lift_off_margin,
                ..tracker
            },
        }
    }

    /// What a robot with its own dynamics and foot sensors (MuJoCo,
    /// EtherCAT) takes beyond the kinematic plant's defaults: the foot
    /// stabiliser on with the settings measured for each controller
    /// ([`crate::control::PHYSICAL_IMITATION_STABILIZER`],
    /// [`crate::control::PHYSICAL_CONVENTIONAL_STABILIZER`]; they replace
    /// `tracker.stabilizer` whole); for the imitation the COM advance
    /// ([`crate::control::PHYSICAL_COM_ADVANCE`]) and a stronger, slower
    /// ZMP feedback ([`PHYSICAL_IMITATION_K_P`],
    /// [`PHYSICAL_IMITATION_ZMP_FILTER`]; `K_c` and the lean stay as they
    /// are), no ZMP-change cost ([`PHYSICAL_IMITATION_W_ZMP_CHANGE`]) and a
    /// larger least ground reaction
    /// ([`PHYSICAL_IMITATION_MIN_NORMAL_FORCE_SHARE`]); for the
    /// conventional baseline the short swing ramp
    /// ([`PHYSICAL_CONVENTIONAL_SWING_RAMP`]) and no lift-off wait
    /// ([`PHYSICAL_CONVENTIONAL_LIFT_OFF_WAIT`]).
    pub fn on_physical_robot(&mut self) {
        let t = &mut self.tracker;
        match self.mode {
            Mode::Imitation => {
                t.stabilizer = crate::control::PHYSICAL_IMITATION_STABILIZER;
                t.com_advance = crate::control::PHYSICAL_COM_ADVANCE;
                t.balance.k_p = PHYSICAL_IMITATION_K_P;
                t.balance.zmp_filter = PHYSICAL_IMITATION_ZMP_FILTER;
                t.qp.w_zmp_change = PHYSICAL_IMITATION_W_ZMP_CHANGE;
                t.qp.min_normal_force_share = PHYSICAL_IMITATION_MIN_NORMAL_FORCE_SHARE;
                t.qp.w_com_z_velocity = PHYSICAL_IMITATION_W_COM_Z_VELOCITY;
            }
            Mode::Conventional => {
                t.stabilizer = crate::control::PHYSICAL_CONVENTIONAL_STABILIZER;
                t.com_advance = 0.0;
                t.planned_swing_ramp = PHYSICAL_CONVENTIONAL_SWING_RAMP;
                t.lift_off_wait = PHYSICAL_CONVENTIONAL_LIFT_OFF_WAIT;
            }
        }
    }
}

/// The weight of the imitation's ZMP-change cost on a physical robot
/// ([`crate::control::imitation::QpParams::w_zmp_change`], which has the
/// measurements): none. The kinematic plant's 1e4 made MuJoCo walks fall.
pub const PHYSICAL_IMITATION_W_ZMP_CHANGE: f64 = 0.0;

/// The smallest ground reaction the imitation's ZMP rows allow on a
/// physical robot, as a share of the weight
/// ([`crate::control::imitation::QpParams::min_normal_force_share`]; the
/// kinematic plant's is 0.2). On MuJoCo 72 % of the steady ticks with the
/// sensor ZMP outside the support polygon had the stance foot loaded with
/// less than 70 % of the weight: after the stance knee's extension early in
/// single support (the COM 6 cm up in 0.2 s on the right turn) the COM
/// decelerated downward at up to 7 m/s², and the unloaded foot rolled onto
/// its heel or inner edge. Measured there (the 14 walks, steady ticks with
/// the sensor ZMP outside / the contacts' centre of pressure outside): 0.2
/// 572 / 255, 0.5 550 / 330, 0.6 457 / 263, 0.7 445 / 283, 0.75 442 / 248,
/// 0.85 1 307 / 787 and a walk fell with `K_c` 0.2 % off. On the kinematic
/// plant 0.6 left 4 steady ticks with the ZMP under 1 cm inside (none at
/// 0.2) and dataset-1's knee μ 1 % higher.
pub const PHYSICAL_IMITATION_MIN_NORMAL_FORCE_SHARE: f64 = 0.6;

/// The imitation's damping of the COM's vertical velocity on a physical
/// robot ([`crate::control::imitation::QpParams::w_com_z_velocity`]; the
/// kinematic plant's is 0, as in \[P\]). On the turns the stance knee, bent
/// to 0.89 rad in the double support while the landing foot was still
/// coming down, straightened at its velocity limit (3.07 rad/s) in the
/// first 0.2 s of single support: the COM rose 6 cm, and braking it
/// unloaded the sole to 44 % of the weight onto its heel. The damping
/// lets the knee take its time where the COM would move fast. Measured on
/// MuJoCo (the imitation's seven walks, steady ticks with the sensor ZMP
/// outside the support polygon; in brackets the largest knee μ above the
/// kinematic plant's): 0: 424 (12 %); 1 000: 373; 2 000: 310; 3 000: 194
/// (22 %, dataset-2 walk 1); 5 000: 125 (30 %, beyond the 25 % asked);
/// 10⁴: 116. The 14 walks of `mujoco_walk` (sensor / true centre of
/// pressure outside): 428 / 250 without, 197 / 132 with 3 000, 129 / 74
/// with 5 000. On the kinematic plant 3 000 raised knee μ 3-7 %
/// (dataset-2 walk 2 to 0.225, over \[P\]'s 0.2154), so it stays off there.
pub const PHYSICAL_IMITATION_W_COM_Z_VELOCITY: f64 = 3000.0;

/// The imitation's ZMP error gain `K_p` on a physical robot (1/s; the
/// kinematic plant's is [`BalanceGains::IMITATION`]'s 1.2). On MuJoCo the
/// stance foot rolls onto its edge where the encoders do not see it, and
/// the ZMP feedback is what brings the COM back. Measured there (the
/// imitation's seven walks, steady ticks with the sensor ZMP outside the
/// support polygon, with the physical stabiliser; `T_f` 0.1 s unless
/// said): `K_p` 0.9: 1 012 (and dataset-2 walk 1's knee μ 35 % above the
/// kinematic plant's); 1.2: 854; 1.35: 757; 1.5: 721; 1.8: 724; 1.5 with
/// `T_f` 0.13 s: 652, with 0.16 s: 621 (true centre of pressure 401);
/// 1.8 with 0.13 s: 627. On the kinematic plant `K_p` 1.5 made the
/// commanded ZMP ring (ticks where it reverses by over 1 cm: 5 172 →
/// 12 379 over the seven walks) and 65 ticks unbalanced instead of 55, so
/// the kinematic default stays.
pub const PHYSICAL_IMITATION_K_P: f64 = 1.5;

/// The imitation's ZMP error filter `T_f` on a physical robot (s): with
/// [`PHYSICAL_IMITATION_K_P`] just above the delayed loop's guide
/// `K_p / ω²` = 0.153 s at 1.0 m (`balance`'s module docs).
pub const PHYSICAL_IMITATION_ZMP_FILTER: f64 = 0.16;

/// How far behind the sole's middle the imitation's walking ZMP
/// reference starts (m; [`ZmpParams::back`]). The pattern's COM then runs
/// that much further behind the stance foot, and the stance knee can
/// follow the person's, straighter, without the feet or the COM task
/// giving way. Kinematic plant (knee μ of the built-in walk and dataset-2
/// walk 1; steady walking ticks over the seven walks with the ZMP under
/// 1 cm inside): 0: 0.1649, 0.2139, 55; 0.01: 0.1545, 0.1998, 50; 0.015:
/// 0.1494, 0.1933, 55; 0.02: 0.1441, 0.1883, 35; 0.025: 0.1384, 0.1826,
/// 52; 0.03: 0.1333, 0.1775, 69. MuJoCo (the imitation's seven walks,
/// steady ticks with the sensor ZMP, and the true centre of pressure,
/// outside the support polygon): 0: 621, 401; 0.01: 577, 250; 0.02: 558,
/// 311, but there the built-in walk's knee μ on MuJoCo (0.1925) is 34 %
/// above the kinematic plant's (issue 7 allows 25 %): MuJoCo's knee μ
/// gains less from the offset than the kinematic plant's; 0.03: 854. So
/// 0.01, which holds every walk within 25 % (at most 14 %).
pub const IMITATION_ZMP_BACK: f64 = 0.01;

/// How far behind the sole's middle the conventional baseline's walking
/// ZMP reference starts (m; [`ZmpParams::back`]). Its swing is an
/// equality from rest to rest, and with all its tasks equalities the QP
/// has no freedom left in single support: the swing foot's horizontal
/// speed-up after lift-off is taken up by the rest of the body and
/// pushes the ZMP forward, on the kinematic plant 9-19 cm ahead of the
/// reference for 20-50 ms (the stance sole reaches 9.5 cm ahead of its
/// middle). Starting the reference 4 cm back and the speed-up over 0.3
/// of the single support ([`CONVENTIONAL_SWING_RAMP`]) puts it inside.
/// Kinematic plant, share of the steady walking ticks balanced (built-in
/// walk, dataset-2 walk 1): ramp 0.1, no offset: 98.37 %, 96.74 %;
/// ramp 0.1, 2 cm: 98.68 %, 97.07 %; ramp 0.1, 4 cm: 98.81 %, 97.40 %;
/// ramp 0.3, none: 97.00 %, 97.64 % (the ZMP 9 cm ahead, but longer);
/// ramp 0.5, none: 96.71 %, 93.45 %; ramp 0.3, 4 cm: 99.99 %, 99.99 %;
/// ramp 0.5, 4 cm: 99.98 %, 99.83 %. The conventional knee μ rises by
/// about 3 % (1.0205 → 1.0519 on dataset-2 walk 1).
pub const CONVENTIONAL_ZMP_BACK: f64 = 0.04;

/// The conventional baseline's planned swing ramp on the kinematic plant
/// ([`TrackerParams::planned_swing_ramp`]; see [`CONVENTIONAL_ZMP_BACK`]).
pub const CONVENTIONAL_SWING_RAMP: f64 = 0.3;

/// The conventional baseline's planned swing ramp on a physical robot:
/// the tracker's default ([`crate::control::PLANNED_SWING_RAMP`], 0.1).
/// On MuJoCo the servos' lag already smooths the swing's speed-up, and
/// the longer ramp's higher peak speed costs more (the conventional's seven walks, steady ticks with the sensor ZMP
/// outside the support polygon: ramp 0.1 and the 4 cm offset 30, ramp 0.3
/// and 4 cm 244, ramp 0.3 alone 91, ramp 0.1 without the offset 20).
pub const PHYSICAL_CONVENTIONAL_SWING_RAMP: f64 = crate::control::PLANNED_SWING_RAMP;

/// How far inside the new support sole the conventional controller's
/// measured ZMP must be before the foot the pattern lifts leaves the
/// ground (m; [`TrackerParams::lift_off_margin`], the imitation's is 0).
/// On the C3D walk the person's gait events leave one step without double
/// support (2.771 s on the recording's clock): the pattern lifts the
/// foot that carries the robot. Lifting it at once put the kinematic
/// plant's ZMP 8 cm outside the new sole for 30 ms (99.69 % of the steady
/// ticks balanced); waiting for the ZMP to reach the sole, 4-8 mm inside
/// on 3 ticks (99.95 %); 1 cm inside, 100 %.
pub const CONVENTIONAL_LIFT_OFF_MARGIN: f64 = 0.01;

/// The conventional controller's [`TrackerParams::lift_off_wait`] on a
/// physical robot (s): it lifts its feet when the pattern does. On MuJoCo
/// its servos carry the weight over later than the kinematic plant, the
/// foot waited at nearly every step and its swing, shortened to the
/// phase's rest, landed harder (the seven walks' steady ticks with the
/// sensor ZMP outside: 510 waiting for the ZMP to reach the sole, 79 with
/// the swing kept on the phase's clock, 31 without the wait).
pub const PHYSICAL_CONVENTIONAL_LIFT_OFF_WAIT: f64 = 0.0;

/// The shortest double support of the controller's pattern (s; see
/// [`PatternParams::min_double_support`]). The C3D walk's gait events
/// leave double supports of 0 to 85 ms (0 at 2.771 s on its clock, 13 and
/// 24 ms at two more): where there is none, a position-controlled robot
/// lands one foot as it lifts the other. On MuJoCo that landing hit at
/// 2.6 times the weight, bounced, and the sole then stood on its inner
/// edge; with 30 ms the C3D walk's steady ticks with the sensor ZMP
/// outside went from 57 to 12. Measured (the imitation's seven MuJoCo
/// walks, steady ticks with the sensor ZMP outside; the kinematic plant's
/// steady ticks with the ZMP under 1 cm inside, none without): 0: 194;
/// 0.03: 154, none; 0.04: 139, 2; 0.05: 103, 5 (one 3.2 cm outside, a
/// swing shortened into its landing); 0.08 and 0.1 (with the single
/// support allowed to end up to halfway early): 140, 21 and 146, 49, up
/// to 45 m outside. `mujoco_walk`'s 14 walks (sensor / true centre of
/// pressure outside): 232 / 149 → 191 / 106.
pub const ROBOT_MIN_DOUBLE_SUPPORT: f64 = 0.03;

/// The walk-in of the controller's pattern (s; see
/// [`PatternParams::walk_in`]). Started from the middle of a walk (a
/// recording cut there, or a live stream joined in single support), the
/// robot had to lift a foot with its COM between both feet: the QP was
/// infeasible, the relaxed equalities let the stance foot turn, and on
/// dataset-2 walk 2 cut at 0.5-2 s the trunk spun round (body error 179°,
/// 1-16 % of the ticks balanced; 83-91 % with the walk-in). On MuJoCo
/// the recordings fell at the first step. Whole recordings: balanced share
/// 99.1/85.2/82.7/75.5/73.5/94.1 % (dataset-1, dataset-2 walk 1, walk 2,
/// turn left, turn right, C3D; 99.0/86.2/79.2/65.7/70.7/88.8 without).
pub const ROBOT_WALK_IN: f64 = 0.8;

/// Standing COM height of the imitation controller (m): knees bent about
/// 15° on TORO, near the stretched-knee height the human's gait leads to.
pub const IMITATION_COM_HEIGHT: f64 = 1.0;
/// COM height of the conventional controller (m), \[P\] V-A.
pub const CONVENTIONAL_COM_HEIGHT: f64 = 0.92;

/// Why a controller could not be built or a tick failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ControllerError {
    /// The tracker.
    Control(ControlError),
    /// The pattern generator.
    Pattern(PatternError),
    /// No standing pose at the requested height.
    Pose(PoseError),
}

impl core::fmt::Display for ControllerError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ControllerError::Control(e) => write!(f, "{e}"),
            ControllerError::Pattern(e) => write!(f, "walking pattern: {e}"),
            ControllerError::Pose(e) => write!(f, "{e}"),
        }
    }
}

impl From<ControlError> for ControllerError {
    fn from(e: ControlError) -> Self {
        ControllerError::Control(e)
    }
}

impl From<PatternError> for ControllerError {
    fn from(e: PatternError) -> Self {
        ControllerError::Pattern(e)
    }
}

/// What the controller is doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControllerState {
    /// Holding the initial pose while the pattern's delay line fills.
    Waiting,
    /// Tracking the walking pattern.
    Walking,
}

/// The result of one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output {
    /// Joint position commands (within the position limits).
    pub q_cmd: [f64; NQ],
    /// The commanded joint velocities.
    pub qd_cmd: [f64; NQ],
    /// State.
    pub state: ControllerState,
    /// The tracker's report (when walking).
    pub report: Option<TickReport>,
    /// The pattern at the delayed time (when walking), aligned to the
    /// robot's world.
    pub pattern: Option<PatternOutput<NQ>>,
    /// The frame the tracker was given (when walking).
    pub frame: Option<PatternFrame>,
}

impl Output {
    /// The person's knee angles (right, left; rad, robot joint
    /// coordinates) the knee task tracked this tick: the frame's while the
    /// person's motion lasts; `None` when not walking, and once the delayed
    /// pattern is past the person's last sample
    /// ([`PatternOutput::human_ended`]: the knees then hold, which is no
    /// human motion to compare with). What the knee metrics compare with.
    pub fn knee_reference(&self) -> Option<[f64; 2]> {
        let (po, frame) = (self.pattern.as_ref()?, self.frame.as_ref()?);
        (!po.human_ended).then(|| frame.knee.map(|k| k[0]))
    }
}

/// Planar rigid motion pattern world → robot world.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Align {
    from: [f64; 2],
    to: [f64; 2],
    yaw: f64,
    cos: f64,
    sin: f64,
}

impl Align {
    fn point(&self, p: [f64; 2]) -> [f64; 2] {
        let (x, y) = (p[0] - self.from[0], p[1] - self.from[1]);
        [
            self.to[0] + self.cos * x - self.sin * y,
            self.to[1] + self.sin * x + self.cos * y,
        ]
    }
    fn vector(&self, v: [f64; 2]) -> [f64; 2] {
        [
            self.cos * v[0] - self.sin * v[1],
            self.sin * v[0] + self.cos * v[1],
        ]
    }
    fn footprint(&self, f: &crate::pattern::Footprint) -> crate::pattern::Footprint {
        crate::pattern::Footprint {
            position: self.point(f.position),
            yaw: f.yaw + self.yaw,
            ..*f
        }
    }
}

/// The walking-imitation controller: human samples and measurements in,
/// joint commands out. Large (the pattern's 1.6 s delay line): build it
/// in place with [`Controller::init`] on storage you own (a `static`, or a
/// thread with a big stack).
pub struct Controller {
    pattern: Pattern<NQ, NV>,
    tracker: Option<Tracker>,
    params: ControllerParams,
    initial: (Pose, [f64; NQ]),
    align: Option<Align>,
    ticks: u64,
}

/// Monotone piecewise-cubic interpolation of the via points at time `t`:
/// position and velocity per axis (Fritsch–Carlson tangents).
fn swing_at(s: &Swing, t: f64) -> [[f64; 3]; 2] {
    let via = &s.via;
    let n = via.len();
    if n == 0 {
        return [[0.0; 3]; 2];
    }
    if t <= via[0].time {
        return [via[0].position, [0.0; 3]];
    }
    if t >= via[n - 1].time {
        return [via[n - 1].position, [0.0; 3]];
    }
    let mut k = 0;
    while k + 2 < n && via[k + 1].time <= t {
        k += 1;
    }
    let (t0, t1) = (via[k].time, via[k + 1].time);
    let h = (t1 - t0).max(1e-9);
    let mut pos = [0.0; 3];
    let mut vel = [0.0; 3];
    for a in 0..3 {
        let slope = |i: usize| {
            let dt = (via[i + 1].time - via[i].time).max(1e-9);
            (via[i + 1].position[a] - via[i].position[a]) / dt
        };
        let tangent = |i: usize| -> f64 {
            if i == 0 || i + 1 >= n {
                return 0.0; // the foot starts and ends at rest
            }
            let (l, r) = (slope(i - 1), slope(i));
            if l * r <= 0.0 {
                0.0
            } else {
                2.0 / (1.0 / l + 1.0 / r)
            }
        };
        let (m0, m1) = (tangent(k), tangent(k + 1));
        let u = ((t - t0) / h).clamp(0.0, 1.0);
        let (u2, u3) = (u * u, u * u * u);
        let (p0, p1) = (via[k].position[a], via[k + 1].position[a]);
        pos[a] = (2.0 * u3 - 3.0 * u2 + 1.0) * p0
            + (u3 - 2.0 * u2 + u) * h * m0
            + (-2.0 * u3 + 3.0 * u2) * p1
            + (u3 - u2) * h * m1;
        vel[a] = ((6.0 * u2 - 6.0 * u) * p0 + (-6.0 * u2 + 6.0 * u) * p1) / h
            + (3.0 * u2 - 4.0 * u + 1.0) * m0
            + (3.0 * u2 - 2.0 * u) * m1;
    }
    [pos, vel]
}

impl Controller {
    /// A controller that is not set up (a `const`, for in-place
    /// construction); call [`Controller::init`].
    pub const EMPTY: Self = Controller {
        pattern: Pattern::EMPTY,
        tracker: None,
        params: ControllerParams {
            mode: Mode::Imitation,
            com_height: IMITATION_COM_HEIGHT,
            pattern: PatternParams::DEFAULT,
            limit_steps: true,
            stand_as_robot: true,
            tracker: TrackerParams {
                qp: super::imitation::QpParams {
                    w_body: 0.0,
                    w_knee: 0.0,
                    w_foot: 0.0,
                    w_momentum: 0.0,
                    w_smooth: 0.0,
                    w_zmp_change: 0.0,
                    w_com_height: 0.0,
                    w_com_z_velocity: 0.0,
                    regularisation: 0.0,
                    k_foot: 0.0,
                    k_body: 0.0,
                    k_knee: 0.0,
                    k_com_z: 0.0,
                    knee_min: 0.0,
                    knee_acc_max: 0.0,
                    limit_deceleration: 0.0,
                    floor_acc_max: 0.0,
                    e_pxm: 0.0,
                    e_pym: 0.0,
                    velocity_limit_scale: 0.0,
                    dt: 0.0,
                    com_height_constraint: true,
                    zmp_margin: None,
                    body_tilt_max: None,
                    body_yaw_max: None,
                    acceleration_max: None,
                    min_normal_force_share: 0.0,
                },
                balance: super::balance::BalanceGains {
                    k_p: 0.0,
                    k_c: 0.0,
                    error_limit: 0.0,
                    zmp_filter: 0.0,
                    lean_time: 0.0,
                    lean_limit: 0.0,
                },
                switch_duration: 0.0,
                fallback_deceleration: 0.0,
                com_height: 0.0,
                solver: crate::qp::Settings::DEFAULT,
                relaxation_weight: 0.0,
                com_relaxation_weight: 0.0,
                swing_relaxation_weight: 0.0,
                com_yield: 0.0,
                double_support_release: 0.0,
                release_zmp_margin: 0.0,
                lift_off_wait: 0.0,
                lift_off_margin: 0.0,
                touchdown_from_encoders: false,
                contact_over_tick: false,
                knee_lead_in: 0.0,
                com_lead_in: 0.0,
                com_advance: 0.0,
                swing_clearance: 0.0,
                imitation_swing: crate::control::SwingPath::Planned,
                planned_swing_height: 0.0,
                planned_swing_ramp: 0.0,
                stabilizer: super::stabilizer::StabilizerParams::DEFAULT,
                hip: super::hip::HipParams::DEFAULT,
            },
        },
        initial: (
            Pose::from_parts(
                nalgebra::Translation3::new(0.0, 0.0, 0.0),
                nalgebra::Rotation3::from_matrix_unchecked(nalgebra::Matrix3::new(
                    1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0,
                )),
            ),
            [0.0; NQ],
        ),
        align: None,
        ticks: 0,
    };

    /// Sets the controller up in place: the standing pose at
    /// `params.com_height`, the pattern and the tracker.
    pub fn init(&mut self, params: &ControllerParams) -> Result<(), ControllerError> {
        self.tracker = None;
        let (base, q) = standing_pose(params.com_height).map_err(ControllerError::Pose)?;
        let mut pp = params.pattern;
        pp.dt = params.tracker.qp.dt;
        pp.preview.com_height = params.com_height;
        if params.limit_steps {
            let mut data = Data::<NQ, NV>::new(&MODEL);
            pp.step_limit = StepLimit::for_robot(
                &MODEL,
                &ROBOT,
                &mut data,
                params.tracker.qp.velocity_limit_scale,
            )
            .ok_or(ControllerError::Pattern(PatternError::BadParameter {
                name: "step_limit (no hip-flexion joint in the robot's human map)",
                value: params.tracker.qp.velocity_limit_scale,
            }))?;
        }
        let mut tp = params.tracker;
        tp.com_height = params.com_height;
        let tracker = Tracker::new(params.mode, tp, base, q)?;
        if params.stand_as_robot {
            let [r, l] = &tracker.soles().pose;
            let d = l.translation.vector - r.translation.vector;
            pp.stance_width = libm::sqrt(d.x * d.x + d.y * d.y);
        }
        self.pattern.init(&MODEL, &ROBOT, &pp)?;
        self.tracker = Some(tracker);
        self.params = *params;
        self.params.pattern = pp;
        self.params.tracker = tp;
        self.initial = (base, q);
        self.align = None;
        self.ticks = 0;
        Ok(())
    }

    /// The initial standing pose `(world_from_base, q)`.
    pub fn initial_pose(&self) -> &(Pose, [f64; NQ]) {
        &self.initial
    }

    /// The parameters in use.
    pub fn params(&self) -> &ControllerParams {
        &self.params
    }

    /// The tracker (after [`Controller::init`]).
    pub fn tracker(&self) -> Option<&Tracker> {
        self.tracker.as_ref()
    }

    /// What the robot was actually commanded this tick (see
    /// [`Tracker::commanded`]); nothing before [`Controller::init`].
    pub fn commanded(&mut self, q: &[f64; NQ]) {
        if let Some(t) = self.tracker.as_mut() {
            t.commanded(q);
        }
    }

    /// The pattern generator.
    pub fn pattern(&self) -> &Pattern<NQ, NV> {
        &self.pattern
    }

    /// The person's motion has ended (the end of a recording): the robot
    /// finishes the step in progress and stands on both feet (see
    /// [`Pattern::finish`]). Later ticks go on with the newest sample held.
    pub fn finish(&mut self) -> Result<(), ControllerError> {
        self.pattern.finish().map_err(ControllerError::Pattern)
    }

    /// One 1 kHz tick: `human` is the newest human sample (the same again
    /// when none is new), `m` what the robot measured.
    pub fn step(
        &mut self,
        human: &HumanSample,
        m: &Measurement,
    ) -> Result<Output, ControllerError> {
        let Some(tracker) = self.tracker.as_mut() else {
            return Err(ControllerError::Pattern(PatternError::NotInitialised));
        };
        self.ticks += 1;
        let out = self.pattern.step(human)?;
        let Some(mut po) = out else {
            return Ok(Output {
                q_cmd: *tracker.q(),
                qd_cmd: [0.0; NQ],
                state: ControllerState::Waiting,
                report: None,
                pattern: None,
                frame: None,
            });
        };
        // align the pattern's world with the robot's, once
        let align = match self.align {
            Some(a) => a,
            None => {
                let a = make_align(&po, tracker)?;
                self.align = Some(a);
                a
            }
        };
        for f in po.feet.iter_mut().flatten() {
            *f = align.footprint(f);
        }
        if let Some(f) = po.next_footprint.as_mut() {
            *f = align.footprint(f);
        }
        if let Some(s) = po.swing.as_mut() {
            if let Some(fr) = s.from.as_mut() {
                *fr = align.footprint(fr);
            }
            s.to = align.footprint(&s.to);
            for v in s.via.iter_mut() {
                let p = align.point([v.position[0], v.position[1]]);
                v.position[0] = p[0];
                v.position[1] = p[1];
                v.yaw += align.yaw;
            }
        }
        po.zmp_ref = align.point(po.zmp_ref);
        po.zmp = align.point(po.zmp);
        po.com = align.point(po.com);
        po.com_velocity = align.vector(po.com_velocity);
        po.com_acceleration = align.vector(po.com_acceleration);

        let frame = frame_from_pattern(&po, tracker)?;
        let q_prev = *tracker.q();
        let (q_cmd, report) = tracker.step(&frame, m)?;
        let dt = tracker.params().qp.dt;
        let mut qd_cmd = [0.0; NQ];
        for j in 0..NQ {
            qd_cmd[j] = (q_cmd[j] - q_prev[j]) / dt;
        }
        Ok(Output {
            q_cmd,
            qd_cmd,
            state: ControllerState::Walking,
            report: Some(report),
            pattern: Some(po),
            frame: Some(frame),
        })
    }
}

fn make_align(po: &PatternOutput<NQ>, tracker: &Tracker) -> Result<Align, ControlError> {
    let (Some(r), Some(l)) = (po.feet[0], po.feet[1]) else {
        // one foot unknown: align on the known one's heading, midpoint of COM
        return Ok(Align {
            from: po.com,
            to: [tracker.data().com.x, tracker.data().com.y],
            yaw: 0.0,
            cos: 1.0,
            sin: 0.0,
        });
    };
    let from = [
        (r.position[0] + l.position[0]) / 2.0,
        (r.position[1] + l.position[1]) / 2.0,
    ];
    let heading = r.yaw + super::wrap(l.yaw - r.yaw) / 2.0;
    let mut to = [0.0; 2];
    for s in &tracker.soles().pose {
        to[0] += s.translation.vector.x / 2.0;
        to[1] += s.translation.vector.y / 2.0;
    }
    let yaw = -heading;
    Ok(Align {
        from,
        to,
        yaw,
        cos: libm::cos(yaw),
        sin: libm::sin(yaw),
    })
}

fn to_footprint(f: &crate::pattern::Footprint) -> Footprint {
    Footprint {
        position: f.position,
        yaw: f.yaw,
    }
}

/// The tracker's view of the pattern.
fn frame_from_pattern(
    po: &PatternOutput<NQ>,
    tracker: &Tracker,
) -> Result<PatternFrame, ControlError> {
    let support = match po.stance {
        Stance::Ls => Support::Single(Side::Left),
        Stance::Rs => Support::Single(Side::Right),
        Stance::Dsl | Stance::Dsr => Support::Double,
    };
    let mut footprints = [Footprint {
        position: [0.0; 2],
        yaw: 0.0,
    }; 2];
    let mut swing = [[[0.0; 3]; 2]; 2];
    for side in Side::BOTH {
        let i = side.index();
        // where the robot's sole is now (for a foot the pattern has no footprint of yet)
        let s = tracker.soles().pose[i];
        let here = Footprint {
            position: [s.translation.vector.x, s.translation.vector.y],
            yaw: libm::atan2(s.rotation.matrix()[(1, 0)], s.rotation.matrix()[(0, 0)]),
        };
        footprints[i] = po.feet[i].as_ref().map(to_footprint).unwrap_or(here);
        swing[i] = [
            [footprints[i].position[0], footprints[i].position[1], 0.0],
            [0.0; 3],
        ];
    }
    if let Support::Single(stance) = support {
        let sw = stance.other().index();
        if let Some(s) = &po.swing {
            footprints[sw] = to_footprint(&s.to);
            swing[sw] = swing_at(s, po.time);
        } else if let Some(n) = &po.next_footprint {
            footprints[sw] = to_footprint(n);
        }
    }
    let new_support = match po.stance {
        Stance::Dsl => Some(Side::Left),
        Stance::Dsr => Some(Side::Right),
        _ => None,
    };
    let knee = ROBOT.legs.map(|leg| {
        if po.human_ended {
            // past the person's last sample there is no knee motion to
            // follow: the knees hold where they are (their task keeps them
            // still unless the feet and the COM need them)
            [tracker.q()[leg.knee], 0.0]
        } else {
            [po.q[leg.knee], po.qd[leg.knee]]
        }
    });
    Ok(PatternFrame {
        support,
        phase_elapsed: po.time_in_phase.max(0.0),
        phase_duration: po.phase_duration.max(tracker.params().qp.dt),
        footprints,
        swing,
        zmp: po.zmp,
        com: [po.com, po.com_velocity, po.com_acceleration],
        knee,
        new_support,
        phase_end_known: po.phase_end.is_some(),
    })
}
