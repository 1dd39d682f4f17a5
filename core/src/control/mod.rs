//! The walking-imitation controller (\[P\] IV): balance (eq. 15), the
//! state-dependent foot control with its activation buffer (eq. 14) and the
//! cascaded QP (eq. 4–13), tied together in [`Tracker::step`].
//!
//! The tick, once the walking pattern ([`PatternFrame`], 1.6 s behind the
//! human) is known:
//! 1. kinematics at the reference state (the integrated command);
//! 2. per foot, the phase (contact, swing, landing) and its targets, the
//!    activation `h` of its x/z equality;
//! 3. the measured COM (encoders, base placed by the support foot) and ZMP
//!    (foot sensors), and the balance command `u` (\[P\] eq. 15);
//! 4. the QP (\[P\] eq. 4), or during a switch of `h` first the QP with the
//!    static constraints and then the blended one (\[P\] eq. 14);
//! 5. integration of `v` into the commanded joint positions and the
//!    reference base placement.
//!
//! When a QP does not end optimal the tick holds a safe command: the joint
//! velocities of the previous tick reduced toward zero within
//! [`TrackerParams::fallback_deceleration`], integrated within the
//! position limits, and the failure is reported.
pub mod balance;
pub mod controller;
pub mod foot;
pub mod hip;
pub mod imitation;
pub mod pose;
pub mod stabilizer;

use crate::kinematics::{
    Data, KinematicsError, Pose, centroidal_map, com_jacobian, forward_kinematics, frame_jacobian,
    frame_placement,
};
use crate::model::Side;
use crate::qp::{Settings, Status, Workspace};
use crate::robot::{MODEL, NQ, NV, ROBOT};
use balance::{Balance, BalanceGains, FootWrench, SupportPolygon, zmp_from_wrenches};
use foot::{Activation, MonotoneCubic, cosine_blend, ramped_blend, swing_bump};
use imitation::{
    Dynamic, FootJacobians, FootTarget, ME, MI, Mode, Qp, QpParams, Rows, SoleKinematics,
    TaskReference, assemble, needs_cascade, rotation_vector,
};
use nalgebra::{Matrix3, Rotation3, SMatrix, SVector, Translation3, Vector3};

/// Support state of the walking pattern, per \[P\] Fig. 4.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Support {
    /// Both feet on the ground.
    Double,
    /// Only this foot on the ground.
    Single(Side),
}

impl Support {
    /// Whether `side`'s foot is on the ground.
    pub fn in_contact(self, side: Side) -> bool {
        match self {
            Support::Double => true,
            Support::Single(s) => s == side,
        }
    }
}

/// A footprint: where a sole is placed (world), its heading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Footprint {
    /// Sole centre x, y (m).
    pub position: [f64; 2],
    /// Heading (rad).
    pub yaw: f64,
}

/// The walking pattern at the (delayed) time of this tick: what the
/// controller needs from \[P\] III.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PatternFrame {
    /// Support state.
    pub support: Support,
    /// Time since the support state began (s).
    pub phase_elapsed: f64,
    /// Duration of the current support state (s; known because the
    /// pattern runs behind the human).
    pub phase_duration: f64,
    /// Per foot: the footprint it stands on, or in single support the
    /// swing foot's *target* footprint.
    pub footprints: [Footprint; 2],
    /// Per foot: the marionette foot trajectory (sole origin position and
    /// velocity, world) — the swing reference.
    pub swing: [[[f64; 3]; 2]; 2],
    /// Reference ZMP (x, y).
    pub zmp: [f64; 2],
    /// Reference COM position, velocity, acceleration (x, y).
    pub com: [[f64; 2]; 3],
    /// Adapted human knee angle and velocity per side (robot joint
    /// coordinates), the knee-tracking reference.
    pub knee: [[f64; 2]; 2],
    /// In double support: the new support foot (the one that just struck).
    pub new_support: Option<Side>,
    /// Whether the end of the current phase is known (it is unless the
    /// phase lasts longer than the preview, e.g. standing).
    pub phase_end_known: bool,
}

/// Phase of one foot's state-dependent control (\[P\] IV-E).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FootPhase {
    /// On the ground, held at its footprint (x/z targets on).
    Contact,
    /// First half of single support: x/z targets off, the knee leads.
    Swing,
    /// Second half: landing trajectory to the footprint, x/z targets on.
    Landing,
}

/// What the imitation's swing foot follows in the swing phase, through its
/// x/z cost (`w₃`, below the knee's `w₂`: the knee still leads) and its
/// y row (see [`TrackerParams::imitation_swing`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SwingPath {
    /// The person's foot path, scaled to the robot's step (the swing via
    /// points of [`crate::pattern::footprints`]).
    Human,
    /// A rest-to-rest path from where the foot stood to its footprint,
    /// the conventional controller's ([`TrackerParams::planned_swing_ramp`],
    /// [`TrackerParams::planned_swing_height`]).
    Planned,
}

/// One foot's controller state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootState {
    /// Phase.
    pub phase: FootPhase,
    /// Activation `h` of the x/z equality.
    pub activation: Activation,
    /// Hold target in contact: position (z = ground) and yaw.
    pub hold: [f64; 4],
    /// Heading at lift-off (for the yaw blend of the swing).
    pub liftoff_yaw: f64,
    /// Time into the single support (s) at which the conventional
    /// controller's foot lifted: 0, or later when it waited for the weight
    /// to leave it ([`TrackerParams::lift_off_wait`]). Its yaw blend and
    /// planned path run from here to the phase's end, so that they start
    /// from rest where the foot lifts (its QP, all equalities without
    /// acceleration bounds, would follow their jump). The imitation's
    /// stay on the phase's clock: its acceleration bounds take up the
    /// jump, and run from the lift-off instead its turns' ZMP went up to
    /// 0.9 m outside on the kinematic plant (the yaw then turns faster).
    pub lifted_at: f64,
    /// Landing trajectories in the target footprint's axes (x, y, z).
    pub landing: [MonotoneCubic; 3],
    /// Time since the landing phase began (s).
    pub landing_elapsed: f64,
    /// Contact start placement (for the slip metric).
    pub contact_start: [f64; 3],
    /// Released early in this double support (see
    /// [`TrackerParams::double_support_release`]).
    pub released: bool,
}

