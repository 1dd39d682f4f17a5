//! # Marionette, footprints and swing via points (\[P\] III-B)
//!
//! The adapted human joint angles `q` drive the robot's own forward
//! kinematics, its base turned as the human pelvis (position irrelevant):
//! the *marionette*. Its sole frames `m_r(t)`, `m_l(t)` (world axes, robot
//! size) are sampled every [`super::PatternParams::marionette_period`] into
//! a short history, with the human feet's headings `ψ_r(t)`, `ψ_l(t)`
//! (direction from the ankle to the ball of the foot over the ground).
//!
//! At a strike of foot `F` while `S` supports (time `t_s`), the new
//! footprint is
//!
//! ```text
//!   f_F = f_S + (m_F(t_s) − m_S(t_s))_xy,      yaw_F = ψ_F(t_s)
//! ```
//!
//! (yaw unwrapped to stay continuous with the previous yaw of that foot),
//! then limited to what the robot can step ([`StepLimit`]): with `a` the
//! support foot's forward axis, the forward offset `s = a · (f_F − f_S)`
//! is clamped to `|s| ≤ r = min(v_swing T_swing / 2, `[`StepLimit::max_length`]`)`
//! (`T_swing` the single support that ends at the strike): a foot that
//! starts as far behind the support foot as it lands in front travels at
//! most `2 r`. (Clamping
//! the travel from the foot's previous footprint instead lets a short step
//! make room for a long one, and the steps alternate long and short.)
//! Besides, that travel itself is held to [`TRAVEL_HEADROOM`] (1.1) times
//! `2 r` by pulling `s` towards the previous footprint's own
//! offset along the axis (the lateral offset below stays as it is; if the
//! sideways move alone is longer, the foot does not move along the axis).
//! A swing shorter than the one before, a sideways step, or a support foot
//! that turned would otherwise ask for more: after the left-turn
//! recording's walk-in, the left foot pivoted 66° and the right foot, now
//! 0.40 m behind it along its axis, was asked to travel 0.65 m in a 0.5 s
//! swing; on MuJoCo it lagged its command by 26 cm. Measured against the
//! forward clamp alone on MuJoCo, the 14 walks with `K_c` scaled by 0.99
//! to 1.01 (13 scales, 182 runs): headroom 1.0 / 1.1 / 1.25 fell 0 / 0 /
//! 3 times (the forward clamp alone: 3, all dataset-2 walk 1, imitation),
//! with 152 269 / 155 592 / 164 494 ticks of the sensor ZMP outside the
//! polygon (alone: 164 789). With 1.1 the recordings are travel-limited
//! on 0 (C3D) to 13 (dataset-2 walk 1) of their 6-15 steps. Without
//! headroom the live MuJoCo run of dataset-2 walk 1 (`walkmimic run`, with
//! its command shaper) fell in 4 of 5 runs; with 1.1 it stood in 4 of 4,
//! as with the forward clamp alone (5 of 5).
//! The lateral offset is the human's across the support foot's axis, or,
//! with `stride` (the controller's default), across the person's walking
//! direction, the direction of the stride that this step and the support
//! foot's own step make together (their lateral parts cancel):
//! `d = clamp(s) a + w n` with `(s, w)` the step along and across the
//! stride ([`walking_frame`]) and `n` the support foot's leftward axis.
//! A person walks a few degrees off their pelvis heading (3-4 deg on the
//! dataset-1/2 walks), which the footprint yaws follow: across the support
//! foot's axis a 0.7 m human step has 4-5 cm of that in it, and kept
//! beside a step clamped to 0.21 m it turned the robot's walk 13-17 deg
//! crabwise. Whatever the offset, the foot stays on its own side of the
//! support foot, at least [`StepLimit::min_width`] across its axis (the
//! right-turn recording has a left step landing 0.15 m to the right of the
//! right foot: crossed legs) and at most [`StepLimit::max_width`] (the
//! left turn's side-step of 0.50 m). Unlimited by default
//! ([`StepLimit::NONE`]): the footprints are then the human's scaled to the
//! robot.
//! The footprint's heading is held within [`StepLimit::max_turn`] of the
//! support foot's ([`StepLimit::turn`]); with the turning yaws
//! ([`super::FootYaw::Turning`]) the turn not taken is added to that
//! foot's next footprint, so the robot ends as turned as the person.
//! The first footprints (at the first sample) are the marionette's soles
//! with its base placed at the human pelvis, so the footprints lie in the
//! human's world frame near the human's own feet.
//!
//! The swing of `F` (single support of `S`, from `F`'s foot-off `t_0` to
//! its strike `t_1`) gets [`VIA_POINTS`] via points taken time-uniformly,
//! `t_i = t_0 + i (t_1 − t_0)/(K − 1)`, from the marionette's relative foot
//! trajectory `r(t) = m_F(t) − m_S(t)`:
//!
//! ```text
//!   xy_i = f_S + r_xy(t_i) + (1 − u_i) (f_F,prev − f_S − r_xy(t_0))
//!              + u_i (f_F − f_S − r_xy(t_1)),                             u_i = i/(K − 1)
//!   z_i  = max(0, r_z(t_i) − ((1 − u_i) r_z(t_0) + u_i r_z(t_1)))
//!   yaw_i = yaw_F,prev + u_i (yaw_F − yaw_F,prev)
//! ```
//!
//! so that the first via point is the footprint the foot lifts from, the
//! last the one it lands on, and the height is zero at both ends and never
//! below the ground (a marionette foot that grazes the ground mid-swing,
//! as a shuffling human's does, gives height zero there, not a dip).
//!
//! A step the [`StepLimit`] shortened travels less than the human foot:
//! along each horizontal axis where the human foot travels at least
//! [`SWING_SCALE_MIN`] and the robot's travel `d_R` is a fraction
//! `s = d_R / d_H` in `[0, 1]` of the human's `d_H = r(t_1) − r(t_0)`,
//! the swing is the human's scaled, `xy_i = f_F,prev + s (r(t_i) − r(t_0))`,
//! which keeps the human's speed profile at the robot's step (the linear
//! correction above keeps the human's peak speed whatever the step: a
//! 0.7 m human stride put on a 0.2 m robot step asked the swing foot for
//! 2-3 m/s in mid-swing, beyond TORO's legs, and the conventional
//! controller, whose swing is an equality, ran relaxed through most of
//! every swing). Measured against the linear correction: the
//! conventional controller's balanced share on the recordings went from
//! 68-75 % to 77-82 %, the imitation's on the right turn from 92.9 % to
//! 99.3 %; in MuJoCo the right turn now walks to the end with both
//! controllers and every conventional walk lasts 0.03-3.1 s longer.
use super::ring::Ring;
use super::stance::Stance;
use crate::model::Side;

