//! # From human motion to footprints and a balanced walking pattern (\[P\] III)
//!
//! Everything here runs inside the 1 kHz tick, allocation-free and with
//! fixed-size storage. One [`Pattern`] takes, every control period `Δt`, the
//! newest human sample and returns the walking pattern for a *delayed* time
//! `t_d`, [`PREVIEW`] periods (1.6 s at 1 kHz) behind the front:
//!
//! ```text
//!   human sample ──► upsampling ──► adaptation (eq. 1) ──► q(t)  ──────────────┐ delay line
//!        │                                  └─► marionette FK ──► m_r, m_l     │ (N + 1 slots:
//!        └─► stance FSM (Fig. 4) ──► stance changes ──► footprints ──► p_ref(t) ┘  q, p_ref)
//!                                                              preview control (eq. 2)
//!                                                     ──► q(t_d), q̇(t_d), p_ref(t_d), c(t_d), ċ, c̈
//! ```
//!
//! - [`adapt`]: the joint tracking systems of \[P\] eq. 1 and Fig. 3.
//! - [`stance`]: the support conditions and the state machine of Fig. 4.
//! - [`footprints`]: the marionette, the footprints and the swing via points.
//! - [`zmp`]: the reference ZMP of \[P\] III-C1.
//! - [`preview`]: the cart-table model of \[P\] eq. 2 under Kajita's preview
//!   control.
//!
//! ## Time
//! All times are on the human source's clock ([`HumanSample::time`]).
//! Human samples come at the source rate (30 to 240 Hz); the tick runs at
//! `1/Δt`. **Upsampling is linear interpolation** between the last two
//! samples on a *front clock* `τ` that advances by `Δt` per tick and is
//! kept within `[t_{n−1}, t_n]` (the last two sample times): the front runs
//! at most one source period behind the newest sample, and holds the newest
//! sample when the next one is late. The stance estimator runs on the
//! source samples themselves. The delayed time is the front time of the
//! slot leaving the delay line, `t_d = τ(k − N)`.
//!
//! Since the front is 1.6 s ahead of the output, every stance change and
//! footprint within the preview window is known when the output needs it;
//! when a change is recognised (a little after it happened: the support
//! conditions' minimum times), the reference ZMP already written for later
//! slots is rewritten from the change on.
//!
//! ## Use (the controller's side)
//! ```text
//! let mut p: Pattern<NQ, NV> = Pattern::EMPTY;      // or in a static / Box
//! p.init(&MODEL, &ROBOT, &PatternParams::DEFAULT)?; // gains: ~5 ms, bounded
//! every tick:  if let Some(out) = p.step(&newest_sample)? { ... }
//! ```
//! [`PatternOutput`] holds, for `t_d`: the adapted `q`, `q̇` (knee
//! tracking), the stance and its timing (`phase_start`, `time_in_phase`,
//! `phase_end` when known — it is, within the preview — and
//! `phase_duration`), the footprints of both feet and the next one, the
//! swing via points during a single support, the reference ZMP, the
//! cart-table ZMP and the COM position, velocity and acceleration (x, y;
//! the height is the parameter `com_height`). [`Pattern::upcoming`] lists
//! the stance changes and footprints known beyond `t_d`. A rejected sample
//! is reported in [`PatternOutput::input`] / [`Pattern::last_input`] and
//! the last good one is held.
//!
//! Cost of a tick: one adaptation step, at most one stance-estimator step,
//! a marionette forward kinematics every 10 ms, one reference evaluation,
//! and one preview step (2 × 1600 multiply-adds); when a stance change is
//! recognised the reference of the slots after it is re-evaluated (a
//! double support and the recognition latency: about 200 slots; once, when
//! the stance is first known, all `N + 1`).
//!
//! ## Memory
//! A `Pattern` for TORO is about 270 kB (the delay line holds `N + 1`
//! joint vectors and references). Build it in place: [`Pattern::EMPTY`] is
//! a `const` (usable in a `static` or written into `Box::new_uninit`), then
//! [`Pattern::init`] sets it up without any large temporary.
pub mod adapt;
pub mod footprints;
pub mod preview;
pub mod ring;
pub mod stance;
pub mod zmp;

pub use adapt::{AdaptParams, AdaptReport, Adapter};
pub use footprints::{Footprint, Phase, StepLimit, Swing, VIA_POINTS, ViaPoint};
pub use preview::{PREVIEW, PreviewParams};
pub use stance::{Stance, StanceChange, StanceParams};
pub use zmp::ZmpParams;

use crate::human::{HumanSample, Segment, dof_index, rot};
use crate::kinematics::{self, Data, KinematicsError, Pose};
use crate::model::{HumanDof, Model, RobotInfo, Side, SoleRect};
use footprints::{History, MarionetteSample};
use nalgebra::{Rotation3, SVector, Translation3};
use preview::{CartTable, PreviewGains};
use ring::Ring;
use stance::StanceEstimator;
use zmp::{Timeline, ZmpReference};

/// Slots of the delay line: the output slot and the `N` previewed ones.
pub const SLOTS: usize = PREVIEW + 1;