/// Parameters of the tracker (the QP's are in [`QpParams`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackerParams {
    /// QP parameters.
    pub qp: QpParams,
    /// Balance gains (\[P\] eq. 15).
    pub balance: BalanceGains,
    /// Duration of an activation switch of `h` (s, default 0.08; shortened
    /// to half of the half-phase it starts in when that is shorter).
    pub switch_duration: f64,
    /// Deceleration of the safe fallback command (rad/s², default 10).
    pub fallback_deceleration: f64,
    /// Pendulum height for the balance stability check (m).
    pub com_height: f64,
    /// QP solver settings (default [`Settings::DEFAULT`] with
    /// [`TRACKER_MAX_ITER`] iterations per solve).
    pub solver: Settings,
    /// Weight of an equality row turned into a cost when the hard QP is
    /// infeasible (default 1e4).
    pub relaxation_weight: f64,
    /// How far (m) the reference-state COM may be from the pattern's for
    /// the COM x/y rows to become a cost (default 0.01; 0: never). Without
    /// the guard the COM, once yielding, drifted 3–14 cm from the pattern
    /// in MuJoCo and the robot fell on the built-in walk (11.7 s) and on
    /// dataset 1 (7.3 s); with 1 cm both walk to the end, and the built-in
    /// walk's sensor ZMP leaves the polygon on 62 ticks instead of 936.
    pub com_yield: f64,
    /// Weight of the COM x/y rows when they become a cost: the first
    /// thing an imitation QP infeasible within its acceleration bounds
    /// gives up (default 1e5; the balance feedback then pulls the COM back).
    /// Measured without [`TrackerParams::com_yield`] (share of steady
    /// ticks balanced on the recordings, turn right the most sensitive):
    /// 1e4: 98.0 % but knee μ up to 0.39 and the COM height range to
    /// 14 cm; 1e5: 95.0 %; 1e6: 87.9 %; 1e8: 82–95 %, dataset-1 down to
    /// 82 % (a COM that cannot yield lets the ladder climb to the ZMP rows).
    pub com_relaxation_weight: f64,
    /// Weight (default 3e5) of the equalities of a foot off the ground
    /// (swinging or landing: its y and orientation, and its x/z while
    /// they are on) when an infeasible imitation QP gives them up (the
    /// fallback ladder's third rung: after the COM x/y and COM-height
    /// rows, before the ZMP rows and the acceleration bounds). In the 180°
    /// turn the swing leg's ankle roll reaches its limit (0.34 rad) while
    /// the foot is to stay flat: the QP lifted its ZMP rows, then dropped
    /// the acceleration bounds, and the joints jumped 3 rad/s in one tick
    /// (the live run's shaper clamped them on 229 ticks and its balance
    /// fell to 87 %). Weights 1e4 and 1e6 (instead of 3e5) let one or two
    /// MuJoCo walks fall; 1e5 one at 10.3 s. A landing foot gives them up
    /// too: it ends a little under its trajectory after the activation
    /// switch (up to 3 mm on the C3D walk, closed by the position feedback
    /// only to about 0.1 mm), meets the ground a few ticks early still
    /// descending at 3-5 cm/s, and the floor row stops it within the tick.
    /// Kept hard, that QP was feasible only with the ZMP rows lifted, and
    /// the kinematic plant's multibody ZMP went 1.3-7.1 m out of the sole
    /// for a tick (7 steady ticks of the seven walks, the largest QP
    /// iterations of a tick 46-76; now none beyond 6 cm, at most 93
    /// iterations). Planning the landing again once the switch is over
    /// removed most of those ticks too, but moved the physical robot's
    /// touchdowns: MuJoCo's sensor ZMP left the sole on 594-641 steady
    /// ticks instead of 523-588 (`K_c` ±0.2 %).
    pub swing_relaxation_weight: f64,
    /// How long after a strike the trailing foot stays on the ground (s,
    /// default 0.1). The human keeps the trailing foot on its toes through
    /// double support while the heel rises; a flat robot foot cannot, and
    /// holding it flat bends both knees (\[P\] V-A). So once the reference
    /// ZMP has moved onto the new support foot (the pattern's ZMP shift,
    /// 0.1 s) the trailing foot starts its swing phase: its x/z targets
    /// switch off and its knee follows the human's. `f64::INFINITY` keeps
    /// the human's full double support. Only double supports of walking
    /// (at most [`WALKING_DOUBLE_SUPPORT_MAX`]) are cut short; standing
    /// keeps both feet down.
    pub double_support_release: f64,
    /// The trailing foot is released only once the measured ZMP is this
    /// far inside the new support sole (m, default 0.01): its weight has
    /// moved over, and lifting it leaves the robot balanced.
    pub release_zmp_margin: f64,
    /// How long a foot the pattern lifts may stay on the ground into the
    /// single support while the measured ZMP has not reached the new
    /// support sole ([`TrackerParams::lift_off_margin`] inside it; s,
    /// default 0.05; 0: never; the conventional controller's on a
    /// physical robot: 0,
    /// [`crate::control::controller::PHYSICAL_CONVENTIONAL_LIFT_OFF_WAIT`]). A
    /// position-controlled robot transfers its weight later than its
    /// pattern: lifting a foot that still carries the robot tips it over
    /// the other (on MuJoCo, dataset-2 walk 2 fell so at 8.6 s). The
    /// swing then starts late and the landing keeps its time. The
    /// imitation's wait was chosen on
    /// MuJoCo over 98 walks (the 14 with `K_c` scaled by 0.99 to 1.01):
    /// without the wait 91 stood, with 0.04 or 0.05 s 96. Waiting for the
    /// ZMP 1 cm inside the sole instead (the release's margin), 0.035 s
    /// stood 98 but on the kinematic plant one foot of dataset-2 walk 1
    /// then lifted every step just before the ZMP arrived (95.5 % of the
    /// ticks balanced, 99.2 % without the wait, 99.8 % now).
    pub lift_off_wait: f64,
    /// How far inside the new support sole (m) the measured ZMP must be
    /// for a foot the pattern lifts to stop waiting
    /// ([`TrackerParams::lift_off_wait`]; default 0, the conventional
    /// controller's
    /// [`crate::control::controller::CONVENTIONAL_LIFT_OFF_MARGIN`]).
    pub lift_off_margin: f64,
    /// Whether a foot that touches down is held where the encoders say it
    /// is, relative to the support foot (default true), rather than where
    /// the reference state put it. A position-controlled leg lags its
    /// command, and a foot that lands short stays where friction stops it;
    /// holding the reference placement would make the legs fight the
    /// floor through the closed chain.
    pub touchdown_from_encoders: bool,
    /// Whether the rows of a foot in contact hold its sole still over the
    /// whole tick (default true), with the Jacobian and drift of
    /// [`imitation::FootJacobians`], rather than at the tick's start only.
    /// The kinematic plant hangs the robot from the support sole fixed over
    /// the tick, and its ZMP follows the second difference of that motion.
    /// Rows at the tick's start miss the sole's displacement by
    /// `½ Δt ∂J/∂q (v, v)`, which changes with every jump of the command:
    /// where the command's ZMP jumped 3 cm onto the ZMP rows (the COM x/y
    /// rows hard again after yielding, the joints 0.1 rad/s off the
    /// previous tick's), the base velocity the plant found differed from
    /// the command's by 4·10⁻⁵ m/s more than the tick before, and its ZMP
    /// went 8.5 mm beyond the command's, then 5.7 mm back. Over the seven
    /// walks the steady ticks with the ZMP under 1 cm inside went from 12
    /// to none (the left turn's 3.1 m tick among them), the largest stance
    /// slip from 0.15 mm to under 0.01 mm; on MuJoCo the steady ticks with
    /// the sensor ZMP outside the support polygon from 588 to 572 (the
    /// true centre of pressure's from 266 to 255). Only feet in contact:
    /// rowing a swinging foot over the tick as well left 10 such ticks,
    /// one 6.5 m out (the right turn). After a previous command beyond a
    /// joint's velocity limit (changed after the QP, [`Tracker::commanded`])
    /// the rows stay at the tick's start: linearised about it, they would
    /// be far off. The median tick costs the same (16.9 µs against 17.2 µs
    /// with the rows at the start, `benches/benches/controller.rs`: the
    /// 0.8 µs of kinematics a tick ahead are made up in the QPs).
    pub contact_over_tick: bool,
    /// How long the knee-tracking reference takes to blend from the
    /// robot's knees at the start of walking to the human's (s, default
    /// 0.4; a cosine blend of angle and velocity). The robot stands with
    /// its own knee bend and the person with theirs (on TORO 0.48 rad
    /// against about 0.14 rad): taken over in one tick, the knee feedback
    /// ran both knees at their velocity limit from standing still.
    pub knee_lead_in: f64,
    /// Time (s, default 0.4) over which the robot's COM at the first tick
    /// hands over to the pattern's: the offset between them (TORO stands
    /// with its COM 1.7 mm beside the soles' midpoint the pattern starts
    /// from) is added to the COM and ZMP references and blended out along
    /// a cosine. Taken at once, the COM velocity task asked for the whole
    /// offset's feedback in the first tick; the ZMP rows then had the legs
    /// make angular momentum against it, and the commanded ZMP went to the
    /// support polygon's corner with 0.37 rad/s knee jumps.
    pub com_lead_in: f64,
    /// How far ahead of the pattern (s, default 0) the tracker takes the
    /// COM reference: `c_d + τ ċ_d` and `ċ_d + τ c̈_d`, the pattern's COM
    /// that much later, its ZMP reference as it is. The kinematic plant
    /// moves as it is commanded, and there an advance only costs knee
    /// tracking (0.02 s: knee μ 0.2139 → 0.2279 on dataset-2 walk 1,
    /// 0.1649 → 0.1696 on the built-in walk). A position-controlled robot
    /// follows later; the physical backends set [`PHYSICAL_COM_ADVANCE`]
    /// ([`crate::control::controller::ControllerParams::on_physical_robot`]).
    pub com_advance: f64,
    /// Least height (m, default 0.01) of an imitation swing foot over
    /// the ground at mid single support: the floor row keeps the sole
    /// above `c sin²(π s)` (`s` the share of the single support gone; in
    /// the landing phase never above the landing trajectory). The knee
    /// leads the swing, and on some steps the human's knee alone carried
    /// the sole across at a few micrometres: on a real floor a scuff, and
    /// a foot that lands already flat on the ground while still moving
    /// forward. Human minimum toe clearance is 1–2 cm. (In the swing phase
    /// only with [`SwingPath::Human`]: the planned path rises
    /// [`TrackerParams::planned_swing_height`] itself.)
    pub swing_clearance: f64,
    /// What the imitation's swing foot follows in the swing phase (default
    /// [`SwingPath::Planned`]; its x/z task is off there, \[P\] IV-E, and
    /// the knee leads). With the person's foot path the cost pulled the
    /// foot along a path made for a human step 2-3 times as long as the
    /// robot's, against the knee; the landing phase then had to bring it
    /// back. Measured against [`SwingPath::Human`] on the built-in walk
    /// and the six recordings (imitation): kinematic knee μ 0.166 / 0.282
    /// / 0.298 / 0.283 / 0.278 / 0.324 / 0.316 → 0.165 / 0.254 / 0.214 /
    /// 0.223 / 0.262 / 0.284 / 0.269 rad, balanced share 99.27-99.97 →
    /// 99.50-100.00 %, COM height range 3.8-8.5 → 3.6-7.0 cm; MuJoCo,
    /// knee μ 0.193-0.371 → 0.191-0.307 rad; both controllers with `K_c`
    /// scaled by 0.99 to 1.01 (182 runs): 0 falls either way, sensor-ZMP-
    /// outside ticks 150 881 → 112 527; the recordings joined at 0.2-1.2 s
    /// (108 runs): 7 falls → 0 (the left turn joined before 0.7 s had
    /// fallen at every start, dataset-2 walk 1 at 0.7 and 0.8 s); the live
    /// MuJoCo runs (`walkmimic run` over loopback) of all six recordings
    /// walk to the end (the left turn fell before).
    pub imitation_swing: SwingPath,
    /// Peak height (m, default 0.04) of the planned swing (the
    /// conventional controller's, and the imitation's with
    /// [`SwingPath::Planned`]): [`swing_bump`] over the single
    /// support, with zero vertical speed and acceleration at lift-off.
    pub planned_swing_height: f64,
    /// Share of the single support (in `(0, 0.5]`, default 0.1) over which
    /// the planned swing foot speeds up towards its footprint, and
    /// again slows down ([`ramped_blend`]). The
    /// conventional walker's swing is a rest-to-rest trajectory from the
    /// foot's stance to its footprint, as ZMP walking plans it, not the
    /// person's foot path: taken over from the person's path (which
    /// already moves at toe-off) the swing knee reached its velocity limit
    /// within 40 ms of lift-off, the equalities were relaxed on 900-2 900
    /// ticks a walk, and the commanded ZMP left the polygon on 18-23 % of
    /// the steady ticks (MuJoCo: six of seven walks fell). A minimum-jerk
    /// profile (peak speed 1.875 times the mean) still met the hip's
    /// velocity limit mid-swing; with a 0.1 ramp (peak 1.11 times the
    /// mean) the steady ticks are 92-98 % balanced and every walk reaches
    /// its end in MuJoCo (ramps 0.2-0.4: 87-96 %, and falls). Since then
    /// the conventional baseline on the kinematic plant takes 0.3 with its
    /// ZMP reference 4 cm back (`controller::CONVENTIONAL_SWING_RAMP`,
    /// `controller::CONVENTIONAL_ZMP_BACK`).
    pub planned_swing_ramp: f64,
    /// The foot stabiliser (acts only on measured foot wrenches).
    pub stabilizer: stabilizer::StabilizerParams,
    /// The hip strategy of a standing robot shoved beyond what its ankles
    /// take (acts only on a measured ZMP; see [`hip`]).
    pub hip: hip::HipParams,
}