/// How far the robot can step (see the [module docs](self)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepLimit {
    /// Largest mean forward speed `v_swing` of a swinging foot relative to
    /// the support foot (m/s; `f64::INFINITY`: unlimited).
    pub swing_speed: f64,
    /// Longest step (m, centre to centre, along the support foot's axis)
    /// a footprint may lie ahead of or behind its support foot, whatever
    /// the swing speed allows (`f64::INFINITY`: none).
    pub max_length: f64,
    /// Least distance (m, centre to centre, across the support foot's
    /// axis) of a footprint to the side of its support foot it belongs on
    /// (0: none): the robot's legs do not cross, nor its soles overlap.
    pub min_width: f64,
    /// Largest distance (m, centre to centre, across the same axis) of a
    /// footprint from its support foot (`f64::INFINITY`: none). A person
    /// turning on the spot side-steps: the 180° left turn has a left step
    /// landing 0.50 m beside the right foot, whose heading had just turned
    /// 53°. Between the two the robot's COM must cross half of that
    /// within a 75 ms double support; on MuJoCo the stance sole then rolled
    /// on its edge and both controllers fell (5.6 s).
    pub max_width: f64,
    /// Largest turn (rad) of a footprint's heading from its support
    /// foot's, either way (`f64::INFINITY`: none); see [`StepLimit::turn`].
    pub max_turn: f64,
}

/// How much further than `v_swing T_swing` a swinging foot may travel from
/// the footprint it lifted off (see the [module docs](self)).
pub const TRAVEL_HEADROOM: f64 = 1.1;

/// Least gap (m) between the inner edges of the robot's soles that
/// [`StepLimit::for_robot`] keeps (its `min_width` is the two soles'
/// inner half-widths plus this).
pub const SOLE_GAP: f64 = 0.02;