/// Every parameter of the pattern.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PatternParams {
    /// Control period `Δt` (s).
    pub dt: f64,
    /// Joint-angle adaptation.
    pub adapt: AdaptParams,
    /// Support conditions.
    pub stance: StanceParams,
    /// Reference ZMP.
    pub zmp: ZmpParams,
    /// Preview control (its `com_height` is the cart-table height).
    pub preview: PreviewParams,
    /// Period (s) of the marionette samples kept for footprints and swings.
    pub marionette_period: f64,
    /// Which joint angles drive the marionette.
    pub marionette: MarionetteAngles,
    /// How far the robot can step (default [`StepLimit::NONE`]: the human's
    /// footprints scaled to the robot; the controller sets
    /// [`StepLimit::for_robot`]).
    pub step_limit: StepLimit,
    /// Walk-in (s; default 0, none: the phases are the person's; the
    /// controller sets [`crate::control::controller::ROBOT_WALK_IN`]). The robot starts standing, both
    /// feet down; a person recorded (or streamed) from the middle of a
    /// walk is already in single support, with the COM moving. So the
    /// robot's first phase is always a double support on both feet, side
    /// by side at the person's midpoint and heading, and it lasts until
    /// the person's first foot-off at least `walk_in` after the first
    /// sample: the person's steps before it are not taken, and the ZMP
    /// shifts onto the support foot of the robot's first single support
    /// at the end of that double support, as it does from standing. A
    /// person who starts standing longer than `walk_in` is unaffected.
    /// With a walk-in the preview's cart starts at rest above the first
    /// reference ZMP (without, joined mid-walk, it starts moving along the
    /// reference: dataset-2 walk 1 up to 4 cm off the midpoint, which the
    /// standing robot's first tick could not follow).
    pub walk_in: f64,
    /// Stance width of the walk-in (m, centre to centre across the mean
    /// heading; default 0: the person's offsets and headings). With a
    /// walk-in, the feet of the first double support are turned to one
    /// heading (their mean; with [`FootYaw::Turning`] the person's pelvis
    /// heading) and set this far apart about their midpoint, so that
    /// they are where the robot actually stands (the controller sets its
    /// standing sole spacing): the ZMP of the robot's first single support
    /// then lies on the sole it stands on. The person's steps are narrower
    /// than a robot's hips (dataset-1: 0.13 m against TORO's 0.226 m) and
    /// their feet not parallel (dataset-2 walk 2: 28 deg apart); with
    /// their footprints that ZMP lay 31-150 mm off the stance sole's
    /// centre line. The steps after it keep the person's offsets.
    pub stance_width: f64,
    /// Where the footprints' yaws come from (default
    /// [`FootYaw::Heading`]; the controller sets [`FootYaw::Turning`]).
    pub foot_yaw: FootYaw,
    /// Which human hip abduction the robot's hip roll follows (default
    /// [`Abduction::Thigh`]; the controller sets [`Abduction::LegLine`]).
    pub abduction: Abduction,
    /// Whether a step the step limit shortens takes its lateral offset
    /// across the person's walking direction (their stride's) rather than
    /// across the support foot's axis (default false; the controller sets
    /// true; see [`footprints`]).
    pub lateral_from_stride: bool,
    /// The shortest single support of the closing step (s, default 0.4,
    /// about a person's single support at a normal pace): when the
    /// person's motion ends mid-step ([`Pattern::finish`]), the airborne
    /// foot lands this long after its lift-off at the earliest.
    pub closing_swing: f64,
    /// The least time (s, default 0.4) from the person's last sample to
    /// the closing strike: a person who stops mid-swing leaves the knee
    /// bent (1.26 rad at the end of the right-turn recording), and the
    /// landing half of the closing step must straighten it. Landing at
    /// the last sample instead made the right turn's landing infeasible
    /// within the joint acceleration bounds (a 1.28 rad/s velocity jump);
    /// 0.2 / 0.3 / 0.4 / 0.5 s gave 404 / 444 / 369 / 371 ticks with the
    /// ZMP under 1 cm inside over the six recordings (imitation).
    pub closing_landing: f64,
    /// The shortest double support of a walk (s, default 0: the person's;
    /// the controller sets [`crate::control::controller::ROBOT_MIN_DOUBLE_SUPPORT`]).
    /// A double support the person kept shorter begins earlier: the
    /// single support before it ends this long before the next foot-off,
    /// shortened by at most a tenth (the strike's footprint stays the
    /// person's). Its start is moved while the preview still looks ahead
    /// of it; a change that comes too late for that leaves it as it is.
    pub min_double_support: f64,
}

/// Which human hip abduction the robot's hip roll (and so the marionette's
/// feet, the footprints' lateral offsets) follows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Abduction {
    /// The thigh's, [`HumanDof::HipAbduction`](crate::model::HumanDof)
    /// (anatomical).
    Thigh,
    /// The hip-to-ankle line's ([`crate::human::leg_line_abduction`]), when
    /// the sample has the thigh segment (its origin the hip joint centre);
    /// else the thigh's. A human knee is not a pure hinge: on the dataset-2
    /// recordings the thighs stand abducted (mean 1.6 deg right, 3.7 deg
    /// left) while the ankles come in under the hips (0.09 m apart, hip
    /// joints 0.129 m), so the thigh angle on a robot leg whose knee only
    /// flexes put the marionette's feet 0.24-0.31 m (right step) and
    /// 0.37-0.49 m (left step) apart on dataset-2 walk 1, against the
    /// robot's own 0.226 m hip spacing. The line keeps the person's step
    /// width relative to the hips (with [`PatternParams::lateral_from_stride`]
    /// 0.21/0.22 m there; dataset-1, whose person puts one foot almost
    /// before the other, 0.11 m).
    LegLine,
}

/// Where the footprints' yaws come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FootYaw {
    /// The person's foot heading at the strike (ankle to ball of the foot
    /// over the ground): the person's own toe angles.
    Heading,
    /// \[P\] III-B, "the walking turning angle can be extracted from human
    /// toe data": the robot's first two footprints are parallel along the
    /// person's pelvis heading (averaged over the first double support),
    /// and each later footprint of a foot turns by as much as the person's
    /// foot turned since that foot's previous footprint. The recorded foot
    /// headings are far from the walking direction: right foot 40-44 deg to
    /// the right of it on the dataset-1/2 recordings, left 3-23 deg; with
    /// them the robot's feet pointed 8-23 deg apart on the straight BVH
    /// walks (5-13 deg now), and aligned on them the robot walked 16-19 deg
    /// crabwise on every straight walk (the C3D walk too; 5-17 deg with
    /// these yaws, within 1 deg since [`Abduction::LegLine`] and
    /// [`PatternParams::lateral_from_stride`]). Whole recordings, kinematic
    /// plant: balanced 99.8/92.9/93.8/89.6/87.0/96.5 % (99.5/86.4/90.2/
    /// 78.5/73.2/94.7 with the headings), knee mu 0.284/0.471/0.296/0.310/
    /// 0.413/0.301 (0.305/0.548/0.534/0.415/0.451/0.313). A foot's turn
    /// made while the walk-in stands is lost: on the right turn one foot
    /// ends 34 deg short of the pelvis (the two feet's mean 18 deg).
    Turning,
}

/// The joint angles the marionette ([`footprints`]) is driven with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MarionetteAngles {
    /// The adapted angles (\[P\] eq. 1: position limits, knee ≥ `q_s`,
    /// velocity saturation): the footprints are those of the motion the
    /// robot's joints can follow, so a swing faster than the robot's
    /// velocity limits gives a shorter step (\[P\] V: "due to the relative
    /// low joint velocity limit of the robot, the mapped step length can
    /// currently achieve 20 cm").
    Adapted,
    /// The mapped human angles clamped into the adaptation's position
    /// limits, without the tracking system's velocity saturation: the
    /// footprints are the human's scaled to the robot's size (the default:
    /// the robot walks on the human's footprints in task space, and the
    /// QP, not the marionette, keeps its joints within their velocity
    /// limits).
    Limited,
}

impl PatternParams {
    /// 1 kHz, every part at its defaults, marionette every 10 ms.
    pub const DEFAULT: PatternParams = PatternParams {
        dt: 0.001,
        adapt: AdaptParams::DEFAULT,
        stance: StanceParams::DEFAULT,
        zmp: ZmpParams::DEFAULT,
        preview: PreviewParams::DEFAULT,
        marionette_period: 0.01,
        marionette: MarionetteAngles::Limited,
        step_limit: StepLimit::NONE,
        walk_in: 0.0,
        stance_width: 0.0,
        foot_yaw: FootYaw::Heading,
        abduction: Abduction::Thigh,
        lateral_from_stride: false,
        closing_swing: 0.4,
        closing_landing: 0.4,
        min_double_support: 0.0,
    };
}