/// Iteration cap of each QP solve of the tracker (default of
/// [`TrackerParams::solver`]). A solve the tracker keeps never needed more
/// than 26 iterations on any walk here (built-in and recordings, both
/// controllers); one that runs on is an infeasible QP about to be lifted
/// or relaxed. With the library's 500 a tick that lifted twice ran 1 000
/// iterations and 2.4 ms, over the 1 ms period; with 50 the same ticks
/// take at most about 100 iterations and 0.35 ms, and every walk's
/// metrics are unchanged.
pub const TRACKER_MAX_ITER: u32 = 50;

/// [`TrackerParams::com_advance`] of the imitation on a physical robot
/// (s). On MuJoCo the imitation's commanded COM ran about 18 ms behind
/// the pattern's (the balance feedback holding it back against foot
/// sensors and encoders that lag the command; 4-7 ms on the kinematic
/// plant), the robot arrived on its stance foot with too little sideways
/// speed, and that foot rolled onto its inner edge in single support.
/// Measured on MuJoCo (the 14 walks; the imitation's ticks with the
/// sensor ZMP, and with the true centre of pressure, outside the
/// support polygon; falls): 0: 4 176, 4 179; 0.01 s: 2 796, 1 741;
/// 0.02 s: 1 768, 814; 0.025 s: 1 068, 776, but the knee μ of dataset-2
/// walk 1 28 % above the kinematic plant's; 0.03 s: 1 530, 904, the
/// built-in walk's knee μ 49 % above; 0.04 s: 4 001, 1 930, one fall and
/// the `K_c` runs fell; 0.05 s: 7 714, 3 936, two falls. Advancing the
/// ZMP reference as well (`p_d + τ ṗ_d`) gave 3 584, 2 659. The
/// conventional controller takes none: with 0.005 s two of its seven walks
/// fell, with 0.01 s three, with 0.02 s dataset-2 walk 1. Along the feet's
/// lateral axis alone (0.03 s) the imitation gave 2 721, 1 240, with 0.02 s
/// forward 1 270, 717 but the built-in walk's knee μ 49 % above.
pub const PHYSICAL_COM_ADVANCE: f64 = 0.02;

/// How many times heavier than the other relaxed rows a landing foot's
/// height row weighs when the conventional controller gives up its swing
/// foot (its equalities conflict with a joint limit). On the left turn the
/// swing hip's yaw is at its velocity limit late in single support (the
/// person turns that foot 1.16 rad in 0.46 s); relaxed alike, the foot's
/// height lagged, it was still 0.6 mm up when the double support began,
/// and the kinematic plant's ZMP jumped by up to 2.4 m when the support
/// passed to it while it was still coming down. With 100 it lands on
/// time: the walk's worst steady margin is −8.6 mm (97.37 % of the steady
/// ticks 1 cm inside instead of 97.14 %; the straight walks stay at
/// 100 %; 10⁴ the same; MuJoCo's seven conventional walks 30 ticks with
/// the sensor ZMP outside instead of 31).
pub const LANDING_HEIGHT_RELAXATION: f64 = 100.0;

/// The default of [`TrackerParams::planned_swing_ramp`]: the planned
/// swing speeds up over a tenth of the single support.
pub const PLANNED_SWING_RAMP: f64 = 0.1;

/// The imitation's foot stabiliser on a physical robot
/// ([`crate::control::controller::ControllerParams::on_physical_robot`]):
/// the defaults but on, with a softer walking ankle (`D_θ` 200 N m s/rad
/// instead of 300) and a slower filter on the measured COM velocity
/// (0.03 s instead of 0.02 s). With the COM advance the imitation's
/// remaining outside ticks are its stance foot rolling onto the inner edge
/// in single support; the softer ankle lets that foot yield sooner.
/// Measured on MuJoCo (the imitation's seven walks: steady ticks with the
/// sensor ZMP, and with the true centre of pressure, outside the support
/// polygon; the standing `D_θ` held at 3 000). `D_θ` with the 0.02 s
/// filter: 300: 1 768, 814; 250: 1 244, 551; 200: 1 006, 620; 175: 914,
/// 584 but the built-in walk's knee μ 25.2 % above the kinematic plant's;
/// 150: 943, 561, the built-in walk 35 % above; 100 and 70: two falls
/// each. At 200, the filter: 0.01 s: 1 894; 0.03 s: 854, 498; 0.04 s:
/// 1 019; 0.05 s: 788 but two walks' knee μ more than 25 % above. Further
/// at 0.03 s: `T_θ` 0.35 s 806, 0.4 s 879; `cop_margin` 0.01 m 802,
/// 0.015 m 828: within what changing any setting moves the count, so the
/// defaults stay. Left at their defaults after a sweep with the 0.02 s
/// filter: `T_θ` (0.25 s: 1 172; 1 s: 2 193, a fall), `cop_margin`
/// (0.03 m: 1 223), `dcm_gain` (0.5: 1 705), `D_z` (3 000: 1 649, a
/// fall; 8 000: 1 196), `tilt_max` (0.08: unchanged, never reached).
/// All with the kinematic plant's ZMP feedback; with the physical one
/// (`controller::PHYSICAL_IMITATION_K_P`) these settings give 621, 401.
pub const PHYSICAL_IMITATION_STABILIZER: stabilizer::StabilizerParams =
    stabilizer::StabilizerParams {
        enabled: true,
        torque_damping: 200.0,
        velocity_filter: 0.03,
        ..stabilizer::StabilizerParams::DEFAULT
    };

/// The conventional baseline's foot stabiliser on a physical robot: the
/// defaults but on, with a quicker leak of the ankle tilt (`T_θ` 0.25 s
/// instead of 0.5 s) and the COM velocity filter of the imitation
/// (0.03 s). With `T_θ` 0.5 s the built-in walk's stance sole stayed on
/// its edge for 297 steady ticks. Measured on MuJoCo (the conventional's
/// seven walks, sensor ZMP outside; the filter 0.02 s unless said): `T_θ`
/// 0.5 s: 322; 0.35 s: 321; 0.3 s: 30; 0.25 s: 28; 0.2 s: 29; 0.15 s: 34;
/// 1 s: 930, 0.25 s with the filter at 0.03 s: 20, at 0.05 s: 18. With
/// the ZMP reference 4 cm back (`controller::CONVENTIONAL_ZMP_BACK`) the
/// final settings give 30 (true centre of pressure 16). Its `D_θ` stays
/// at 300 (200: 559 with `T_θ` 0.5 s and the standing `D_θ`
/// ten times it, 305 with 0.25 s).
pub const PHYSICAL_CONVENTIONAL_STABILIZER: stabilizer::StabilizerParams =
    stabilizer::StabilizerParams {
        enabled: true,
        torque_leak: 0.25,
        velocity_filter: 0.03,
        ..stabilizer::StabilizerParams::DEFAULT
    };

/// The most QP solves one tick runs: the two QPs of a switch climb one
/// fallback ladder between them (its seven rungs: the COM x/y rows as a
/// cost, the COM-height row, an airborne foot's equalities as a cost, the
/// ZMP margin, the ZMP rows, the acceleration bounds widened and dropped;
/// and both first solves), then the
/// relaxed equalities take at most three more (the conventional QP's
/// swing foot, the feet in contact kept, everything). With
/// [`TRACKER_MAX_ITER`] a tick's worst case is their product of
/// iterations (550); the most measured on any walk here is 156 (the right
/// turn on the kinematic plant; 93 before
/// [`QpParams::w_zmp_change`](imitation::QpParams::w_zmp_change)).
pub const TRACKER_MAX_SOLVES: u32 = LADDER.len() as u32 + 2 + 3;

/// The longest double support treated as a step's (s): longer ones are
/// standing, and both feet stay on the ground.
pub const WALKING_DOUBLE_SUPPORT_MAX: f64 = 0.6;

/// Below this speed of the reference COM (m/s), with both feet in contact,
/// the robot stands: it leans into a steady external force and its foot
/// stabiliser stiffens.
pub const STANDING_COM_SPEED: f64 = 0.02;

impl TrackerParams {
    /// Defaults for a pendulum of `com_height`.
    pub fn new(com_height: f64) -> Self {
        TrackerParams {
            qp: QpParams::default(),
            balance: BalanceGains::default(),
            switch_duration: 0.08,
            fallback_deceleration: 10.0,
            com_height,
            solver: Settings {
                max_iter: TRACKER_MAX_ITER,
                ..Settings::DEFAULT
            },
            relaxation_weight: 1e4,
            com_relaxation_weight: 1e5,
            swing_relaxation_weight: 3e5,
            com_yield: 0.01,
            double_support_release: 0.1,
            release_zmp_margin: 0.01,
            lift_off_wait: 0.05,
            lift_off_margin: 0.0,
            touchdown_from_encoders: true,
            contact_over_tick: true,
            knee_lead_in: 0.4,
            com_lead_in: 0.4,
            com_advance: 0.0,
            swing_clearance: 0.01,
            imitation_swing: SwingPath::Planned,
            planned_swing_height: 0.04,
            planned_swing_ramp: PLANNED_SWING_RAMP,
            stabilizer: stabilizer::StabilizerParams::DEFAULT,
            hip: hip::HipParams::DEFAULT,
        }
    }
}

/// Why a tracker could not be built or a tick was refused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ControlError {
    /// A QP parameter is out of range.
    Qp(imitation::QpParamError),
    /// The balance gains violate the stability condition.
    Balance(balance::BalanceError),
    /// The solver settings are invalid.
    Solver(crate::qp::SettingsError),
    /// Another parameter out of range.
    Parameter {
        /// Its name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// The measured joint positions are not finite (joint index, value).
    MeasuredJoint {
        /// Joint index.
        joint: usize,
        /// Value.
        value: f64,
    },
    /// The pattern frame contains a non-finite number.
    PatternNotFinite,
    /// Kinematics failed.
    Kinematics(KinematicsError),
}

impl core::fmt::Display for ControlError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ControlError::Qp(e) => write!(f, "{e}"),
            ControlError::Balance(e) => write!(f, "{e}"),
            ControlError::Solver(e) => write!(f, "QP solver settings: {e}"),
            ControlError::Parameter { name, value } => {
                write!(f, "controller parameter {name} = {value} is out of range")
            }
            ControlError::MeasuredJoint { joint, value } => {
                write!(
                    f,
                    "measured position of joint {joint} is not finite: {value}"
                )
            }
            ControlError::PatternNotFinite => write!(f, "the walking pattern is not finite"),
            ControlError::Kinematics(e) => write!(f, "{e}"),
        }
    }
}