impl StepLimit {
    /// No limit: the human's footprints, scaled to the robot.
    pub const NONE: StepLimit = StepLimit {
        swing_speed: f64::INFINITY,
        max_length: f64::INFINITY,
        min_width: 0.0,
        max_width: f64::INFINITY,
        max_turn: f64::INFINITY,
    };

    /// [`StepLimit::for_robot`]'s `max_turn` (rad, 45°). The recordings'
    /// straight walks turn a footprint at most 8-23° from its support
    /// foot; the turns' sharpest steps are 46-53° (whole recordings) and
    /// 66-67° joined at 0.467 s, as the live runs are. There the step
    /// began with the COM on the other foot, the landing sole rolled onto
    /// a corner and spun on it, and MuJoCo fell. Chosen on MuJoCo
    /// (imitation and conventional, `K_c` scaled by 0.99 to 1.01: 182
    /// runs; falls, sensor-ZMP-outside ticks): none 0, 155 592; 55° 0,
    /// 155 592; 50° 0, 155 285; 45° 0, 150 881; 40° 0, 151 130; 35° 3,
    /// 155 959. Joined later (the recordings from 0.2 to 1.2 s, 108 runs)
    /// none fell 11 times (both turns, dataset-2 walk 1), 30-55° 7 times
    /// (the left turn and dataset-2 walk 1; all of these with the
    /// imitation's swing on the person's foot path: with the planned swing,
    /// [`crate::control::SwingPath::Planned`], none fall).
    pub const MAX_TURN: f64 = core::f64::consts::FRAC_PI_4;

    /// [`StepLimit::for_robot`]'s `max_width` as a multiple of the
    /// distance between the soles' centres across at zero joint angles
    /// (TORO: 0.226 m, so 0.35 m). Chosen on MuJoCo (falls of the 14
    /// walks, both controllers, every input): none 2; 0.30 m 1; 0.33,
    /// 0.35 and 0.37 m none; 0.40 m 1.
    pub const WIDTH_FACTOR: f64 = 1.55;

    /// [`StepLimit::for_robot`]'s `max_length` as a multiple of the
    /// hip-flexion axis height above the sole at zero angles (TORO: 0.919 m,
    /// so 0.368 m, the least round factor that keeps \[P\] V's simulated
    /// 35 cm steps, for which it released the velocity limits). At the URDF
    /// limits the swing speed binds first (at most 0.27 m). With the
    /// velocity limits scaled (`walkmimic sim --velocity-limit-scale`) the
    /// speed alone let the recordings' 0.6-0.7 m human steps through, which
    /// TORO's legs reach only crouching: dataset-2 walk 1, limits ×3,
    /// imitation on the kinematic plant (knee μ, COM height range, steady
    /// ticks balanced) without it 0.584, 17.7 cm, 82.1 %; with it 0.319,
    /// 10.9 cm, 98.7 % (factor 0.36: 0.282, 10.0 cm, 99.4 %; 0.42: 0.321,
    /// 10.8 cm, 98.5 %).
    pub const LENGTH_FACTOR: f64 = 0.4;

    /// Peak-to-mean ratio of a swing's forward speed assumed by
    /// [`StepLimit::for_robot`] (3; a minimum-jerk profile has 1.875, but
    /// the swing follows the human's knee, and the landing and the balance
    /// need headroom). Chosen from a sweep over 2, 2.5, 3 and 4 on the
    /// built-in walk and the six recordings (balanced share of the
    /// imitation on the built-in walk 94 %, 96 %, 97 %, 98 % before the ZMP
    /// rows; the recordings gained little beyond 3).
    pub const PEAK_TO_MEAN: f64 = 3.0;