impl Default for PatternParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// A field of a human sample the pattern reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputField {
    /// [`HumanSample::time`].
    Time,
    /// A leg angle: side and index ([`crate::human::dof_index`]).
    LegAngle {
        /// Side.
        side: Side,
        /// DoF index.
        dof: usize,
    },
    /// The pelvis orientation.
    PelvisOrientation,
    /// The pelvis position.
    PelvisPosition,
    /// An ankle position.
    FootPosition(Side),
    /// An ankle velocity.
    FootVelocity(Side),
    /// A ball-of-foot position.
    ToePosition(Side),
    /// A ball-of-foot velocity.
    ToeVelocity(Side),
}

/// Why a human sample was rejected (the last good one is held).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum InputError {
    /// A value is NaN or infinite.
    NonFinite {
        /// Which.
        field: InputField,
        /// The value.
        value: f64,
    },
    /// The pelvis quaternion has (near) zero norm.
    DegenerateOrientation {
        /// Its norm.
        norm: f64,
    },
    /// The sample is older than the last one accepted.
    TimeWentBack {
        /// The sample's time.
        time: f64,
        /// The last accepted time.
        last: f64,
    },
    /// A new sample after [`Pattern::finish`] (the walk has ended).
    AfterFinish {
        /// The sample's time.
        time: f64,
    },
}

/// What happened to this tick's human sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum InputStatus {
    /// A new sample was accepted.
    New,
    /// The same sample as before (no new sample this tick).
    Held,
    /// The sample was rejected; the last good one is held.
    Rejected(InputError),
}

/// Why the pattern cannot go on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PatternError {
    /// [`Pattern::init`] has not run (or failed).
    NotInitialised,
    /// A parameter is out of range.
    BadParameter {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// The adaptation could not be set up.
    Adapt(adapt::AdaptError),
    /// The preview gains could not be computed.
    Preview(preview::PreviewError),
    /// The stance estimator failed.
    Stance(stance::StanceError),
    /// The marionette's kinematics failed.
    Kinematics(KinematicsError),
    /// More stance phases within the delay than the timeline holds.
    TimelineFull {
        /// Its capacity.
        capacity: usize,
    },
    /// The robot description lacks a leg sole frame.
    NoSoleFrame {
        /// Frame index asked for.
        frame: usize,
    },
}

impl core::fmt::Display for PatternError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            PatternError::NotInitialised => write!(f, "pattern not initialised"),
            PatternError::BadParameter { name, value } => {
                write!(f, "pattern parameter {name} = {value} is out of range")
            }
            PatternError::Adapt(e) => write!(f, "adaptation: {e:?}"),
            PatternError::Preview(e) => write!(f, "preview control: {e:?}"),
            PatternError::Stance(e) => write!(f, "stance estimation: {e:?}"),
            PatternError::Kinematics(e) => write!(f, "marionette: {e}"),
            PatternError::TimelineFull { capacity } => {
                write!(f, "more than {capacity} stance phases within the delay")
            }
            PatternError::NoSoleFrame { frame } => write!(f, "no sole frame {frame}"),
        }
    }
}

impl core::error::Error for PatternError {}

/// The walking pattern at the delayed time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PatternOutput<const NQ: usize> {
    /// Delayed time `t_d` (s, source clock).
    pub time: f64,
    /// Adapted joint angles at `t_d` (rad, controller order).
    pub q: [f64; NQ],
    /// Adapted joint velocities at `t_d` (rad/s).
    pub qd: [f64; NQ],
    /// Stance state at `t_d`.
    pub stance: Stance,
    /// When the current phase began (s).
    pub phase_start: f64,
    /// `t_d − phase_start` (s).
    pub time_in_phase: f64,
    /// When the current phase ends, if known (it is unless the phase lasts
    /// longer than the preview).
    pub phase_end: Option<f64>,
    /// The phase's duration: known (`phase_end − phase_start`), else the
    /// last completed phase of the same kind (single/double), else 0.5 s
    /// for a single and 0.1 s for a double support.
    pub phase_duration: f64,
    /// Where each foot is or last stood, right then left.
    pub feet: [Option<Footprint>; 2],
    /// The next footprint to be placed after `t_d`, if known.
    pub next_footprint: Option<Footprint>,
    /// In single support with known end: the swing foot's via points.
    pub swing: Option<Swing>,
    /// Reference ZMP at `t_d` (world x, y).
    pub zmp_ref: [f64; 2],
    /// ZMP of the cart-table model at `t_d`.
    pub zmp: [f64; 2],
    /// COM position (x, y) from preview control.
    pub com: [f64; 2],
    /// COM velocity.
    pub com_velocity: [f64; 2],
    /// COM acceleration.
    pub com_acceleration: [f64; 2],
    /// COM height of the cart-table model (m).
    pub com_height: f64,
    /// What happened to this tick's input sample.
    pub input: InputStatus,
    /// Whether `time` lies past the person's last sample after
    /// [`Pattern::finish`]: `q`, `q̇` then hold the person's last pose,
    /// which is no motion to imitate.
    pub human_ended: bool,
}

/// The parts of a human sample the pattern uses.
#[derive(Clone, Copy, Debug, PartialEq)]
struct InputSample {
    time: f64,
    legs: [[f64; 6]; 2],
    pelvis_q: [f64; 4],
    pelvis_p: [f64; 3],
    feet: [[f64; 3]; 2],
    toes: [[f64; 3]; 2],
}

fn check_finite(field: InputField, v: &[f64]) -> Result<(), InputError> {
    match v.iter().find(|x| !x.is_finite()) {
        Some(&value) => Err(InputError::NonFinite { field, value }),
        None => Ok(()),
    }
}