impl From<KinematicsError> for ControlError {
    fn from(e: KinematicsError) -> Self {
        ControlError::Kinematics(e)
    }
}

/// What the robot measured this tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement {
    /// Joint positions (encoders), controller order.
    pub q: [f64; NQ],
    /// The ZMP source.
    pub zmp: ZmpSource,
}

/// Where the measured ZMP comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ZmpSource {
    /// Foot force/torque sensors, reduced to the sole origins, each in its
    /// sole's own axes (as a sensor in the foot measures; the tracker turns
    /// them into its world with its own estimate of the soles).
    Wrenches([FootWrench; 2]),
    /// A ZMP computed elsewhere (e.g. the kinematic plant's multibody ZMP).
    Point([f64; 2]),
    /// None this tick (balance then uses the reference ZMP: `e_p = 0`).
    None,
}

/// Per-tick diagnostics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickReport {
    /// Status of the QP whose solution was used (the blended one in a
    /// cascade).
    pub status: Status,
    /// Iterations of both QPs together.
    pub iterations: u32,
    /// Whether the cascade ran (two QPs).
    pub cascaded: bool,
    /// Whether the safe fallback command was used.
    pub fallback: bool,
    /// Whether the equalities had to be relaxed into weighted costs (the
    /// hard QP was infeasible).
    pub relaxed: bool,
    /// Whether the COM-height acceleration row was lifted to make the QP
    /// feasible.
    pub com_height_released: bool,
    /// Whether the ZMP rows were lifted to make the QP feasible (after the
    /// COM-height row, before any equality).
    pub zmp_released: bool,
    /// How far (m) the ZMP rows' edges were moved outward to make the QP
    /// feasible: 0 when they held, their margin when it was spent (the
    /// commanded ZMP may then reach the polygon's edge).
    pub zmp_widening: f64,
    /// Whether the COM x/y rows became a cost to make the QP feasible
    /// within the acceleration bounds.
    pub com_relaxed: bool,
    /// Whether the equalities of a foot off the ground (swinging or
    /// landing) became a cost to make the QP feasible (before the ZMP rows
    /// and the acceleration bounds).
    pub swing_foot_relaxed: bool,
    /// The factor the joint acceleration bounds were widened by to make
    /// the QP feasible (1: they held; `∞`: dropped; see
    /// [`QpParams::acceleration_max`](imitation::QpParams::acceleration_max)).
    pub acceleration_scale: f64,
    /// Activation `h` per foot.
    pub h: [f64; 2],
    /// Phase per foot.
    pub phases: [FootPhase; 2],
    /// Measured ZMP used by the balance controller (or the reference).
    pub zmp_measured: [f64; 2],
    /// The multibody ZMP of the command (the formula of the ZMP rows, for
    /// the velocities chosen; NaN without a ground reaction).
    pub zmp_command: [f64; 2],
    /// The support polygon of the feet in contact at `soles` (what the ZMP
    /// rows bound, and what the ZMP is judged against).
    pub support: SupportPolygon,
    /// Measured COM (x, y, z).
    pub com_measured: [f64; 3],
    /// Reference-state COM (x, y, z).
    pub com: [f64; 3],
    /// Balance command `u`.
    pub u: [f64; 2],
    /// Reference-state sole positions (world) per foot.
    pub soles: [[f64; 3]; 2],
    /// Reference-state sole yaw per foot.
    pub sole_yaw: [f64; 2],
    /// Body orientation error (rad) against upright at the body yaw.
    pub body_error: f64,
    /// Body roll, pitch, yaw (rad).
    pub body_rpy: [f64; 3],
}

/// The QP-based whole-body tracker of \[P\] IV (or the conventional
/// baseline): references in, joint commands out. All storage is inside.
pub struct Tracker {
    mode: Mode,
    params: TrackerParams,
    /// Reference (commanded) state.
    q: [f64; NQ],
    base: Pose,
    v_prev: [f64; NV],
    /// Centroidal momentum of the previous command (`A_G v_prev`).
    momentum_prev: [f64; 6],
    /// Its rate over the previous tick (`QpParams::w_zmp_change`).
    momentum_rate_prev: [f64; 6],
    /// The previous tick's measured ZMP (controller world).
    zmp_prev: Option<[f64; 2]>,
    /// The hip strategy's body-tilt reference.
    hip: hip::HipStrategy,
    /// The foot stabiliser's state.
    stabilizer: stabilizer::Stabilizer,
    /// The pendulum's `ω = √(g / z_c)` at the tracker's COM height.
    omega: f64,
    com_z_velocity_prev: f64,
    /// The knees at the first tick (the start of the knee lead-in).
    knee_start: [f64; 2],
    /// The robot's COM less the pattern's at the first tick (x, y).
    com_offset: Option<[f64; 2]>,
    /// Time since the first tick (s).
    elapsed: f64,
    data: Data<NQ, NV>,
    /// Both soles of `data`, once per tick.
    soles: SoleKinematics,
    /// The Jacobians the foot rows use this tick.
    foot_jacobians: FootJacobians,
    /// Kinematics a tick ahead on the previous command
    /// ([`TrackerParams::contact_over_tick`]).
    ahead: Data<NQ, NV>,
    measured: Data<NQ, NV>,
    feet: [FootState; 2],
    qp: Qp,
    ws_static: Workspace<NV, ME, MI>,
    ws_blend: Workspace<NV, ME, MI>,
    v_static: [f64; NV],
    balance: Balance,
}

/// The swing reference taken over from where the foot stood: `hold`
/// blended into the marionette trajectory `swing` (position, velocity)
/// along a cosine over `duration`, `elapsed` after lift-off. The human's
/// foot is already moving at toe-off, and the mapped trajectory starts
/// some millimetres from the robot's footprint: switched to in one tick,
/// the conventional controller's swing equality made the joint
/// velocities jump (up to 4.3 rad/s on the recordings, 1.1 rad/s on the
/// built-in walk; 0.5–2.4 and 0.15 with the blend). The imitation swing
/// takes its y row over the same way: following the mapped swing's y from
/// the first tick jumped the joint velocities by 1.6 rad/s at the first
/// lift-off of the built-in walk (0.05 with the blend).
fn take_over(hold: [f64; 3], swing: [[f64; 3]; 2], elapsed: f64, duration: f64) -> [[f64; 3]; 2] {
    let (b, db) = cosine_blend(elapsed / duration);
    let [sp, sv] = swing;
    let mut out = [[0.0; 3]; 2];
    for k in 0..3 {
        out[0][k] = hold[k] + b * (sp[k] - hold[k]);
        out[1][k] = b * sv[k] + db / duration * (sp[k] - hold[k]);
    }
    out
}

/// The swing clearance `c sin²(π s)` and its rate at the share `s` of
/// the single support of `frame` gone.
fn clearance(c: f64, frame: &PatternFrame) -> [f64; 2] {
    let t = frame.phase_duration.max(1e-3);
    let s = (frame.phase_elapsed / t).clamp(0.0, 1.0);
    let a = core::f64::consts::PI * s;
    [
        c * libm::sin(a) * libm::sin(a),
        c * core::f64::consts::PI * libm::sin(2.0 * a) / t,
    ]
}

fn yaw_of(r: &Matrix3<f64>) -> f64 {
    libm::atan2(r[(1, 0)], r[(0, 0)])
}

fn rpy_of(r: &Matrix3<f64>) -> [f64; 3] {
    let pitch = libm::asin((-r[(2, 0)]).clamp(-1.0, 1.0));
    let roll = libm::atan2(r[(2, 1)], r[(2, 2)]);
    [roll, pitch, yaw_of(r)]
}

pub(crate) fn wrap(a: f64) -> f64 {
    let two_pi = 2.0 * core::f64::consts::PI;
    let mut x = libm::fmod(a + core::f64::consts::PI, two_pi);
    if x < 0.0 {
        x += two_pi;
    }
    x - core::f64::consts::PI
}

impl Tracker {
    /// A tracker standing in the configuration `(base, q)` (which must have
    /// both soles flat on the ground), in `mode`.
    pub fn new(
        mode: Mode,
        params: TrackerParams,
        base: Pose,
        q: [f64; NQ],
    ) -> Result<Self, ControlError> {
        params.qp.validate().map_err(ControlError::Qp)?;
        params
            .balance
            .validate(params.com_height)
            .map_err(ControlError::Balance)?;
        params.solver.validate().map_err(ControlError::Solver)?;
        let bad = |(name, value)| ControlError::Parameter { name, value };
        params.stabilizer.check().map_err(bad)?;
        params.hip.check().map_err(bad)?;
        crate::param::positive(&[
            ("switch_duration", params.switch_duration),
            ("fallback_deceleration", params.fallback_deceleration),
            ("relaxation_weight", params.relaxation_weight),
            ("com_relaxation_weight", params.com_relaxation_weight),
            ("swing_relaxation_weight", params.swing_relaxation_weight),
            ("double_support_release", params.double_support_release),
            ("release_zmp_margin", params.release_zmp_margin),
            ("knee_lead_in", params.knee_lead_in),
            ("com_lead_in", params.com_lead_in),
        ])
        .map_err(bad)?;
        crate::param::nonnegative(&[
            ("swing_clearance", params.swing_clearance),
            ("com_advance", params.com_advance),
            ("com_yield", params.com_yield),
            ("lift_off_wait", params.lift_off_wait),
            ("lift_off_margin", params.lift_off_margin),
            ("planned_swing_height", params.planned_swing_height),
        ])
        .map_err(bad)?;
        let ramp = params.planned_swing_ramp;
        if !(ramp > 0.0 && ramp <= 0.5) {
            return Err(bad(("planned_swing_ramp", ramp)));
        }
        let mut data = Data::new(&MODEL);
        forward_kinematics(&MODEL, &mut data, &base, &SVector::from(q))?;
        com_jacobian(&MODEL, &mut data);
        let mut feet = [FootState {
            phase: FootPhase::Contact,
            activation: Activation::constant(1.0),
            hold: [0.0; 4],
            liftoff_yaw: 0.0,
            lifted_at: 0.0,
            landing: [MonotoneCubic::new(0.0, 0.0, 0.0, 1.0); 3],
            landing_elapsed: 0.0,
            contact_start: [0.0; 3],
            released: false,
        }; 2];
        for side in Side::BOTH {
            let pose = frame_placement(&MODEL, &data, ROBOT.legs[side.index()].sole_frame)?;
            let p = pose.translation.vector;
            let f = &mut feet[side.index()];
            f.hold = [p.x, p.y, p.z, yaw_of(pose.rotation.matrix())];
            f.contact_start = [p.x, p.y, p.z];
        }
        let mut soles = SoleKinematics::new();
        soles.update(&data)?;
        Ok(Tracker {
            mode,
            params,
            q,
            base,
            v_prev: [0.0; NV],
            momentum_prev: [0.0; 6],
            momentum_rate_prev: [0.0; 6],
            zmp_prev: None,
            hip: hip::HipStrategy::UPRIGHT,
            stabilizer: stabilizer::Stabilizer::ZERO,
            omega: libm::sqrt(balance::GRAVITY / params.com_height),
            com_z_velocity_prev: 0.0,
            knee_start: [q[ROBOT.legs[0].knee], q[ROBOT.legs[1].knee]],
            com_offset: None,
            elapsed: 0.0,
            measured: data.clone(),
            ahead: data.clone(),
            soles,
            foot_jacobians: FootJacobians::at_start(&soles),
            data,
            feet,
            qp: Qp::new(),
            ws_static: Workspace::new(),
            ws_blend: Workspace::new(),
            v_static: [0.0; NV],
            balance: Balance::new(params.balance),
        })
    }