    /// The limit of a robot whose swing leg pivots at its hip-flexion joint:
    /// `v_swing = ω_hip L / PEAK_TO_MEAN` with `ω_hip` the smaller hip-flexion
    /// velocity limit of the two legs (times `velocity_scale`) and `L` the
    /// hip-flexion axis height above the sole at zero angles. For TORO:
    /// 2.74 rad/s, L = 0.919 m, `v_swing` = 0.84 m/s, i.e. steps of at most
    /// 0.17 m at 0.4 s single supports and 0.27 m at 0.64 s (\[P\] V: "the
    /// mapped step length can currently achieve 20 cm on the robot"); and
    /// never longer than [`StepLimit::LENGTH_FACTOR`]` L` (0.368 m), however
    /// fast the scaled limits let the foot swing. `None` when no leg joint
    /// is mapped to hip flexion or the geometry is degenerate.
    pub fn for_robot<const NQ: usize, const NV: usize>(
        model: &crate::model::Model<NQ>,
        robot: &crate::model::RobotInfo<NQ>,
        data: &mut crate::kinematics::Data<NQ, NV>,
        velocity_scale: f64,
    ) -> Option<StepLimit> {
        use crate::model::HumanDof;
        let base = crate::kinematics::Pose::identity();
        let q = nalgebra::SVector::<f64, NQ>::zeros();
        crate::kinematics::forward_kinematics(model, data, &base, &q).ok()?;
        let mut omega = f64::INFINITY;
        let mut lever = f64::INFINITY;
        let mut sole_y = [0.0; 2];
        for (k, leg) in robot.legs.iter().enumerate() {
            let j = *leg.joints.iter().find(|&&j| {
                robot
                    .human_map
                    .get(j)
                    .is_some_and(|m| m.human == HumanDof::HipFlexion)
            })?;
            let joint = model.joints.get(j)?;
            omega = omega.min(joint.limits.velocity * velocity_scale);
            let hip = data.world_from_body.get(j)?.translation.vector;
            let sole = crate::kinematics::frame_placement(model, data, leg.sole_frame)
                .ok()?
                .translation
                .vector;
            lever = lever.min(hip[2] - sole[2]);
            *sole_y.get_mut(k)? = sole[1];
        }
        let v = omega * lever / Self::PEAK_TO_MEAN;
        // inner edges: the right sole's left (y_max), the left sole's right
        let [r, l] = [robot.legs[0].sole, robot.legs[1].sole];
        let min_width = (r.y_max - l.y_min + SOLE_GAP).max(0.0);
        // the sole centres' lateral distance at zero angles
        let natural = libm::fabs((sole_y[1] + l.middle().1) - (sole_y[0] + r.middle().1));
        let max_width = Self::WIDTH_FACTOR * natural;
        let max_length = Self::LENGTH_FACTOR * lever;
        (v.is_finite() && v > 0.0 && max_length > 0.0 && max_width > min_width).then_some(
            StepLimit {
                swing_speed: v,
                max_length,
                min_width,
                max_width,
                max_turn: Self::MAX_TURN,
            },
        )
    }

    /// How far (m) ahead of or behind its support foot a footprint may lie
    /// after a single support of `swing_time` s: half of what the swing
    /// speed covers in it, at most [`StepLimit::max_length`].
    pub fn reach(&self, swing_time: f64) -> f64 {
        (0.5 * self.swing_speed * swing_time.max(0.0)).min(self.max_length)
    }

    /// `yaw` turned back to within `max_turn` of `support_yaw` (by the
    /// shorter way round; unchanged when within, or when either is not
    /// finite).
    pub fn turn(&self, yaw: f64, support_yaw: f64) -> f64 {
        let d = unwrap_near(yaw - support_yaw, 0.0);
        if !d.is_finite() || libm::fabs(d) <= self.max_turn {
            return yaw;
        }
        yaw - d + d.clamp(-self.max_turn, self.max_turn)
    }

    /// Whether the parameter is valid (positive, possibly infinite).
    pub fn check(&self) -> Result<(), (&'static str, f64)> {
        if !(self.min_width.is_finite() && self.min_width >= 0.0) {
            return Err(("step_limit.min_width", self.min_width));
        }
        if self.max_width.is_nan() || self.max_width <= self.min_width {
            return Err(("step_limit.max_width", self.max_width));
        }
        if self.max_turn.is_nan() || self.max_turn <= 0.0 {
            return Err(("step_limit.max_turn", self.max_turn));
        }
        if self.max_length.is_nan() || self.max_length <= 0.0 {
            return Err(("step_limit.max_length", self.max_length));
        }
        if self.swing_speed > 0.0 && !self.swing_speed.is_nan() {
            Ok(())
        } else {
            Err(("step_limit.swing_speed", self.swing_speed))
        }
    }
}

/// The least human foot travel along an axis (m) over a swing that the
/// robot's travel is scaled from (see [`swing`]).
pub const SWING_SCALE_MIN: f64 = 0.05;

/// Number of swing via points.
pub const VIA_POINTS: usize = 8;

/// Capacity of the marionette history (2.56 s at the default 10 ms period).
pub const HISTORY: usize = 256;