fn validate(s: &HumanSample, abduction: Abduction) -> Result<InputSample, InputError> {
    check_finite(InputField::Time, &[s.time])?;
    for side in Side::BOTH {
        let i = side.index();
        for (dof, &v) in s.legs[i].iter().enumerate() {
            if !v.is_finite() {
                return Err(InputError::NonFinite {
                    field: InputField::LegAngle { side, dof },
                    value: v,
                });
            }
        }
        check_finite(InputField::FootPosition(side), &s.feet[i].position)?;
        check_finite(InputField::FootVelocity(side), &s.feet[i].velocity)?;
        check_finite(InputField::ToePosition(side), &s.toes[i].position)?;
        check_finite(InputField::ToeVelocity(side), &s.toes[i].velocity)?;
    }
    let pelvis = s.segment(Segment::Pelvis);
    check_finite(InputField::PelvisOrientation, &pelvis.orientation)?;
    check_finite(InputField::PelvisPosition, &pelvis.position)?;
    let q = pelvis.orientation;
    let norm = libm::sqrt(q.iter().map(|v| v * v).sum::<f64>());
    if norm < 0.5 {
        return Err(InputError::DegenerateOrientation { norm });
    }
    let pelvis_q = q.map(|v| v / norm);
    let mut legs = s.legs;
    if abduction == Abduction::LegLine {
        let r = rot::quat_to_mat(pelvis_q);
        for side in Side::BOTH {
            let thigh = Segment::upper_leg(side);
            let hip = s.segment(thigh).position;
            if !s.has_segment(thigh) || hip.iter().any(|v| !v.is_finite()) {
                continue;
            }
            if let Some(a) =
                crate::human::leg_line_abduction(side, &r, hip, s.feet[side.index()].position)
            {
                legs[side.index()][dof_index(HumanDof::HipAbduction)] = a;
            }
        }
    }
    Ok(InputSample {
        time: s.time,
        legs,
        pelvis_q,
        pelvis_p: pelvis.position,
        feet: [s.feet[0].position, s.feet[1].position],
        toes: [s.toes[0].position, s.toes[1].position],
    })
}

fn lerp3(a: [f64; 3], b: [f64; 3], u: f64) -> [f64; 3] {
    [
        a[0] + u * (b[0] - a[0]),
        a[1] + u * (b[1] - a[1]),
        a[2] + u * (b[2] - a[2]),
    ]
}

fn interpolate(a: &InputSample, b: &InputSample, u: f64) -> InputSample {
    let mut s = *a;
    s.time = a.time + u * (b.time - a.time);
    for k in 0..2 {
        for d in 0..6 {
            s.legs[k][d] = a.legs[k][d] + u * (b.legs[k][d] - a.legs[k][d]);
        }
        s.feet[k] = lerp3(a.feet[k], b.feet[k], u);
        s.toes[k] = lerp3(a.toes[k], b.toes[k], u);
    }
    s.pelvis_p = lerp3(a.pelvis_p, b.pelvis_p, u);
    let d: f64 = (0..4).map(|k| a.pelvis_q[k] * b.pelvis_q[k]).sum();
    let sb = if d < 0.0 { -1.0 } else { 1.0 };
    let q = [0, 1, 2, 3].map(|k| a.pelvis_q[k] + u * (sb * b.pelvis_q[k] - a.pelvis_q[k]));
    let n = libm::sqrt(q.iter().map(|v| v * v).sum::<f64>());
    s.pelvis_q = if n > 1e-9 {
        q.map(|v| v / n)
    } else {
        a.pelvis_q
    };
    s
}

/// The walking pattern generator (see the [module docs](self)).
#[derive(Clone)]
pub struct Pattern<const NQ: usize, const NV: usize> {
    model: Option<&'static Model<NQ>>,
    robot: Option<&'static RobotInfo<NQ>>,
    params: PatternParams,
    soles: [SoleRect; 2],
    sole_frames: [usize; 2],
    adapter: Adapter<NQ>,
    stance: Option<StanceEstimator>,
    gains: PreviewGains,
    cart: Option<CartTable>,
    // Input and front clock.
    prev_in: Option<InputSample>,
    new_in: Option<InputSample>,
    tau: f64,
    // Marionette.
    data: Option<Data<NQ, NV>>,
    history: History,
    next_history: f64,
    // Stance changes waiting for the marionette to reach them.
    pending: Ring<StanceChange, 16>,
    phases: Timeline,
    phase_count: u64,
    // Whether the walk-in has left out a change of the person's.
    walked_in: bool,
    // Per foot, the person's foot heading when that foot's current
    // footprint was placed ([`FootYaw::Turning`]; unknown for a foot in
    // the air at the first sample until it strikes).
    toe_ref: [Option<f64>; 2],
    // Delay line.
    slot_tau: Ring<f64, SLOTS>,
    slot_zmp: Ring<[f64; 2], SLOTS>,
    slot_q: Ring<[f64; NQ], SLOTS>,
    recompute_from: Option<f64>,
    last_q_out: Option<[f64; NQ]>,
    last_adapt: AdaptReport,
    last_input: InputStatus,
    delayed_time: Option<f64>,
    // Whether the person's motion has ended (see [`Pattern::finish`]).
    finished: bool,
    // When the standing phase that ends the walk begins (the closing
    // step's strike, or a change to the double support going on).
    standing_at: Option<f64>,
}

const NO_SOLE: SoleRect = SoleRect {
    x_min: 0.0,
    x_max: 0.0,
    y_min: 0.0,
    y_max: 0.0,
};

impl<const NQ: usize, const NV: usize> Pattern<NQ, NV> {
    /// A pattern that is not set up; [`Pattern::init`] must run before
    /// [`Pattern::step`].
    pub const EMPTY: Self = Pattern {
        model: None,
        robot: None,
        params: PatternParams::DEFAULT,
        soles: [NO_SOLE; 2],
        sole_frames: [0; 2],
        adapter: Adapter::EMPTY,
        stance: None,
        gains: PreviewGains::ZERO,
        cart: None,
        prev_in: None,
        new_in: None,
        tau: 0.0,
        data: None,
        history: Ring::new(MarionetteSample::ZERO),
        next_history: 0.0,
        pending: Ring::new(EMPTY_CHANGE),
        phases: Ring::new(EMPTY_PHASE),
        phase_count: 0,
        walked_in: false,
        toe_ref: [None; 2],
        slot_tau: Ring::new(0.0),
        slot_zmp: Ring::new([0.0; 2]),
        slot_q: Ring::new([0.0; NQ]),
        recompute_from: None,
        last_q_out: None,
        last_adapt: AdaptReport {
            rejected: 0,
            first_rejected: None,
            saturated: 0,
        },
        last_input: InputStatus::Held,
        delayed_time: None,
        finished: false,
        standing_at: None,
    };