    /// The commanded joint positions.
    pub fn q(&self) -> &[f64; NQ] {
        &self.q
    }

    /// What the robot was actually commanded this tick, when a safety layer
    /// after the tracker changed its command (the host's shaper holding a
    /// joint to its acceleration limit): the next tick starts from it, so
    /// the tasks' position feedback sees the difference instead of the
    /// tracker's reference state drifting away from the robot. Joints given
    /// as NaN keep the tracker's; positions are kept within the limits.
    /// The joint velocities of the tick (and with them the previous COM
    /// height rate and centroidal momentum the next tick's rows start
    /// from) are those of the command; the base keeps the QP's.
    pub fn commanded(&mut self, q: &[f64; NQ]) {
        let dt = self.params.qp.dt;
        let mut changed = false;
        for (j, &qj) in q.iter().enumerate() {
            let Some(joint) = MODEL.joints.get(j) else {
                continue;
            };
            if !qj.is_finite() {
                continue;
            }
            let qn = qj.clamp(joint.limits.lower, joint.limits.upper);
            if qn != self.q[j] {
                let before = self.q[j] - self.v_prev[6 + j] * dt;
                self.v_prev[6 + j] = (qn - before) / dt;
                self.q[j] = qn;
                changed = true;
            }
        }
        if changed {
            let v = SVector::from(self.v_prev);
            self.com_z_velocity_prev = (self.data.j_com.fixed_rows::<1>(2) * v)[0];
            let h: [f64; 6] = (self.data.a_g * v).into();
            for (r, (hn, ho)) in self
                .momentum_rate_prev
                .iter_mut()
                .zip(h.iter().zip(&self.momentum_prev))
            {
                *r += (hn - ho) / dt;
            }
            self.momentum_prev = h;
        }
    }

    /// Rows each foot in contact over the tick
    /// ([`TrackerParams::contact_over_tick`]): its Jacobian at the
    /// configuration a tick ahead on the previous command.
    fn row_contact_over_tick(&mut self) -> Result<(), ControlError> {
        let contact = Side::BOTH.map(|s| self.feet[s.index()].phase == FootPhase::Contact);
        if !contact.contains(&true) {
            return Ok(());
        }
        // the rows linearise about the previous command: one the QP could
        // not have chosen (a change after it, beyond a joint's velocity
        // limit; the QP's own reaches it to rounding) is no guide to this
        // tick's
        let scale = self.params.qp.velocity_limit_scale;
        let reachable = MODEL
            .joints
            .iter()
            .zip(&self.v_prev[6..])
            .all(|(j, v)| v.abs() <= j.limits.velocity * scale * (1.0 + 1e-6));
        if !reachable {
            return Ok(());
        }
        let dt = self.params.qp.dt;
        let base = integrate_base(&self.base, &self.v_prev, dt);
        let mut q = self.q;
        for (qj, vj) in q.iter_mut().zip(&self.v_prev[6..]) {
            *qj += vj * dt;
        }
        forward_kinematics(&MODEL, &mut self.ahead, &base, &SVector::from(q))?;
        let mut jac = SMatrix::<f64, 6, NV>::zeros();
        for side in Side::BOTH.into_iter().filter(|s| contact[s.index()]) {
            frame_jacobian(
                &MODEL,
                &self.ahead,
                ROBOT.legs[side.index()].sole_frame,
                &mut jac,
            )?;
            self.foot_jacobians.over_tick(side, &jac, &self.v_prev);
        }
        Ok(())
    }

    /// The reference base placement.
    pub fn base(&self) -> &Pose {
        &self.base
    }

    /// The last commanded generalised velocity.
    pub fn v(&self) -> &[f64; NV] {
        &self.v_prev
    }

    /// Kinematics of the reference state (after a tick).
    pub fn data(&self) -> &Data<NQ, NV> {
        &self.data
    }

    /// Both soles of [`Tracker::data`]'s configuration.
    pub fn soles(&self) -> &SoleKinematics {
        &self.soles
    }

    /// The foot states.
    pub fn feet(&self) -> &[FootState; 2] {
        &self.feet
    }

    /// Parameters.
    pub fn params(&self) -> &TrackerParams {
        &self.params
    }

    /// The mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Whether the last measured ZMP lies `m` inside the sole of `side`
    /// (at its reference placement); `None` before any measurement.
    fn zmp_on(&self, side: Side, m: f64) -> Option<bool> {
        let sole = ROBOT.legs[side.index()].sole;
        let s = self.soles.pose[side.index()];
        self.zmp_prev.map(|z| {
            let local = s.inverse_transform_point(&nalgebra::Point3::new(
                z[0],
                z[1],
                s.translation.vector.z,
            ));
            local.x >= sole.x_min + m
                && local.x <= sole.x_max - m
                && local.y >= sole.y_min + m
                && local.y <= sole.y_max - m
        })
    }