/// A footprint: where a sole frame stands on the ground.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Footprint {
    /// Which foot.
    pub side: Side,
    /// Sole frame origin over the ground (world x, y; m).
    pub position: [f64; 2],
    /// Heading (rad, about world z; unwrapped, continuous per foot).
    pub yaw: f64,
    /// When the foot was placed (s, source clock): its strike, or the first
    /// sample for the initial footprints.
    pub time: f64,
}

/// A via point of a swing trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViaPoint {
    /// Time (s, source clock).
    pub time: f64,
    /// Sole frame origin: world x, y and height above the ground (m).
    pub position: [f64; 3],
    /// Heading (rad).
    pub yaw: f64,
}

/// The swing of one foot during a single support.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Swing {
    /// The swinging foot.
    pub side: Side,
    /// Foot-off (s).
    pub t_start: f64,
    /// Strike (s).
    pub t_end: f64,
    /// The footprint it lifts from (None: the foot was in the air at the
    /// start of the recording).
    pub from: Option<Footprint>,
    /// The footprint it lands on.
    pub to: Footprint,
    /// Via points, time-uniform from `t_start` to `t_end`.
    pub via: [ViaPoint; VIA_POINTS],
    /// Whether the marionette history reached back to `t_start` (else the
    /// first via points start at the oldest sample kept).
    pub complete: bool,
}

/// One stance phase of the timeline.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Phase {
    /// Sequence number (0 for the first phase).
    pub id: u64,
    /// The stance state.
    pub state: Stance,
    /// When it begins (s, source clock).
    pub t_start: f64,
    /// The footprints in this phase, right then left (`None`: that foot has
    /// not touched the ground yet).
    pub feet: [Option<Footprint>; 2],
    /// The foot whose strike began this phase.
    pub strike: Option<Side>,
    /// For a single support whose end is known: the swing of the other foot.
    pub swing: Option<Swing>,
    /// Whether this is the initial phase (at the first sample).
    pub initial: bool,
    /// Whether this is the standing phase that ends a walk
    /// ([`super::Pattern::finish`]): a double support whose reference ZMP
    /// shifts to the middle between both feet and stays there.
    pub standing: bool,
}

/// One marionette sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MarionetteSample {
    /// Time (s, source clock).
    pub time: f64,
    /// Sole frame origins (world axes, base at the origin), right then left.
    pub sole: [[f64; 3]; 2],
    /// Human foot headings as unit ground vectors, right then left.
    pub heading: [[f64; 2]; 2],
    /// Human pelvis over the ground (x, y).
    pub pelvis: [f64; 2],
    /// Human pelvis forward axis as a unit ground vector.
    pub pelvis_heading: [f64; 2],
}

impl MarionetteSample {
    /// All zeros.
    pub const ZERO: MarionetteSample = MarionetteSample {
        time: 0.0,
        sole: [[0.0; 3]; 2],
        heading: [[1.0, 0.0]; 2],
        pelvis: [0.0; 2],
        pelvis_heading: [1.0, 0.0],
    };

    /// Heading angle (rad, in (−π, π]) of `side`.
    pub fn heading_angle(&self, side: Side) -> f64 {
        let h = self.heading[side.index()];
        libm::atan2(h[1], h[0])
    }
}

fn lerp(a: f64, b: f64, u: f64) -> f64 {
    a + u * (b - a)
}

/// The marionette history, interpolated in time.
pub type History = Ring<MarionetteSample, HISTORY>;

/// The marionette at time `t`, linearly interpolated (headings
/// renormalised); clamped to the oldest/newest sample outside the history.
pub fn marionette_at(h: &History, t: f64) -> Option<MarionetteSample> {
    let n = h.len();
    let first = *h.get(0)?;
    let last = *h.last()?;
    if t <= first.time {
        return Some(first);
    }
    if t >= last.time {
        return Some(last);
    }
    // Binary search for the last sample with time <= t.
    let (mut lo, mut hi) = (0usize, n - 1);
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if h.get(mid).is_some_and(|s| s.time <= t) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let a = *h.get(lo)?;
    let b = *h.get(hi)?;
    let u = if b.time > a.time {
        (t - a.time) / (b.time - a.time)
    } else {
        0.0
    };
    let mut out = a;
    out.time = t;
    for k in 0..2 {
        for i in 0..3 {
            out.sole[k][i] = lerp(a.sole[k][i], b.sole[k][i], u);
        }
        out.heading[k] = lerp_unit(a.heading[k], b.heading[k], u);
    }
    out.pelvis = [
        lerp(a.pelvis[0], b.pelvis[0], u),
        lerp(a.pelvis[1], b.pelvis[1], u),
    ];
    out.pelvis_heading = lerp_unit(a.pelvis_heading, b.pelvis_heading, u);
    Some(out)
}