    /// Sets the pattern up in place for the robot `model`/`robot` (clears
    /// any previous state; computes the preview gains, bounded).
    pub fn init(
        &mut self,
        model: &'static Model<NQ>,
        robot: &'static RobotInfo<NQ>,
        params: &PatternParams,
    ) -> Result<(), PatternError> {
        self.model = None;
        if !(params.dt.is_finite() && params.dt > 0.0) {
            return Err(PatternError::BadParameter {
                name: "dt",
                value: params.dt,
            });
        }
        if !(params.marionette_period.is_finite() && params.marionette_period >= params.dt) {
            return Err(PatternError::BadParameter {
                name: "marionette_period",
                value: params.marionette_period,
            });
        }
        crate::param::nonnegative(&[
            ("walk_in", params.walk_in),
            ("closing_swing", params.closing_swing),
            ("closing_landing", params.closing_landing),
            ("stance_width", params.stance_width),
            ("min_double_support", params.min_double_support),
        ])
        .map_err(|(name, value)| PatternError::BadParameter { name, value })?;
        params
            .zmp
            .check()
            .map_err(|(name, value)| PatternError::BadParameter { name, value })?;
        params
            .step_limit
            .check()
            .map_err(|(name, value)| PatternError::BadParameter { name, value })?;
        self.adapter
            .init(model, robot, &params.adapt, params.dt)
            .map_err(PatternError::Adapt)?;
        self.stance = Some(StanceEstimator::new(&params.stance).map_err(PatternError::Stance)?);
        self.gains
            .compute(&params.preview, params.dt)
            .map_err(PatternError::Preview)?;
        for leg in &robot.legs {
            if model.frames.get(leg.sole_frame).is_none() {
                return Err(PatternError::NoSoleFrame {
                    frame: leg.sole_frame,
                });
            }
            let i = leg.side.index();
            self.soles[i] = leg.sole;
            self.sole_frames[i] = leg.sole_frame;
        }
        self.params = *params;
        self.data = Some(Data::new(model));
        self.cart = None;
        self.prev_in = None;
        self.new_in = None;
        self.tau = 0.0;
        self.history.clear();
        self.next_history = f64::NEG_INFINITY;
        self.pending.clear();
        self.phases.clear();
        self.phase_count = 0;
        self.walked_in = false;
        self.toe_ref = [None; 2];
        self.slot_tau.clear();
        self.slot_zmp.clear();
        self.slot_q.clear();
        self.recompute_from = None;
        self.last_q_out = None;
        self.last_adapt = AdaptReport::default();
        self.last_input = InputStatus::Held;
        self.delayed_time = None;
        self.finished = false;
        self.standing_at = None;
        self.model = Some(model);
        self.robot = Some(robot);
        Ok(())
    }

    /// [`Pattern::EMPTY`] then [`Pattern::init`], by value (large: prefer
    /// `init` on storage you own when the stack is small).
    pub fn new(
        model: &'static Model<NQ>,
        robot: &'static RobotInfo<NQ>,
        params: &PatternParams,
    ) -> Result<Self, PatternError> {
        let mut p = Self::EMPTY;
        p.init(model, robot, params)?;
        Ok(p)
    }

    /// The parameters in use.
    pub fn params(&self) -> &PatternParams {
        &self.params
    }

    /// The effective joint bounds of the adaptation.
    pub fn joint_bounds(&self) -> &[adapt::JointBounds; NQ] {
        self.adapter.bounds()
    }

    /// The preview gains.
    pub fn gains(&self) -> &PreviewGains {
        &self.gains
    }

    /// The adaptation's report of the last tick.
    pub fn last_adapt_report(&self) -> &AdaptReport {
        &self.last_adapt
    }

    /// What happened to the input sample of the last tick (also while the
    /// delay line fills and [`Pattern::step`] returns `None`).
    pub fn last_input(&self) -> InputStatus {
        self.last_input
    }

    /// The front time `τ` (s).
    pub fn front_time(&self) -> f64 {
        self.tau
    }

    /// The adapted joint angles at the front (zeros before the first good
    /// sample).
    pub fn front_q(&self) -> &[f64; NQ] {
        self.adapter.q()
    }