    fn update_feet(
        &mut self,
        frame: &PatternFrame,
        base_from_sole: &[Pose; 2],
    ) -> Result<[FootTarget; 2], ControlError> {
        let dt = self.params.qp.dt;
        let mut targets = [FootTarget {
            position: [0.0; 3],
            velocity: [0.0; 3],
            yaw: 0.0,
            yaw_rate: 0.0,
            task_yaw: 0.0,
            soft: [[0.0; 3]; 2],
            h: 1.0,
            floor: false,
            clearance: [0.0; 2],
            tilt: [0.0; 2],
        }; 2];
        // whether an imitation swing follows the person's foot path
        let human_swing =
            self.mode == Mode::Imitation && self.params.imitation_swing == SwingPath::Human;
        for side in Side::BOTH {
            let i = side.index();
            let pose = self.soles.pose[i];
            let p = pose.translation.vector;
            let yaw_now = yaw_of(pose.rotation.matrix());
            let fp = frame.footprints[i];
            // release the trailing foot once its time has come and the
            // measured ZMP has moved onto the new support foot
            let trailing = frame.support == Support::Double
                && frame.new_support == Some(side.other())
                && frame.phase_end_known
                && frame.phase_duration <= WALKING_DOUBLE_SUPPORT_MAX;
            if !trailing {
                self.feet[i].released = false;
            } else if !self.feet[i].released
                && frame.phase_elapsed >= self.params.double_support_release
            {
                self.feet[i].released = self
                    .zmp_on(side.other(), self.params.release_zmp_margin)
                    .unwrap_or(false);
            }
            let released = trailing && self.feet[i].released;
            // a foot lifted by the pattern waits while the weight is not
            // yet on the other (see `lift_off_wait`)
            let waits = self.feet[i].phase == FootPhase::Contact
                && frame.support == Support::Single(side.other())
                && frame.phase_elapsed < self.params.lift_off_wait
                && self.zmp_on(side.other(), self.params.lift_off_margin) == Some(false);
            let contact = (frame.support.in_contact(side) && !released) || waits;
            let half = (frame.phase_duration / 2.0).max(dt);
            let switch = self.params.switch_duration.min(half / 2.0);
            let o = side.other().index();
            let other_in_contact = self.feet[o].phase == FootPhase::Contact;
            let foot = &mut self.feet[i];
            let new_phase = if contact {
                FootPhase::Contact
            } else if released || frame.phase_elapsed < half {
                FootPhase::Swing
            } else {
                FootPhase::Landing
            };
            if new_phase != foot.phase {
                match new_phase {
                    FootPhase::Contact => {
                        // touchdown: hold where the foot is (on the ground):
                        // by the encoders relative to a support foot, or
                        // in the reference state
                        foot.hold = [p.x, p.y, fp_ground(), yaw_now];
                        if self.params.touchdown_from_encoders && other_in_contact {
                            let at = self.soles.pose[o]
                                * base_from_sole[o].inverse()
                                * base_from_sole[i];
                            let t = at.translation.vector;
                            foot.hold = [t.x, t.y, fp_ground(), yaw_of(at.rotation.matrix())];
                        }
                        foot.contact_start = [p.x, p.y, p.z];
                        foot.activation.switch_to(1.0, 0.0);
                    }
                    FootPhase::Swing => {
                        foot.liftoff_yaw = yaw_now;
                        foot.lifted_at = if self.mode == Mode::Conventional
                            && frame.support == Support::Single(side.other())
                        {
                            frame.phase_elapsed
                        } else {
                            0.0
                        };
                        // lift from where the sole stands (tens of µm
                        // above the pattern's ground in the reference
                        // state), not from the ground below it
                        if self.mode == Mode::Imitation {
                            foot.hold[2] = foot.hold[2].max(p.z);
                        }
                        foot.activation.switch_to(0.0, switch);
                    }
                    FootPhase::Landing => {
                        // landing trajectory from the current position and
                        // velocity to the footprint, in the footprint's axes
                        let (s, c) = (libm::sin(fp.yaw), libm::cos(fp.yaw));
                        let to_task =
                            |v: [f64; 3]| [c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]];
                        let cur = to_task([p.x, p.y, p.z]);
                        let v = to_task(sole_velocity(&self.soles, &self.v_prev, side));
                        let goal = to_task([fp.position[0], fp.position[1], fp_ground()]);
                        let remaining = (frame.phase_duration - frame.phase_elapsed).max(dt);
                        for k in 0..3 {
                            foot.landing[k] = MonotoneCubic::new(cur[k], v[k], goal[k], remaining);
                        }
                        foot.landing_elapsed = 0.0;
                        foot.activation.switch_to(1.0, switch);
                    }
                }
                foot.phase = new_phase;
            }
            let t = &mut targets[i];
            match foot.phase {
                FootPhase::Contact => {
                    t.position = [foot.hold[0], foot.hold[1], foot.hold[2]];
                    t.yaw = foot.hold[3];
                    t.task_yaw = foot.hold[3];
                }
                FootPhase::Swing if released => {
                    // released early in double support: hold x, y, yaw
                    // (the x/z targets are switching off), lift with the knee
                    t.position = [foot.hold[0], foot.hold[1], foot.hold[2]];
                    t.yaw = foot.liftoff_yaw;
                    t.task_yaw = foot.liftoff_yaw;
                }
                FootPhase::Swing | FootPhase::Landing => {
                    let hold = [foot.hold[0], foot.hold[1], foot.hold[2]];
                    // yaw: cosine blend from lift-off to the target over
                    // the (rest of the) single support
                    let span = (frame.phase_duration - foot.lifted_at).max(dt);
                    let sphase = ((frame.phase_elapsed - foot.lifted_at) / span).clamp(0.0, 1.0);
                    let (b, db) = cosine_blend(sphase);
                    let dyaw = wrap(fp.yaw - foot.liftoff_yaw);
                    t.yaw = foot.liftoff_yaw + b * dyaw;
                    t.yaw_rate = db * dyaw / span;
                    t.task_yaw = fp.yaw;
                    if foot.phase == FootPhase::Swing && human_swing {
                        // the x/z equality switches off from the hold
                        // target, the soft cost follows the swing; the y
                        // row (always an equality) follows the swing too
                        let (s, c) = (libm::sin(fp.yaw), libm::cos(fp.yaw));
                        // the y row takes the swing over from where the
                        // foot stood
                        let [sp, sv] = take_over(hold, frame.swing[i], frame.phase_elapsed, switch);
                        // task x along the footprint heading, y across it
                        let along = |v: [f64; 3]| c * v[0] + s * v[1];
                        let across = |v: [f64; 3]| -s * v[0] + c * v[1];
                        let (x, y) = (along(hold), across(sp));
                        t.position = [c * x - s * y, s * x + c * y, foot.hold[2]];
                        let vy = across(sv);
                        t.velocity = [-s * vy, c * vy, 0.0];
                        t.soft = frame.swing[i];
                        t.clearance = clearance(self.params.swing_clearance, frame);
                    } else if foot.phase == FootPhase::Swing {
                        // planned: from rest where the foot stood towards
                        // its footprint (the landing phase re-plans the
                        // rest); the conventional controller's equality
                        // throughout, the imitation's cost
                        let (b, db) = ramped_blend(sphase, self.params.planned_swing_ramp);
                        for (k, (&from, &to)) in hold.iter().zip(&fp.position).enumerate() {
                            t.position[k] = from + b * (to - from);
                            t.velocity[k] = db / span * (to - from);
                        }
                        let (z, dz) = swing_bump(sphase);
                        let height = self.params.planned_swing_height;
                        t.position[2] = hold[2] + height * z;
                        t.velocity[2] = height * dz / span;
                    } else {
                        let (s, c) = (libm::sin(fp.yaw), libm::cos(fp.yaw));
                        let mut pt = [0.0; 3];
                        let mut vt = [0.0; 3];
                        for k in 0..3 {
                            let (a, b) = foot.landing[k].eval(foot.landing_elapsed);
                            pt[k] = a;
                            vt[k] = b;
                        }
                        t.position = [c * pt[0] - s * pt[1], s * pt[0] + c * pt[1], pt[2]];
                        t.velocity = [c * vt[0] - s * vt[1], s * vt[0] + c * vt[1], vt[2]];
                        foot.landing_elapsed += dt;
                        if self.mode == Mode::Imitation {
                            let [c, cd] = clearance(self.params.swing_clearance, frame);
                            let above = pt[2] - fp_ground();
                            t.clearance = if above < c {
                                [above.max(0.0), vt[2]]
                            } else {
                                [c, cd]
                            };
                        }
                    }
                }
            }
            if !(foot.phase == FootPhase::Swing && !released && human_swing) {
                t.soft = [t.position, t.velocity];
            }
            if foot.phase == FootPhase::Swing && self.mode == Mode::Imitation {
                // a lifting foot never goes below where it stood: the floor
                // row's clearance at least that height
                let stood = foot.hold[2] - fp_ground();
                if t.clearance[0] < stood {
                    t.clearance = [stood, 0.0];
                }
            }
            t.h = foot.activation.value();
            let airborne = foot.phase != FootPhase::Contact;
            t.floor = t.h < 1.0 || airborne;
            foot.activation.advance(dt);
        }
        Ok(targets)
    }

    /// The support polygon of the feet in contact, at the soles of the
    /// reference state.
    fn contact_polygon(&self) -> SupportPolygon {
        let mut soles = [(ROBOT.legs[0].sole, [0.0; 2], 0.0); 2];
        let mut n = 0;
        for side in Side::BOTH {
            let i = side.index();
            if self.feet[i].phase == FootPhase::Contact {
                let pose = &self.soles.pose[i];
                let t = pose.translation.vector;
                soles[n] = (
                    ROBOT.legs[i].sole,
                    [t.x, t.y],
                    yaw_of(pose.rotation.matrix()),
                );
                n += 1;
            }
        }
        SupportPolygon::from_soles(&soles[..n])
    }

    /// The knee-tracking reference: the human's `knee`, blended in from the
    /// robot's own knees over [`TrackerParams::knee_lead_in`].
    fn knee_lead_in(&self, knee: [[f64; 2]; 2]) -> [[f64; 2]; 2] {
        let t = self.params.knee_lead_in;
        if self.elapsed >= t {
            return knee;
        }
        let (b, db) = cosine_blend(self.elapsed / t);
        let mut out = knee;
        for (o, (&[q, qd], &q0)) in out.iter_mut().zip(knee.iter().zip(&self.knee_start)) {
            *o = [q0 + b * (q - q0), b * qd + db / t * (q - q0)];
        }
        out
    }

    /// The pattern's COM (position, velocity, acceleration) and ZMP with
    /// the first tick's offset to the robot's COM blended out over
    /// [`TrackerParams::com_lead_in`].
    fn com_lead_in(&mut self, frame: &PatternFrame) -> ([[f64; 2]; 3], [f64; 2]) {
        let d = *self.com_offset.get_or_insert([
            self.data.com.x - frame.com[0][0],
            self.data.com.y - frame.com[0][1],
        ]);
        let t = self.params.com_lead_in;
        if self.elapsed >= t {
            return (frame.com, frame.zmp);
        }
        let s = self.elapsed / t;
        let (b, db) = cosine_blend(s);
        let (w, dw) = (1.0 - b, -db / t);
        // d²b/ds² of the cosine blend
        let ddw = -core::f64::consts::PI * core::f64::consts::PI / 2.0
            * libm::cos(core::f64::consts::PI * s)
            / (t * t);
        // the ZMP of the shifted COM on the cart table
        let zw = w - ddw * self.params.com_height / balance::GRAVITY;
        let mut com = frame.com;
        let mut zmp = frame.zmp;
        for k in 0..2 {
            com[0][k] += w * d[k];
            com[1][k] += dw * d[k];
            com[2][k] += ddw * d[k];
            zmp[k] += zw * d[k];
        }
        (com, zmp)
    }

    /// One control tick: references from `frame`, measurement `m`; returns
    /// the commanded joint positions and the diagnostics.
    pub fn step(
        &mut self,
        frame: &PatternFrame,
        m: &Measurement,
    ) -> Result<([f64; NQ], TickReport), ControlError> {
        if let Some((joint, &value)) = m.q.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(ControlError::MeasuredJoint { joint, value });
        }
        if !pattern_is_finite(frame) {
            return Err(ControlError::PatternNotFinite);
        }
        let dt = self.params.qp.dt;
        forward_kinematics(&MODEL, &mut self.data, &self.base, &SVector::from(self.q))?;
        // COM Jacobian and the centroidal momentum matrix, both soles
        centroidal_map(&MODEL, &mut self.data);
        self.soles.update(&self.data)?;
        forward_kinematics(
            &MODEL,
            &mut self.measured,
            &Pose::identity(),
            &SVector::from(m.q),
        )?;
        // both soles relative to the base, by the encoders
        let base_from_sole = [
            frame_placement(&MODEL, &self.measured, ROBOT.legs[0].sole_frame)?,
            frame_placement(&MODEL, &self.measured, ROBOT.legs[1].sole_frame)?,
        ];
        let mut feet = self.update_feet(frame, &base_from_sole)?;
        // the floor under the robot: the lower foot target, before the
        // stabiliser raises one
        let ground = feet[0].position[2].min(feet[1].position[2]);

        // measured COM: encoders, base placed so the support foot sits at
        // its reference placement (rigid contact)
        let support_side = match frame.support {
            Support::Single(s) => s,
            Support::Double => Side::Right,
        };
        let i = support_side.index();
        // the support sole is flat on the floor where the reference holds
        // it (the stabiliser's lift and tilt are the leg's, not the foot's)
        let flat = {
            let t = self.soles.pose[i].translation.vector;
            Pose::from_parts(
                Translation3::new(t.x, t.y, fp_ground()),
                Rotation3::from_axis_angle(
                    &Vector3::z_axis(),
                    yaw_of(self.soles.pose[i].rotation.matrix()),
                ),
            )
        };
        let base_meas = flat * base_from_sole[i].inverse();
        // `measured` holds the encoders' kinematics relative to the base;
        // the base placement is a rigid motion of all of it
        crate::kinematics::center_of_mass(&MODEL, &mut self.measured);
        let c_r = base_meas.transform_point(&self.measured.com.into()).coords;
        let mut loads = None;
        let measured_zmp = match m.zmp {
            ZmpSource::Point(p) => Some(p),
            ZmpSource::Wrenches(w_sole) => {
                let mut soles = [[0.0; 3]; 2];
                let mut w = [FootWrench::ZERO; 2];
                for side in Side::BOTH {
                    let s = base_meas * base_from_sole[side.index()];
                    soles[side.index()] = [
                        s.translation.vector.x,
                        s.translation.vector.y,
                        s.translation.vector.z,
                    ];
                    w[side.index()] = w_sole[side.index()].rotated(s.rotation.matrix());
                }
                let load = |side: Side| stabilizer::FootLoad {
                    contact: self.feet[side.index()].phase == FootPhase::Contact,
                    origin: soles[side.index()],
                    yaw: feet[side.index()].yaw,
                    sole: ROBOT.legs[side.index()].sole,
                    wrench: w[side.index()],
                };
                loads = Some([load(Side::Right), load(Side::Left)]);
                zmp_from_wrenches(soles, w, fp_ground())
            }
            ZmpSource::None => None,
        };
        let p_r = measured_zmp.unwrap_or(frame.zmp);
        self.zmp_prev = Some(p_r);
        let (mut com_ref, zmp_ref) = self.com_lead_in(frame);
        // the pattern's COM `com_advance` ahead (position and velocity)
        let [c, v, a] = com_ref;
        let advance = self.params.com_advance;
        com_ref[0] = [c[0] + advance * v[0], c[1] + advance * v[1]];
        com_ref[1] = [v[0] + advance * a[0], v[1] + advance * a[1]];
        // standing: both feet down, the reference COM at rest; there the
        // robot leans into a steady external force (balance's module docs)
        // and the stabiliser stiffens
        let standing = self.feet.iter().all(|f| f.phase == FootPhase::Contact)
            && libm::hypot(com_ref[1][0], com_ref[1][1]) < STANDING_COM_SPEED;
        // standing with the measured ZMP on the support polygon's edge:
        // the robot pivots on it (`hip`'s module docs); the lean's force
        // estimate holds and the hip strategy acts
        let support = self.contact_polygon();
        let edge_zmp =
            measured_zmp.filter(|&p| standing && support.margin(p) < self.params.hip.edge_margin);
        let lean = if edge_zmp.is_some() {
            self.balance.lean()
        } else {
            self.balance.observe(
                dt,
                zmp_ref,
                measured_zmp.filter(|_| standing),
                com_ref[0],
                [c_r.x, c_r.y],
            )
        };
        com_ref[0][0] += lean[0];
        com_ref[0][1] += lean[1];
        self.stabilizer.update(
            &self.params.stabilizer,
            dt,
            loads.as_ref(),
            (zmp_ref, [com_ref[0], com_ref[1]]),
            [c_r.x, c_r.y],
            self.omega,
            standing,
        );
        for side in Side::BOTH {
            let f = &mut feet[side.index()];
            let lift = self.stabilizer.lift(side);
            f.position[2] += lift;
            f.soft[0][2] += lift;
            f.tilt = self.stabilizer.tilt(side);
        }
        let u = self
            .balance
            .command(dt, com_ref[1], zmp_ref, p_r, com_ref[0], [c_r.x, c_r.y]);
        self.hip.update(
            &self.params.hip,
            dt,
            edge_zmp.and_then(|p| support.outward(p)),
        );

        let body_yaw = {
            let y0 = feet[0].yaw;
            y0 + wrap(feet[1].yaw - y0) / 2.0
        };
        let reference = TaskReference {
            feet,
            com_velocity_xy: u,
            com_acceleration_xy: com_ref[2],
            com_height: self.params.com_height,
            body_yaw,
            body_yaw_rate: (feet[0].yaw_rate + feet[1].yaw_rate) / 2.0,
            body_tilt: self.hip.tilt(),
            body_tilt_rate: self.hip.rate(),
            knee: self.knee_lead_in(frame.knee),
            support,
            ground,
        };
        self.foot_jacobians = FootJacobians::at_start(&self.soles);
        if self.params.contact_over_tick {
            self.row_contact_over_tick()?;
        }
        let rows = Rows {
            data: &self.data,
            q: &self.q,
            soles: &self.soles,
            feet: &self.foot_jacobians,
            com_z_velocity_prev: self.com_z_velocity_prev,
            v_prev: &self.v_prev,
            momentum_prev: &self.momentum_prev,
            momentum_rate_prev: &self.momentum_rate_prev,
        };
        let cascaded = needs_cascade(self.mode, &reference);
        let mut iterations = 0;
        let com_err = libm::hypot(
            com_ref[0][0] - self.data.com.x,
            com_ref[0][1] - self.data.com.y,
        );
        let tick = TickQp {
            params: &self.params,
            mode: self.mode,
            rows: &rows,
            may_yield: com_err < self.params.com_yield,
            airborne: [0, 1].map(|i| self.feet[i].phase != FootPhase::Contact),
        };
        // What an infeasible QP gives up first (solve_lifting's ladder);
        // the other equalities only after it all.
        let mut lifted = Lifted::default();
        let mut foot_rows;
        let mut ok;
        if cascaded {
            let mut static_rows = assemble(
                self.mode,
                &self.params.qp,
                &rows,
                &reference,
                Dynamic::StaticOnly,
                &mut self.qp,
            );
            let s = solve_lifting(
                &mut self.ws_static,
                &mut self.qp,
                &tick,
                &mut static_rows,
                &mut lifted,
                &mut iterations,
            );
            ok = s.status == Status::Optimal;
            if ok {
                self.v_static.copy_from_slice(&self.ws_static.x()[..NV]);
            }
            foot_rows = assemble(
                self.mode,
                &self.params.qp,
                &rows,
                &reference,
                Dynamic::Blended(&self.v_static),
                &mut self.qp,
            );
        } else {
            ok = true;
            foot_rows = assemble(
                self.mode,
                &self.params.qp,
                &rows,
                &reference,
                Dynamic::StaticOnly,
                &mut self.qp,
            );
        }
        let mut solution = solve_lifting(
            &mut self.ws_blend,
            &mut self.qp,
            &tick,
            &mut foot_rows,
            &mut lifted,
            &mut iterations,
        );
        ok &= solution.status == Status::Optimal;
        let mut relaxed = false;
        let mut use_static_ws = false;
        if !ok {
            // The equalities conflict with the limits (a reference jumped):
            // keep them as heavily weighted costs instead, which is always
            // feasible, and report it.
            // The feet in contact stay hard (a relaxed stance foot slips);
            // only if that is still infeasible is everything relaxed.
            let mut keep = [(0, 0); 2];
            for (k, f) in keep.iter_mut().zip(Side::BOTH) {
                if self.feet[f.index()].phase == FootPhase::Contact {
                    *k = foot_rows.feet[f.index()];
                }
            }
            let mut first = None;
            if self.mode == Mode::Conventional {
                // the conventional QP is all equalities (as many as
                // variables): give up the swing foot first, keeping the
                // COM, the body and the feet in contact
                let keep_balance = [keep[0], keep[1], foot_rows.balance];
                // a landing foot still lands on time: its height row
                // weighs LANDING_HEIGHT_RELAXATION times the others
                for f in Side::BOTH {
                    let (s, e) = foot_rows.feet[f.index()];
                    let r = s + imitation::FOOT_Z_ROW;
                    if self.feet[f.index()].phase == FootPhase::Landing && r < e {
                        imitation::weigh_equality(&mut self.qp, r, LANDING_HEIGHT_RELAXATION);
                    }
                }
                let s = relax_and_solve(
                    &mut self.ws_static,
                    &mut self.qp,
                    &self.params,
                    &keep_balance,
                    &mut iterations,
                );
                if s.status == Status::Optimal {
                    first = Some(s);
                } else {
                    // the relaxed rows are gone: build the QP afresh
                    assemble(
                        self.mode,
                        &self.params.qp,
                        &rows,
                        &reference,
                        if cascaded {
                            Dynamic::Blended(&self.v_static)
                        } else {
                            Dynamic::StaticOnly
                        },
                        &mut self.qp,
                    );
                }
            }
            let mut s = match first {
                Some(s) => s,
                None => relax_and_solve(
                    &mut self.ws_static,
                    &mut self.qp,
                    &self.params,
                    &keep,
                    &mut iterations,
                ),
            };
            if s.status != Status::Optimal && keep != [(0, 0); 2] {
                // the kept rows are the only equalities left: relax them too
                imitation::relax_equalities(&mut self.qp, self.params.relaxation_weight);
                s = self.ws_static.solve(&self.qp, &self.params.solver);
                iterations += s.iterations;
            }
            if s.status == Status::Optimal {
                ok = true;
                relaxed = true;
                use_static_ws = true;
                solution = s;
            }
        }

        let mut v = [0.0; NV];
        let x = if use_static_ws {
            self.ws_static.x()
        } else {
            self.ws_blend.x()
        };
        let fallback = !ok || x.len() < NV;
        if fallback {
            // safe command: decelerate the previous velocities
            let dv = self.params.fallback_deceleration * dt;
            for (vi, pi) in v.iter_mut().zip(self.v_prev.iter()) {
                *vi = pi - pi.clamp(-dv, dv);
            }
        } else {
            v.copy_from_slice(&x[..NV]);
        }
        // integrate within the position limits
        for j in 0..NQ {
            let lim = &MODEL.joints[j].limits;
            let q_new = (self.q[j] + v[6 + j] * dt).clamp(lim.lower, lim.upper);
            v[6 + j] = (q_new - self.q[j]) / dt;
            self.q[j] = q_new;
        }
        self.base = integrate_base(&self.base, &v, dt);
        let mut com_z_rate = 0.0;
        for (i, vi) in v.iter().enumerate() {
            com_z_rate += self.data.j_com[(2, i)] * vi;
        }
        self.com_z_velocity_prev = com_z_rate;
        self.v_prev = v;
        self.elapsed += dt;
        let h: [f64; 6] = (self.data.a_g * SVector::from(v)).into();
        let hd = [0, 1, 2, 3, 4, 5].map(|k| (h[k] - self.momentum_prev[k]) / dt);
        self.momentum_prev = h;
        self.momentum_rate_prev = hd;
        let zmp_command =
            balance::multibody_zmp(self.data.mass, self.data.com.into(), reference.ground, &hd)
                .map_or([f64::NAN; 2], |(_, p)| p);

        let base_r = self.data.world_from_base.rotation.matrix();
        let body_err = rotation_vector(
            &(Rotation3::from_axis_angle(&Vector3::z_axis(), body_yaw).matrix()
                * base_r.transpose()),
        )
        .norm();
        // the soles of the reference state the QPs were built at
        let soles = self.soles.pose.map(|s| s.translation.vector.into());
        let sole_yaw = self.soles.pose.map(|s| yaw_of(s.rotation.matrix()));
        let report = TickReport {
            status: solution.status,
            iterations,
            cascaded,
            fallback,
            relaxed,
            com_height_released: lifted.com_height,
            zmp_released: lifted.zmp,
            zmp_widening: lifted.zmp_widening,
            com_relaxed: lifted.com_xy,
            swing_foot_relaxed: lifted.swing_foot,
            acceleration_scale: lifted.acceleration.max(1.0),
            h: [reference.feet[0].h, reference.feet[1].h],
            phases: [self.feet[0].phase, self.feet[1].phase],
            zmp_measured: p_r,
            zmp_command,
            support,
            com_measured: [c_r.x, c_r.y, c_r.z],
            com: [self.data.com.x, self.data.com.y, self.data.com.z],
            u,
            soles,
            sole_yaw,
            body_error: body_err,
            body_rpy: rpy_of(base_r),
        };
        Ok((self.q, report))
    }
}