/// Unit vectors `a`, `b` interpolated at `u` and renormalised (`a` where
/// they cancel).
fn lerp_unit(a: [f64; 2], b: [f64; 2], u: f64) -> [f64; 2] {
    let x = lerp(a[0], b[0], u);
    let y = lerp(a[1], b[1], u);
    let n = libm::sqrt(x * x + y * y);
    if n > 1e-9 { [x / n, y / n] } else { a }
}

/// The person's mean pelvis heading (rad) over the marionette samples in
/// `[t0, t1]` (the one at `t0` when there are none); `None` when the
/// history is empty or the headings cancel.
pub fn mean_pelvis_heading(h: &History, t0: f64, t1: f64) -> Option<f64> {
    let mut sum = [0.0; 2];
    for k in 0..h.len() {
        if let Some(s) = h.get(k)
            && s.time >= t0
            && s.time <= t1
        {
            sum[0] += s.pelvis_heading[0];
            sum[1] += s.pelvis_heading[1];
        }
    }
    if sum == [0.0; 2] {
        sum = marionette_at(h, t0)?.pelvis_heading;
    }
    (libm::sqrt(sum[0] * sum[0] + sum[1] * sum[1]) > 1e-9).then(|| libm::atan2(sum[1], sum[0]))
}

/// `a` moved within π of `prev` when there is one ([`unwrap_near`]): a
/// heading kept continuous with the last.
pub fn continued(a: f64, prev: Option<f64>) -> f64 {
    prev.map_or(a, |p| unwrap_near(a, p))
}

/// `a` moved by a multiple of 2π to be within π of `near`.
pub fn unwrap_near(a: f64, near: f64) -> f64 {
    let tau = 2.0 * core::f64::consts::PI;
    let d = a - near;
    let k = libm::round(d / tau);
    if k.is_finite() { a - k * tau } else { a }
}

/// The footprint of foot `f` striking at `t` while `support` stands
/// (see the [module docs](self)); `prev` is `f`'s previous footprint, if
/// any, and `swing_time` the single support that ends at `t`, if known
/// (the step limit applies only with it). With `stride`, a limited step's
/// lateral offset is taken across the person's walking direction (see
/// the [module docs](self)).
#[allow(clippy::too_many_arguments)]
pub fn next_footprint(
    h: &History,
    f: Side,
    t: f64,
    support: &Footprint,
    prev: Option<&Footprint>,
    swing_time: Option<f64>,
    limit: &StepLimit,
    stride: bool,
) -> Option<Footprint> {
    let m = marionette_at(h, t)?;
    let (i, j) = (f.index(), support.side.index());
    let mut d = [m.sole[i][0] - m.sole[j][0], m.sole[i][1] - m.sole[j][1]];
    if let Some(ts) = swing_time {
        let reach = limit.reach(ts);
        if reach.is_finite() || limit.min_width > 0.0 || limit.max_width.is_finite() {
            // the support foot's forward and leftward axes
            let a = [libm::cos(support.yaw), libm::sin(support.yaw)];
            let n = [-a[1], a[0]];
            // the support foot's own step: its strike, this foot standing
            // (within the history: older, the first sample would stand in)
            let in_history = h.get(0).is_some_and(|s0| s0.time <= support.time);
            let walked = (stride && in_history)
                .then(|| marionette_at(h, support.time))
                .flatten()
                .and_then(|p| {
                    let e = [p.sole[j][0] - p.sole[i][0], p.sole[j][1] - p.sole[i][1]];
                    walking_frame(d, e, a)
                });
            // along and across the support foot, the forward part clamped
            let (s, w) = walked.unwrap_or((dot2(a, d), dot2(n, d)));
            let mut s = s.clamp(-reach, reach);
            // the foot stays on its own side, `min_width` to `max_width` out
            // (`max` then `min`: no panic whatever the limit holds)
            let w = match f {
                Side::Left => w.max(limit.min_width).min(limit.max_width),
                Side::Right => w.min(-limit.min_width).max(-limit.max_width),
            };
            // and travels at most `2 reach` (and the headroom) from where
            // it lifted off: the support foot having turned, the foot may
            // lift off far behind it or to its side (see the module docs)
            if let Some(p) = prev {
                let e = [
                    p.position[0] - support.position[0],
                    p.position[1] - support.position[1],
                ];
                let (sp, wp) = (dot2(a, e), dot2(n, e));
                let travel = 2.0 * reach * TRAVEL_HEADROOM;
                let room = travel * travel - (w - wp) * (w - wp);
                s = if room > 0.0 {
                    let r = libm::sqrt(room);
                    s.clamp(sp - r, sp + r)
                } else {
                    // sideways alone it goes further: no travel forward
                    sp.clamp(-reach, reach)
                };
            }
            d = [s * a[0] + w * n[0], s * a[1] + w * n[1]];
        }
    }
    Some(Footprint {
        side: f,
        position: [support.position[0] + d[0], support.position[1] + d[1]],
        yaw: unwrap_near(m.heading_angle(f), prev.map_or(support.yaw, |p| p.yaw)),
        time: t,
    })
}