    /// The stance phases kept (oldest first; each ends where the next
    /// begins): the last [`zmp::PHASES`] at most; when room is needed the
    /// oldest is dropped, never one of the two before the delayed time's.
    pub fn phases(&self) -> impl DoubleEndedIterator<Item = &Phase> + '_ {
        self.phases.iter()
    }

    /// The phases that begin after the delayed time: the stance changes and
    /// footprints known ahead of the output.
    pub fn upcoming(&self) -> impl Iterator<Item = &Phase> + '_ {
        let t = self.delayed_time.unwrap_or(f64::NEG_INFINITY);
        self.phases.iter().filter(move |p| p.t_start > t)
    }

    /// The reference ZMP at `t` from what is known now (None before the
    /// stance is known).
    pub fn zmp_reference(&self, t: f64) -> Option<[f64; 2]> {
        self.reference().at(t)
    }

    fn reference(&self) -> ZmpReference<'_> {
        ZmpReference {
            phases: &self.phases,
            soles: self.soles,
            params: self.params.zmp,
        }
    }

    /// One control period: takes the newest human sample (the same sample
    /// again when none is new) and returns the pattern at the delayed time,
    /// or `None` while the delay line fills (the first `N` ticks) or the
    /// stance is not yet known.
    pub fn step(
        &mut self,
        sample: &HumanSample,
    ) -> Result<Option<PatternOutput<NQ>>, PatternError> {
        let (Some(model), Some(_robot)) = (self.model, self.robot) else {
            return Err(PatternError::NotInitialised);
        };
        let dt = self.params.dt;
        // 1. Input.
        let status = match self.new_in {
            Some(n) if sample.time == n.time => InputStatus::Held,
            _ if self.finished => {
                InputStatus::Rejected(InputError::AfterFinish { time: sample.time })
            }
            _ => match validate(sample, self.params.abduction) {
                Err(e) => InputStatus::Rejected(e),
                Ok(inp) => match self.new_in {
                    Some(n) if inp.time < n.time => {
                        InputStatus::Rejected(InputError::TimeWentBack {
                            time: inp.time,
                            last: n.time,
                        })
                    }
                    _ => {
                        self.accept(inp, sample)?;
                        InputStatus::New
                    }
                },
            },
        };
        self.last_input = status;
        let (Some(prev), Some(new)) = (self.prev_in, self.new_in) else {
            return Ok(None);
        };
        // 2. Front clock and upsampling.
        self.tau = if self.finished {
            // the person stands frozen at the newest sample
            self.tau + dt
        } else {
            (self.tau + dt).min(new.time)
        };
        let u = if new.time > prev.time {
            ((self.tau - prev.time) / (new.time - prev.time)).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let front = interpolate(&prev, &new, u);
        // 3. Adaptation.
        self.last_adapt = self.adapter.step_human(&front.legs);
        let q = *self.adapter.q();
        // 4. Marionette.
        if self.tau >= self.next_history || self.history.is_empty() {
            let qm = match self.params.marionette {
                MarionetteAngles::Adapted => q,
                MarionetteAngles::Limited => {
                    let mut m = self.adapter.map_human(&front.legs);
                    for (v, b) in m.iter_mut().zip(self.adapter.bounds()) {
                        *v = v.clamp(b.lower, b.upper);
                    }
                    m
                }
            };
            self.marionette(model, &front, &qm)?;
            self.next_history = self.tau + self.params.marionette_period - 0.5 * dt;
        }
        // 5. Stance changes the marionette has reached.
        self.apply_pending()?;
        // 6. Delay line.
        let zref = self.reference().at(self.tau).unwrap_or([f64::NAN; 2]);
        if self.slot_tau.is_full() {
            // Cannot happen (popped below), but never overwrite silently.
            self.pop_slot();
        }
        let _ = self.slot_tau.push(self.tau);
        let _ = self.slot_zmp.push(zref);
        let _ = self.slot_q.push(q);
        self.recompute();
        // 7. Preview control on the oldest slot.
        if !self.slot_tau.is_full() {
            return Ok(None);
        }
        let out = self.output(status);
        self.pop_slot();
        Ok(out)
    }

    /// The person's motion has ended (the end of a recording): the walk
    /// ends standing on both feet. From now on the front clock runs on
    /// past the newest sample, which is held (the person stands frozen),
    /// so the delayed output goes on through the rest of the walk. A step
    /// in progress ends with a *closing step*: the airborne foot lands
    /// beside the support foot (parallel to it,
    /// [`PatternParams::stance_width`] apart, or the person's lateral
    /// offset with width 0) [`PatternParams::closing_landing`] after the
    /// newest sample, or [`PatternParams::closing_swing`] after its
    /// lift-off if that is later. That double support (or a new phase of the double support
    /// going on, from the newest sample) is the walk's *standing* phase:
    /// its reference ZMP shifts to the middle between both feet and stays
    /// there, so the COM comes to rest between them. Stance
    /// changes the estimator has not settled yet are dropped. Later
    /// samples with a new time are rejected ([`InputError::AfterFinish`]).
    /// Calling it again does nothing.
    pub fn finish(&mut self) -> Result<(), PatternError> {
        if self.finished {
            return Ok(());
        }
        self.finished = true;
        let (Some(stance), Some(new)) = (self.stance.as_ref(), self.new_in) else {
            return Ok(());
        };
        let Some(state) = stance.state() else {
            return Ok(());
        };
        // the phase going on: its change, pending or applied
        let current = match self.pending.last() {
            Some(c) => Some(c.time),
            None => self.phases.last().map(|p| p.t_start),
        };
        // the marionette's newest sample (a stance change applies once the
        // marionette has reached it)
        let newest = self
            .history
            .last()
            .map_or(new.time, |h| h.time.min(new.time));
        let change = match state.swing() {
            // the closing step
            Some(swing) => StanceChange {
                state: match swing {
                    Side::Left => Stance::Dsl,
                    Side::Right => Stance::Dsr,
                },
                time: current.map_or(newest, |t| {
                    (newest + self.params.closing_landing).max(t + self.params.closing_swing)
                }),
                strike: Some(swing),
                initial: false,
            },
            // standing on in the double support going on
            None => StanceChange {
                state,
                time: current.map_or(newest, |t| newest.max(t + self.params.dt)),
                strike: None,
                initial: false,
            },
        };
        self.standing_at = Some(change.time);
        self.pending
            .push(change)
            .map_err(|_| PatternError::TimelineFull {
                capacity: self.pending.capacity(),
            })
    }

    /// Whether [`Pattern::finish`] has been called since the last
    /// [`Pattern::init`].
    pub fn finished(&self) -> bool {
        self.finished
    }

    fn pop_slot(&mut self) {
        if let Some(q) = self.slot_q.pop_front() {
            self.last_q_out = Some(q);
        }
        self.slot_tau.pop_front();
        self.slot_zmp.pop_front();
    }

    fn accept(&mut self, inp: InputSample, sample: &HumanSample) -> Result<(), PatternError> {
        match self.new_in {
            None => {
                self.prev_in = Some(inp);
                self.tau = inp.time - self.params.dt;
            }
            Some(n) => {
                self.prev_in = Some(n);
                self.tau = self.tau.max(n.time - self.params.dt);
            }
        }
        self.new_in = Some(inp);
        let pending = &mut self.pending;
        let mut overflow = false;
        if let Some(st) = self.stance.as_mut() {
            st.push(sample, |c| {
                if pending.push(c).is_err() {
                    overflow = true;
                }
            })
            .map_err(PatternError::Stance)?;
        }
        if overflow {
            return Err(PatternError::TimelineFull {
                capacity: self.pending.capacity(),
            });
        }
        Ok(())
    }

    fn marionette(
        &mut self,
        model: &'static Model<NQ>,
        front: &InputSample,
        q: &[f64; NQ],
    ) -> Result<(), PatternError> {
        let Some(data) = self.data.as_mut() else {
            return Err(PatternError::NotInitialised);
        };
        let r = rot::quat_to_mat(front.pelvis_q);
        let m = nalgebra::Matrix3::new(
            r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
        );
        let base = Pose::from_parts(
            Translation3::new(0.0, 0.0, 0.0),
            Rotation3::from_matrix_unchecked(m),
        );
        let qv = SVector::<f64, NQ>::from_column_slice(q);
        kinematics::forward_kinematics(model, data, &base, &qv)
            .map_err(PatternError::Kinematics)?;
        let mut s = MarionetteSample {
            time: self.tau,
            sole: [[0.0; 3]; 2],
            heading: [[1.0, 0.0]; 2],
            pelvis: [front.pelvis_p[0], front.pelvis_p[1]],
            pelvis_heading: [1.0, 0.0],
        };
        // The pelvis forward axis over the ground (also the fallback
        // heading of a foot).
        let pf = [r[0][0], r[1][0]];
        let pn = libm::sqrt(pf[0] * pf[0] + pf[1] * pf[1]);
        let pf = [pf[0] / pn.max(1e-12), pf[1] / pn.max(1e-12)];
        if pn > 1e-6 {
            s.pelvis_heading = pf;
        }
        for side in Side::BOTH {
            let i = side.index();
            let p = kinematics::frame_placement(model, data, self.sole_frames[i])
                .map_err(PatternError::Kinematics)?;
            let t = p.translation.vector;
            s.sole[i] = [t[0], t[1], t[2]];
            let d = [
                front.toes[i][0] - front.feet[i][0],
                front.toes[i][1] - front.feet[i][1],
            ];
            let n = libm::sqrt(d[0] * d[0] + d[1] * d[1]);
            s.heading[i] = if n > 1e-6 { [d[0] / n, d[1] / n] } else { pf };
        }
        self.history.push_overwrite(s);
        Ok(())
    }

    fn apply_pending(&mut self) -> Result<(), PatternError> {
        let Some(reached) = self.history.last().map(|h| h.time) else {
            return Ok(());
        };
        while let Some(c) = self.pending.get(0).copied() {
            if c.time > reached {
                break;
            }
            self.pending.pop_front();
            self.apply_change(&c)?;
        }
        Ok(())
    }

    fn apply_change(&mut self, c: &StanceChange) -> Result<(), PatternError> {
        if !c.initial && c.state.swing().is_some() {
            self.lengthen_double_support(c.time);
        }
        let h = &self.history;
        let last = self.phases.last().copied();
        let mut feet = last.map_or([None; 2], |p| p.feet);
        let mut prev_swing: Option<Swing> = None;
        let first = c.initial || last.is_none();
        // the foot in the air at the first sample, if any
        let airborne = c.state.swing();
        let mut c = *c;
        if first {
            if self.params.walk_in > 0.0 {
                c.state = match c.state {
                    Stance::Rs => Stance::Dsr,
                    Stance::Ls => Stance::Dsl,
                    s => s,
                };
            }
        } else if self.params.walk_in > 0.0
            // the initial phase began at the first change
            && last.is_some_and(|p| {
                p.initial && (c.state.is_double() || c.time < p.t_start + self.params.walk_in)
            })
        {
            // within the walk-in: the robot keeps standing
            if let Some(f) = c.strike
                && let Some(m) = footprints::marionette_at(h, c.time)
            {
                let r = &mut self.toe_ref[f.index()];
                *r = Some(footprints::continued(m.heading_angle(f), *r));
            }
            self.walked_in = true;
            return Ok(());
        }
        if self.walked_in
            && let Some(i) = self.phases.len().checked_sub(1)
            && let Some(ph) = self.phases.get_mut(i)
            && ph.initial
            && let [Some(r), Some(l)] = ph.feet
        {
            // the person's steps of the walk-in were not taken: the robot
            // stands as it started, feet side by side
            ph.feet = walk_in_stance(&self.params, h, r, l, ph.t_start, c.time).map(Some);
            feet = ph.feet;
            self.walked_in = false;
            self.recompute_from = Some(f64::NEG_INFINITY);
        }
        let c = &c;
        let standing = !c.initial && self.standing_at == Some(c.time);
        if first {
            for side in Side::BOTH {
                if zmp::supports(c.state, side) {
                    feet[side.index()] = footprints::initial_footprint(h, side, c.time);
                }
            }
            // a foot in the air mid-swing points anywhere (on dataset-1,
            // 125 deg off the walk, which turned the robot's walk by 57
            // deg): the walk-in stands it parallel to the one on the ground
            if let Some(a) = airborne
                && let Some(g) = feet[a.other().index()]
                && let Some(f) = feet[a.index()].as_mut()
            {
                f.yaw = g.yaw;
            }
            for side in Side::BOTH {
                self.toe_ref[side.index()] = feet[side.index()]
                    .filter(|_| airborne != Some(side))
                    .map(|f| f.yaw);
            }
            if self.params.walk_in > 0.0
                && self.params.stance_width > 0.0
                && let [Some(r), Some(l)] = feet
            {
                feet = walk_in_stance(&self.params, h, r, l, c.time, c.time).map(Some);
            }
        } else if let Some(f) = c.strike {
            let s_side = f.other();
            let prev_f = feet[f.index()];
            let fp = match feet[s_side.index()] {
                Some(support) => {
                    // The single support of the other foot that ends here,
                    // in which `f` swung.
                    let swung = last.filter(|ph| ph.state.swing() == Some(f));
                    let mut fp = if standing {
                        Some(closing_footprint(
                            &self.params,
                            &self.soles,
                            &support,
                            prev_f,
                            f,
                            c.time,
                        ))
                    } else {
                        footprints::next_footprint(
                            h,
                            f,
                            c.time,
                            &support,
                            prev_f.as_ref(),
                            swung.map(|ph| c.time - ph.t_start),
                            &self.params.step_limit,
                            self.params.lateral_from_stride,
                        )
                    };
                    if let Some(fp) = fp.as_mut()
                        && !standing
                    {
                        // the person's heading, continuous with the last
                        let r = &mut self.toe_ref[f.index()];
                        let mut psi = footprints::continued(fp.yaw, *r);
                        let turning = self.params.foot_yaw == FootYaw::Turning;
                        if turning && let Some(p) = prev_f {
                            fp.yaw = p.yaw + r.map_or(0.0, |r0| psi - r0);
                        }
                        // within the robot's turn of its support foot; the
                        // turn not taken is the foot's next step's
                        let wanted = fp.yaw;
                        fp.yaw = self.params.step_limit.turn(wanted, support.yaw);
                        if turning {
                            psi -= wanted - fp.yaw;
                        }
                        *r = Some(psi);
                    }
                    if let (Some(fp), Some(ph)) = (fp, swung) {
                        prev_swing = footprints::swing(h, &support, prev_f, fp, ph.t_start);
                    }
                    fp
                }
                None => footprints::initial_footprint(h, f, c.time),
            };
            feet[f.index()] = fp.or(prev_f);
        }
        if let Some(s) = prev_swing
            && let Some(n) = self.phases.len().checked_sub(1)
            && let Some(ph) = self.phases.get_mut(n)
        {
            ph.swing = Some(s);
        }
        // Drop phases no longer needed (more than two behind the output).
        if self.phases.is_full() {
            let td = self.delayed_time.unwrap_or(f64::NEG_INFINITY);
            let old_enough = self.phases.get(2).is_some_and(|p| p.t_start <= td);
            if old_enough {
                self.phases.pop_front();
            } else {
                return Err(PatternError::TimelineFull {
                    capacity: self.phases.capacity(),
                });
            }
        }
        let affected = self
            .phases
            .len()
            .checked_sub(1)
            .and_then(|i| self.reference().affected_from(i));
        let phase = Phase {
            id: self.phase_count,
            state: c.state,
            t_start: c.time,
            feet,
            strike: c.strike,
            swing: None,
            initial: c.initial,
            standing,
        };
        if self.phases.push(phase).is_err() {
            return Err(PatternError::TimelineFull {
                capacity: self.phases.capacity(),
            });
        }
        self.phase_count += 1;
        let from = if self.phases.len() == 1 {
            f64::NEG_INFINITY
        } else {
            affected.unwrap_or(c.time).min(c.time)
        };
        self.recompute_from = Some(self.recompute_from.map_or(from, |r| r.min(from)));
        Ok(())
    }

    /// Moves the start of the double support that ends at `foot_off` (the
    /// last phase) earlier, to at least `min_double_support` before it
    /// (see [`PatternParams::min_double_support`]).
    fn lengthen_double_support(&mut self, foot_off: f64) {
        let d = self.params.min_double_support;
        let n = self.phases.len();
        if d <= 0.0 || n < 2 {
            return;
        }
        let Some(before) = self.phases.get(n - 2).map(|p| p.t_start) else {
            return;
        };
        let output = self.delayed_time.unwrap_or(f64::NEG_INFINITY);
        let Some(ds) = self.phases.get_mut(n - 1) else {
            return;
        };
        if !ds.state.is_double() || ds.initial || ds.standing {
            return;
        }
        let start = (foot_off - d).max(before + 0.9 * (ds.t_start - before));
        if start < ds.t_start && start > output {
            ds.t_start = start;
            self.recompute_from = Some(self.recompute_from.map_or(start, |r| r.min(start)));
        }
    }

    fn recompute(&mut self) {
        let Some(from) = self.recompute_from.take() else {
            return;
        };
        let reference = ZmpReference {
            phases: &self.phases,
            soles: self.soles,
            params: self.params.zmp,
        };
        for i in (0..self.slot_tau.len()).rev() {
            let Some(&t) = self.slot_tau.get(i) else {
                break;
            };
            if t < from {
                break;
            }
            if let Some(z) = self.slot_zmp.get_mut(i) {
                *z = reference.at(t).unwrap_or([f64::NAN; 2]);
            }
        }
    }

    fn output(&mut self, input: InputStatus) -> Option<PatternOutput<NQ>> {
        let t = *self.slot_tau.get(0)?;
        let zref = *self.slot_zmp.get(0)?;
        let q = *self.slot_q.get(0)?;
        if !(zref[0].is_finite() && zref[1].is_finite()) {
            return None;
        }
        self.delayed_time = Some(t);
        if self.cart.is_none() {
            // a robot that walks in starts standing: at rest above the
            // walk-in's reference; else the person's walk is joined moving
            let mut c = if self.params.walk_in > 0.0 {
                CartTable::at_rest(zref)
            } else {
                CartTable::on_reference_line(self.slot_zmp.slices_from(0), self.params.dt)
                    .unwrap_or(CartTable::at_rest(zref))
            };
            c.settle_integral(&self.gains, self.slot_zmp.slices_from(1));
            self.cart = Some(c);
        }
        let g = &self.gains;
        let cart = self.cart.get_or_insert_with(|| CartTable::at_rest(zref));
        let state = cart.state(g);
        let future = self.slot_zmp.slices_from(1);
        cart.step(g, zref, future);
        let dt = self.params.dt;
        let bounds = self.adapter.bounds();
        let mut qd = [0.0; NQ];
        if let Some(prev) = self.last_q_out {
            for (j, v) in qd.iter_mut().enumerate() {
                let (Some(a), Some(b), Some(bd)) = (q.get(j), prev.get(j), bounds.get(j)) else {
                    continue;
                };
                *v = ((a - b) / dt).clamp(-bd.velocity, bd.velocity);
            }
        }
        let reference = self.reference();
        let i = reference.phase_index(t)?;
        let ph = *self.phases.get(i)?;
        let next = self.phases.get(i + 1).copied();
        let phase_end = next.map(|n| n.t_start);
        let phase_duration = match phase_end {
            Some(e) => e - ph.t_start,
            None => {
                let same_kind = (0..i).rev().find_map(|k| {
                    let a = self.phases.get(k)?;
                    let b = self.phases.get(k + 1)?;
                    (a.state.is_double() == ph.state.is_double()).then_some(b.t_start - a.t_start)
                });
                same_kind.unwrap_or(if ph.state.is_double() { 0.1 } else { 0.5 })
            }
        };
        let next_footprint = (i + 1..self.phases.len()).find_map(|k| {
            let p = self.phases.get(k)?;
            let f = p.strike?;
            p.feet[f.index()]
        });
        Some(PatternOutput {
            time: t,
            q,
            qd,
            stance: ph.state,
            phase_start: ph.t_start,
            time_in_phase: t - ph.t_start,
            phase_end,
            phase_duration,
            feet: ph.feet,
            next_footprint,
            swing: ph.swing,
            zmp_ref: zref,
            zmp: state.zmp,
            com: state.com,
            com_velocity: state.com_velocity,
            com_acceleration: state.com_acceleration,
            com_height: self.params.preview.com_height,
            input,
            human_ended: self.finished && self.new_in.is_some_and(|n| t > n.time),
        })
    }
}