/// The rows an infeasible QP of this tick has given up (see
/// [`solve_lifting`]).
#[derive(Clone, Copy, Debug, Default)]
struct Lifted {
    /// The balance equalities (COM x, y) became a cost.
    com_xy: bool,
    /// How many rungs of [`LADDER`] were climbed.
    rungs: usize,
    /// The factor the acceleration bounds were widened by (0: not).
    acceleration: f64,
    com_height: bool,
    /// How far the ZMP rows' edges were moved outward (m).
    zmp_widening: f64,
    zmp: bool,
    /// An airborne foot's equalities became a cost.
    swing_foot: bool,
}

/// Solves `qp` with what this tick already gave up given up again (a QP
/// assembled afresh has it all), then, while it is infeasible, climbs the
/// [`LADDER`], solving after each rung that changed the QP: the COM x/y
/// rows become a cost (imitation with acceleration bounds, and only when
/// `may_yield`: the COM is near the pattern's), the COM-height row is
/// lifted, an airborne (swinging or landing) foot's equalities become a cost
/// ([`TrackerParams::swing_relaxation_weight`]; imitation with
/// acceleration bounds), the ZMP rows' margin is spent (their edges moved
/// out by [`QpParams::zmp_margin`](imitation::QpParams::zmp_margin): the
/// commanded ZMP may reach the polygon's edge, still inside it), the ZMP
/// rows are lifted, and the joint acceleration bounds are widened and
/// then dropped. A tick runs at most `LADDER.len() + 1` solves
/// per QP (the rungs climbed for the static QP of a switch carry over to
/// the blended one). Lifting the ZMP rows at
/// once, the first fallback once was, left the commanded ZMP free on ticks
/// a few millimetres of margin would have made feasible (on the built-in
/// walk the ZMP of one such tick went metres outside, and the joint
/// velocities jumped 0.42 rad/s).
fn solve_lifting(
    ws: &mut Workspace<NV, ME, MI>,
    qp: &mut Qp,
    tick: &TickQp<'_>,
    assembled: &mut imitation::Assembled,
    lifted: &mut Lifted,
    iterations: &mut u32,
) -> crate::qp::Solution {
    let TickQp {
        params,
        mode,
        rows,
        may_yield,
        airborne,
    } = *tick;
    let zmp = assembled.zmp;
    let accel = assembled.acceleration_bounded;
    // one rung of the ladder: whether it changed the QP
    let apply = |rung: Rung,
                 qp: &mut Qp,
                 rows_at: &mut imitation::Assembled,
                 lifted: &mut Lifted|
     -> bool {
        match rung {
            Rung::ComHeight => {
                let r = imitation::release_com_height(mode, &params.qp, qp);
                lifted.com_height |= r;
                r
            }
            Rung::SoftCom => {
                let r = accel
                    && may_yield
                    && imitation::relax_balance(qp, params.com_relaxation_weight, rows_at);
                lifted.com_xy |= r;
                r
            }
            Rung::Acceleration(scale) => {
                if !accel {
                    return false;
                }
                imitation::joint_bounds(&params.qp, rows, scale, qp);
                lifted.acceleration = scale;
                true
            }
            Rung::WidenZmp => match params.qp.zmp_margin.filter(|m| *m > 0.0) {
                Some(margin) if imitation::widen_zmp(qp, zmp, margin, &params.qp) => {
                    lifted.zmp_widening = margin;
                    true
                }
                _ => false,
            },
            Rung::LiftZmp => {
                let r = imitation::release_zmp(qp, zmp);
                lifted.zmp |= r;
                r
            }
            Rung::SwingFoot => {
                let mut r = false;
                for side in Side::BOTH {
                    if accel && airborne[side.index()] {
                        r |= imitation::relax_foot(
                            qp,
                            params.swing_relaxation_weight,
                            rows_at,
                            side,
                        );
                    }
                }
                lifted.swing_foot |= r;
                r
            }
        }
    };
    // a QP assembled afresh: give up again what this tick gave up
    for &rung in &LADDER[..lifted.rungs] {
        apply(rung, qp, assembled, lifted);
    }
    let mut s = ws.solve(qp, &params.solver);
    *iterations += s.iterations;
    while s.status != Status::Optimal && lifted.rungs < LADDER.len() {
        let rung = LADDER[lifted.rungs];
        lifted.rungs += 1;
        if apply(rung, qp, assembled, lifted) {
            s = ws.solve(qp, &params.solver);
            *iterations += s.iterations;
        }
    }
    s
}