/// The step `d` split along and across the person's walking direction,
/// that of the stride `d + e` (`e` the step before it): `(s, w)` with `s`
/// the forward and `w` the leftward part. `None` unless both steps go
/// forward along `a` (the support foot's axis) by at least
/// [`STRIDE_MIN_STEP`]: the first step after standing, a step back or on
/// the spot keep the support foot's axes.
pub fn walking_frame(d: [f64; 2], e: [f64; 2], a: [f64; 2]) -> Option<(f64, f64)> {
    if dot2(a, d) < STRIDE_MIN_STEP || dot2(a, e) < STRIDE_MIN_STEP {
        return None;
    }
    let st = [d[0] + e[0], d[1] + e[1]];
    let n = libm::sqrt(dot2(st, st));
    let u = [st[0] / n, st[1] / n];
    Some((dot2(u, d), dot2([-u[1], u[0]], d)))
}

fn dot2(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// Least forward length (m) of each of two steps that make a stride for
/// [`walking_frame`].
pub const STRIDE_MIN_STEP: f64 = 0.1;

/// The initial footprint of `f` at `t`: the marionette's sole with its base
/// at the human pelvis.
pub fn initial_footprint(h: &History, f: Side, t: f64) -> Option<Footprint> {
    let m = marionette_at(h, t)?;
    let i = f.index();
    Some(Footprint {
        side: f,
        position: [m.pelvis[0] + m.sole[i][0], m.pelvis[1] + m.sole[i][1]],
        yaw: m.heading_angle(f),
        time: t,
    })
}

/// The two feet `r`, `l` moved along `heading` to their midpoint: where a
/// robot that stands with its feet side by side puts them, their stride
/// dropped. With `width` 0 each keeps its yaw and its offset across the
/// heading (the person's); else both turn to `heading` and stand `width`
/// apart, centre to centre, about the midpoint (the right foot on the
/// right). See [`super::PatternParams::walk_in`].
pub fn side_by_side(r: Footprint, l: Footprint, width: f64, heading: f64) -> [Footprint; 2] {
    let mid = [
        (r.position[0] + l.position[0]) / 2.0,
        (r.position[1] + l.position[1]) / 2.0,
    ];
    // leftward across the heading
    let n = [-libm::sin(heading), libm::cos(heading)];
    let at = |f: Footprint| {
        let lat = if width > 0.0 {
            match f.side {
                Side::Right => -width / 2.0,
                Side::Left => width / 2.0,
            }
        } else {
            n[0] * (f.position[0] - mid[0]) + n[1] * (f.position[1] - mid[1])
        };
        Footprint {
            position: [mid[0] + lat * n[0], mid[1] + lat * n[1]],
            yaw: if width > 0.0 { heading } else { f.yaw },
            ..f
        }
    };
    [at(r), at(l)]
}

/// The swing of `to.side` from `t0` to `to.time` over the support `support`
/// (see the [module docs](self)).
pub fn swing(
    h: &History,
    support: &Footprint,
    from: Option<Footprint>,
    to: Footprint,
    t0: f64,
) -> Option<Swing> {
    let f = to.side;
    let t1 = to.time;
    let (i, j) = (f.index(), support.side.index());
    let rel = |t: f64| -> Option<[f64; 3]> {
        let m = marionette_at(h, t)?;
        Some([
            m.sole[i][0] - m.sole[j][0],
            m.sole[i][1] - m.sole[j][1],
            m.sole[i][2] - m.sole[j][2],
        ])
    };
    let r0 = rel(t0)?;
    let r1 = rel(t1)?;
    let corr = match from {
        Some(p) => [
            p.position[0] - support.position[0] - r0[0],
            p.position[1] - support.position[1] - r0[1],
        ],
        None => [0.0; 2],
    };
    // Zero unless the step limit moved the footprint.
    let corr1 = [
        to.position[0] - support.position[0] - r1[0],
        to.position[1] - support.position[1] - r1[1],
    ];
    let yaw0 = from.map_or(to.yaw, |p| p.yaw);
    let mut via = [ViaPoint {
        time: t0,
        position: [0.0; 3],
        yaw: 0.0,
    }; VIA_POINTS];
    let last = (VIA_POINTS - 1) as f64;
    // per horizontal axis: the human's travel scaled to the robot's where
    // the robot's is the shorter one in the same direction (a limited
    // step), the linear correction otherwise
    let scale = |k: usize| {
        let human = r1[k] - r0[k];
        let robot = human + corr1[k] - corr[k];
        let s = robot / human;
        (libm::fabs(human) >= SWING_SCALE_MIN && (0.0..=1.0).contains(&s)).then_some(s)
    };
    let (sx, sy) = (scale(0), scale(1));
    let horizontal = |k: usize, s: Option<f64>, r: &[f64; 3], u: f64| match s {
        Some(s) => support.position[k] + r0[k] + corr[k] + s * (r[k] - r0[k]),
        None => support.position[k] + r[k] + (1.0 - u) * corr[k] + u * corr1[k],
    };
    for (k, v) in via.iter_mut().enumerate() {
        let u = k as f64 / last;
        let t = t0 + u * (t1 - t0);
        let r = rel(t)?;
        *v = ViaPoint {
            time: t,
            position: [
                horizontal(0, sx, &r, u),
                horizontal(1, sy, &r, u),
                // never below the ground the foot lifts from and lands on
                (r[2] - ((1.0 - u) * r0[2] + u * r1[2])).max(0.0),
            ],
            yaw: yaw0 + u * (to.yaw - yaw0),
        };
    }
    let complete = h.get(0).is_some_and(|s| s.time <= t0 + 1e-9);
    Some(Swing {
        side: f,
        t_start: t0,
        t_end: t1,
        from,
        to,
        via,
        complete,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::PI;

    #[test]
    fn a_turn_is_held_to_max_turn_the_shorter_way_round() {
        let limit = StepLimit {
            max_turn: 0.5,
            ..StepLimit::NONE
        };
        // within: unchanged
        assert_eq!(limit.turn(0.3, 0.0), 0.3);
        assert_eq!(limit.turn(-0.4, 0.1), -0.4);
        // beyond, either way
        assert!((limit.turn(1.2, 0.0) - 0.5).abs() < 1e-12);
        assert!((limit.turn(-1.2, 0.1) - -0.4).abs() < 1e-12);
        // the yaw keeps its own turn count: 2 pi + 1.2 against 0 is 0.7
        // beyond the limit, not 5.6
        assert!((limit.turn(2.0 * PI + 1.2, 0.0) - (2.0 * PI + 0.5)).abs() < 1e-12);
        // and across the wrap: 3.0 against -3.0 is 0.28 the other way
        assert_eq!(limit.turn(3.0, -3.0), 3.0);
        // nothing to hold a NaN to
        assert!(limit.turn(f64::NAN, 0.0).is_nan());
        assert_eq!(StepLimit::NONE.turn(3.0, 0.0), 3.0);
    }

    #[test]
    fn a_max_turn_that_is_not_positive_is_refused_by_name() {
        for bad in [0.0, -0.1, f64::NAN] {
            let limit = StepLimit {
                max_turn: bad,
                ..StepLimit::NONE
            };
            let err = limit.check().unwrap_err();
            assert_eq!(err.0, "step_limit.max_turn");
        }
        assert!(StepLimit::NONE.check().is_ok());
    }
}