const EMPTY_CHANGE: StanceChange = StanceChange {
    state: Stance::Dsr,
    time: 0.0,
    strike: None,
    initial: false,
};

const EMPTY_PHASE: Phase = Phase {
    id: 0,
    state: Stance::Dsr,
    t_start: 0.0,
    feet: [None; 2],
    strike: None,
    swing: None,
    initial: false,
    standing: false,
};

/// The pattern for the robot selected at build time.
pub type RobotPattern = Pattern<{ crate::robot::NQ }, { crate::robot::NV }>;

/// The footprint of the closing step (see [`Pattern::finish`]): foot `f`
/// beside `support`, parallel to it, `params.stance_width` apart centre to
/// centre (with width 0, at the lateral offset its last footprint `prev`
/// had from the support; without one, a foot in the air since the first
/// sample, the soles' half widths together and 5 cm between them).
fn closing_footprint(
    params: &PatternParams,
    soles: &[SoleRect; 2],
    support: &Footprint,
    prev: Option<Footprint>,
    f: Side,
    time: f64,
) -> Footprint {
    // leftward across the support foot
    let n = [-libm::sin(support.yaw), libm::cos(support.yaw)];
    let toward = match f {
        Side::Left => 1.0,
        Side::Right => -1.0,
    };
    let width = if params.stance_width > 0.0 {
        params.stance_width
    } else {
        let apart = || soles.iter().map(|r| (r.y_max - r.y_min) / 2.0).sum::<f64>() + 0.05;
        prev.map_or_else(apart, |p| {
            let d = [
                p.position[0] - support.position[0],
                p.position[1] - support.position[1],
            ];
            (n[0] * d[0] + n[1] * d[1]).abs()
        })
    };
    Footprint {
        side: f,
        position: [
            support.position[0] + toward * width * n[0],
            support.position[1] + toward * width * n[1],
        ],
        yaw: support.yaw,
        time,
    }
}

/// The walk-in's feet `r`, `l` side by side ([`footprints::side_by_side`],
/// `params.stance_width` apart) along one heading: with
/// [`FootYaw::Turning`] the person's pelvis heading averaged over
/// `[t0, t1]`, else the mean of the two feet's yaws.
fn walk_in_stance(
    params: &PatternParams,
    h: &footprints::History,
    r: Footprint,
    l: Footprint,
    t0: f64,
    t1: f64,
) -> [Footprint; 2] {
    let feet = (r.yaw + footprints::unwrap_near(l.yaw, r.yaw)) / 2.0;
    let heading = match params.foot_yaw {
        FootYaw::Heading => feet,
        FootYaw::Turning => footprints::mean_pelvis_heading(h, t0, t1)
            .map_or(feet, |p| footprints::unwrap_near(p, feet)),
    };
    footprints::side_by_side(r, l, params.stance_width, heading)
}