/// The base placement `base` moves to in `dt` at the velocities `v`
/// (linear and angular in world axes, the first six).
fn integrate_base(base: &Pose, v: &[f64; NV], dt: f64) -> Pose {
    let lin = Vector3::new(v[0], v[1], v[2]);
    let ang = Vector3::new(v[3], v[4], v[5]);
    let rot = Rotation3::new(ang * dt) * base.rotation;
    // re-orthonormalise against drift
    let rot = Rotation3::from_matrix_eps(rot.matrix(), 1e-12, 4, rot);
    Pose::from_parts(Translation3::from(base.translation.vector + lin * dt), rot)
}

/// What every QP of a tick is built from (see [`solve_lifting`]).
#[derive(Clone, Copy)]
struct TickQp<'a> {
    params: &'a TrackerParams,
    mode: Mode,
    rows: &'a Rows<'a>,
    /// The COM is near enough the pattern's to yield ([`Rung::SoftCom`]).
    may_yield: bool,
    /// Which feet are off the ground, swinging or landing
    /// ([`Rung::SwingFoot`]).
    airborne: [bool; 2],
}

/// What an infeasible QP gives up, in order (see [`solve_lifting`]).
#[derive(Clone, Copy, Debug)]
enum Rung {
    /// The COM-height acceleration row (\[P\] eq. 13).
    ComHeight,
    /// The COM x/y equality becomes a cost.
    SoftCom,
    /// The acceleration bounds scaled (`∞`: none).
    Acceleration(f64),
    /// The ZMP rows' margin.
    WidenZmp,
    /// The ZMP rows.
    LiftZmp,
    /// The equalities of a foot off the ground (swinging or landing)
    /// become a cost ([`TrackerParams::swing_relaxation_weight`]).
    SwingFoot,
}

const LADDER: [Rung; 7] = [
    Rung::SoftCom,
    Rung::ComHeight,
    Rung::SwingFoot,
    Rung::WidenZmp,
    Rung::LiftZmp,
    Rung::Acceleration(4.0),
    Rung::Acceleration(f64::INFINITY),
];

/// Turns every equality row of `qp` outside `keep` into a cost
/// ([`TrackerParams::relaxation_weight`]) and solves (its iterations added
/// to `iterations`).
fn relax_and_solve(
    ws: &mut Workspace<NV, ME, MI>,
    qp: &mut Qp,
    params: &TrackerParams,
    keep: &[(usize, usize)],
    iterations: &mut u32,
) -> crate::qp::Solution {
    imitation::relax_equalities_except(qp, params.relaxation_weight, keep);
    let s = ws.solve(qp, &params.solver);
    *iterations += s.iterations;
    s
}

/// Linear velocity (world) of `side`'s sole origin under the generalised
/// velocity `v`.
fn sole_velocity(soles: &SoleKinematics, v: &[f64; NV], side: Side) -> [f64; 3] {
    let j = &soles.jacobian[side.index()];
    let lin = j.fixed_rows::<3>(0) * SVector::<f64, NV>::from(*v);
    [lin[0], lin[1], lin[2]]
}

/// Height of the ground plane (world z).
fn fp_ground() -> f64 {
    0.0
}

fn pattern_is_finite(f: &PatternFrame) -> bool {
    let mut ok =
        f.phase_elapsed.is_finite() && f.phase_duration.is_finite() && f.phase_duration > 0.0;
    for fp in &f.footprints {
        ok &= fp.position.iter().all(|x| x.is_finite()) && fp.yaw.is_finite();
    }
    for s in &f.swing {
        ok &= s.iter().flatten().all(|x| x.is_finite());
    }
    ok &= f.zmp.iter().all(|x| x.is_finite());
    ok &= f.com.iter().flatten().all(|x| x.is_finite());
    ok &= f.knee.iter().flatten().all(|x| x.is_finite());
    ok
}
