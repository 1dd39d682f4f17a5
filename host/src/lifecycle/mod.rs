//! The safe lifecycle of a live run: the [`Supervisor`] decides, tick by
//! tick, what the robot is commanded; the [`runner`] wires it to the human
//! input, the controller and a joint interface on the real-time thread.
//!
//! ```text
//!   MovingToStart ──(at the start pose)──▶ WaitingForDoubleSupport
//!        │                                    │ (the person stands in double support)
//!        │                                    ▼
//!        │                                Imitating ── Controller::step every tick
//!        │                                    │
//!        └──────────────(any stop)────────────┴──▶ Stopping ──(all joints at rest)──▶ Stopped(reason)
//! ```
//!
//! - **MovingToStart**: from the measured joint positions to the
//!   controller's initial pose along a synchronised cosine profile
//!   `q(t) = q₀ + (q₁ − q₀)(1 − cos(π t/T))/2`, whose peak velocity
//!   `π|Δ|/(2T)` and acceleration `π²|Δ|/(2T²)` are held below
//!   [`LifecycleParams::move_fraction`] of each joint's limits (and `T` at
//!   least [`LifecycleParams::min_move_time`]).
//! - **WaitingForDoubleSupport**: holds the start pose; every new human
//!   sample feeds a stance estimator (the pattern's, \[P\] Fig. 4); when it
//!   says double support (for [`LifecycleParams::double_support_hold`]),
//!   imitation begins.
//! - **Imitating**: the human sample and the measurement go to
//!   [`Controller::step`]; its command goes through the
//!   [`CommandShaper`].
//! - **Stopping**: every joint decelerates at its acceleration limit
//!   (through the same shaper), then **Stopped** holds the last command.
//!
//! A stream that goes stale while imitating first *finishes the walk*
//! ([`LifecycleParams::stale_finish`], default 3 s): the controller is
//! told the person's motion has ended ([`Controller::finish`]) and steps
//! on with the last sample held, so the robot plays out the motion its
//! pattern already holds (the 1.6 s preview delay), lands the step in
//! progress beside the support foot and comes to rest on both feet; then
//! it stops as above, the reason still the stale stream. Braking at once
//! freezes a walking robot wherever it is in its walk (mid-step, or with
//! its weight still shifting, the balance loop gone): TORO on MuJoCo fell
//! from that hold after dataset-1's stream ended (9.2-9.4 s, in both
//! runs), and stands with the finish. Any other stop reason during the
//! finish (a fault, a QP failure, a limit, a signal) brakes at once.
//!
//! Stops, each with its [`StopReason`]: the human stream goes stale (no new
//! sample for [`LifecycleParams::stale_after`], default 100 ms), the
//! controller fails or its QP falls back to the safe command, the
//! controller's command would cross a position limit (or is not finite),
//! the shaped command falls more than [`LifecycleParams::max_deviation`]
//! behind the controller's, the joint interface reports a fault, a signal,
//! the end of a file input, or the run's duration. Whatever the reason, the
//! command passes the shaper, so it never exceeds a position, velocity or
//! acceleration limit.
pub mod runner;
pub mod signals;

use crate::safety::{CommandShaper, SafetyError, SafetyLimits, Shaped};
use walkmimic_core::control::controller::{Controller, ControllerError, Output};
use walkmimic_core::control::{FootPhase, Measurement};
use walkmimic_core::human::HumanSample;
use walkmimic_core::pattern::stance::{StanceEstimator, StanceParams};
use walkmimic_core::qp::Status;
use walkmimic_core::robot::NQ;

/// What the supervisor runs each imitating tick: [`Controller`] in
/// practice; tests put arbitrary commands through it.
pub trait Stepper {
    /// One control tick (see [`Controller::step`]).
    fn step(&mut self, human: &HumanSample, m: &Measurement) -> Result<Output, ControllerError>;
    /// Whether the last tick's human sample was rejected (NaN, time going
    /// back, ...).
    fn input_rejected(&self) -> bool {
        false
    }
    /// The command the shaper let through when it differed from the
    /// step's (see [`Controller::commanded`]).
    fn commanded(&mut self, _q: &[f64; NQ]) {}
    /// The person's motion has ended (see [`Controller::finish`]); called
    /// after every step that used the input's last sample (again is
    /// nothing).
    fn finish(&mut self) -> Result<(), ControllerError> {
        Ok(())
    }
}

impl Stepper for Controller {
    fn step(&mut self, human: &HumanSample, m: &Measurement) -> Result<Output, ControllerError> {
        Controller::step(self, human, m)
    }
    fn input_rejected(&self) -> bool {
        matches!(
            self.pattern().last_input(),
            walkmimic_core::pattern::InputStatus::Rejected(_)
        )
    }
    fn commanded(&mut self, q: &[f64; NQ]) {
        Controller::commanded(self, q)
    }
    fn finish(&mut self) -> Result<(), ControllerError> {
        Controller::finish(self)
    }
}

/// Settings of the lifecycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LifecycleParams {
    /// The human stream is stale after this long without a new sample (s).
    pub stale_after: f64,
    /// How long the robot walks on after the stream went stale while
    /// imitating, finishing the walk onto both feet before it stops (s,
    /// default 3: the preview delay, the closing step and a second of
    /// standing, as `walkmimic sim`'s tail; 0: brake at once; see the
    /// [module docs](self)).
    pub stale_finish: f64,
    /// Fraction of each joint's velocity and acceleration limits the move
    /// to the start pose may use.
    pub move_fraction: f64,
    /// Shortest move to the start pose (s).
    pub min_move_time: f64,
    /// How long the person must stand in double support before imitation
    /// begins (s; 0 = as soon as the stance estimator says so).
    pub double_support_hold: f64,
    /// Largest allowed difference between the controller's command and the
    /// shaped one (rad) before the run stops.
    pub max_deviation: f64,
    /// Stop when the QP falls back to the safe command.
    pub stop_on_qp_fallback: bool,
    /// Whether a command the shaper changed is fed back to the controller
    /// as what the robot was commanded ([`Stepper::commanded`]; default
    /// true), so it continues from where the robot is sent.
    pub feed_back_shaped: bool,
}

impl Default for LifecycleParams {
    fn default() -> Self {
        LifecycleParams {
            stale_after: 0.1,
            stale_finish: 3.0,
            move_fraction: 0.3,
            min_move_time: 1.0,
            double_support_hold: 0.0,
            max_deviation: 0.25,
            stop_on_qp_fallback: true,
            feed_back_shaped: true,
        }
    }
}

impl LifecycleParams {
    /// Checks the settings.
    pub fn validate(&self) -> Result<(), String> {
        let pos = |name: &str, v: f64, lo: f64| {
            if v.is_finite() && v >= lo {
                Ok(())
            } else {
                Err(format!("{name} = {v} is out of range"))
            }
        };
        pos("stale_after", self.stale_after, 1e-3)?;
        pos("stale_finish", self.stale_finish, 0.0)?;
        pos("min_move_time", self.min_move_time, 0.0)?;
        pos("double_support_hold", self.double_support_hold, 0.0)?;
        pos("max_deviation", self.max_deviation, 1e-6)?;
        if !(self.move_fraction > 0.0 && self.move_fraction <= 1.0) {
            return Err(format!(
                "move_fraction = {} is not in (0, 1]",
                self.move_fraction
            ));
        }
        Ok(())
    }
}

/// Where the lifecycle is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Moving from the measured pose to the start pose.
    MovingToStart,
    /// At the start pose, waiting for the person to stand in double support.
    WaitingForDoubleSupport,
    /// Imitating.
    Imitating,
    /// Decelerating to rest.
    Stopping,
    /// At rest, holding.
    Stopped,
}

impl Phase {
    /// A short name.
    pub fn name(self) -> &'static str {
        match self {
            Phase::MovingToStart => "moving_to_start",
            Phase::WaitingForDoubleSupport => "waiting_for_double_support",
            Phase::Imitating => "imitating",
            Phase::Stopping => "stopping",
            Phase::Stopped => "stopped",
        }
    }

    /// A number for logs (0..=4 in the order above).
    pub fn code(self) -> u8 {
        self as u8
    }
}

/// Why a run stopped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StopReason {
    /// No new human sample for `age` seconds.
    HumanStale {
        /// Time since the last new sample (s).
        age: f64,
    },
    /// The file input ended (and its tail was played).
    InputEnded,
    /// The requested duration elapsed.
    DurationElapsed,
    /// SIGINT or SIGTERM.
    Signal(i32),
    /// `Controller::step` failed.
    Controller(ControllerError),
    /// The QP failed and the controller fell back to its safe command.
    QpFailed(Status),
    /// The controller's command would cross a position limit.
    LimitWouldBeCrossed {
        /// Joint index.
        joint: usize,
        /// The command (rad).
        value: f64,
    },
    /// The controller's command is not finite.
    CommandNotFinite {
        /// Joint index.
        joint: usize,
    },
    /// The controller asks for more than the limits allow: the shaped
    /// command is `deviation` rad away from it.
    CommandNotFollowable {
        /// Joint index.
        joint: usize,
        /// The difference (rad).
        deviation: f64,
    },
    /// The joint interface reported a fault (its message is in the run's
    /// report).
    JointFault,
}

impl StopReason {
    /// A short machine-readable name.
    pub fn name(&self) -> &'static str {
        match self {
            StopReason::HumanStale { .. } => "human_stale",
            StopReason::InputEnded => "input_ended",
            StopReason::DurationElapsed => "duration_elapsed",
            StopReason::Signal(_) => "signal",
            StopReason::Controller(_) => "controller_error",
            StopReason::QpFailed(_) => "qp_failed",
            StopReason::LimitWouldBeCrossed { .. } => "limit_would_be_crossed",
            StopReason::CommandNotFinite { .. } => "command_not_finite",
            StopReason::CommandNotFollowable { .. } => "command_not_followable",
            StopReason::JointFault => "joint_fault",
        }
    }
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StopReason::HumanStale { age } => write!(
                f,
                "the human stream went stale (no new sample for {:.0} ms)",
                age * 1000.0
            ),
            StopReason::InputEnded => write!(f, "the input file ended"),
            StopReason::DurationElapsed => write!(f, "the requested duration elapsed"),
            StopReason::Signal(s) => write!(f, "signal {s} ({})", signals::name(*s)),
            StopReason::Controller(e) => write!(f, "the controller failed: {e}"),
            StopReason::QpFailed(s) => write!(f, "the QP failed ({s:?}); safe command"),
            StopReason::LimitWouldBeCrossed { joint, value } => write!(
                f,
                "the controller's command {value} rad for joint {joint} would cross its position limit"
            ),
            StopReason::CommandNotFinite { joint } => {
                write!(
                    f,
                    "the controller's command for joint {joint} is not finite"
                )
            }
            StopReason::CommandNotFollowable { joint, deviation } => write!(
                f,
                "the controller's command for joint {joint} is {deviation:.3} rad beyond what the velocity/acceleration limits allow"
            ),
            StopReason::JointFault => write!(f, "the joint interface reported a fault"),
        }
    }
}

/// The cosine move between two poses (see the [module docs](self)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MovePlan {
    /// From.
    pub from: [f64; NQ],
    /// To.
    pub to: [f64; NQ],
    /// Duration (s).
    pub duration: f64,
}

impl MovePlan {
    /// The slowest-joint synchronised move from `from` to `to`.
    pub fn new(
        from: &[f64; NQ],
        to: &[f64; NQ],
        limits: &SafetyLimits,
        fraction: f64,
        min_time: f64,
    ) -> Self {
        let mut t = min_time.max(0.0);
        for j in 0..NQ {
            let d = (to[j] - from[j]).abs();
            let l = &limits.joints[j];
            let tv = std::f64::consts::PI * d / (2.0 * fraction * l.velocity);
            let ta = std::f64::consts::PI * (d / (2.0 * fraction * l.acceleration)).sqrt();
            t = t.max(tv).max(ta);
        }
        MovePlan {
            from: *from,
            to: *to,
            duration: t,
        }
    }

    /// The pose at `t` seconds into the move.
    pub fn at(&self, t: f64) -> [f64; NQ] {
        if self.duration <= 0.0 || t >= self.duration {
            return self.to;
        }
        let u = (t / self.duration).max(0.0);
        let s = 0.5 * (1.0 - (std::f64::consts::PI * u).cos());
        let mut q = self.from;
        for (q, to) in q.iter_mut().zip(&self.to) {
            *q += (to - *q) * s;
        }
        q
    }
}

/// The human input of one tick.
#[derive(Clone, Copy, Debug)]
pub struct HumanInput<'a> {
    /// The newest sample (`None` before the first).
    pub sample: Option<&'a HumanSample>,
    /// Whether it is new this tick.
    pub new: bool,
    /// Time since the newest sample arrived (s; infinite before the first).
    pub age: f64,
    /// Whether the newest sample is the input's last (a file input at its
    /// end): the controller then finishes the walk on both feet
    /// (`Controller::finish`).
    pub last: bool,
}

/// What one tick decided.
#[derive(Clone, Copy, Debug)]
pub struct TickOutcome {
    /// The command for the joint interface (within every limit).
    pub q_cmd: [f64; NQ],
    /// The phase this tick ran in.
    pub phase: Phase,
    /// The controller's output, when it ran.
    pub controller: Option<Output>,
    /// What the shaper changed.
    pub shaped: Shaped,
    /// A strike of the robot's foot (tracker contact began) this tick,
    /// per side (right, left).
    pub strikes: [bool; 2],
}

/// Counters of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct SupervisorCounts {
    /// Ticks per phase (order of [`Phase`]).
    pub phase_ticks: [u64; 5],
    /// Ticks on which the shaper changed the command.
    pub shaped_ticks: u64,
    /// ... of which by the velocity limit.
    pub velocity_clamped_ticks: u64,
    /// ... by the acceleration limit.
    pub acceleration_clamped_ticks: u64,
    /// ... by the position limits.
    pub position_clamped_ticks: u64,
    /// Largest shaped-vs-controller difference seen (rad).
    pub max_deviation: f64,
    /// Human samples the controller rejected (NaN, time going back, ...).
    pub human_rejected: u64,
    /// Strikes per side while imitating (right, left).
    pub steps: [u32; 2],
}

/// The lifecycle state machine (see the [module docs](self)). No I/O, no
/// allocation: the runner calls [`Supervisor::tick`] once per period.
pub struct Supervisor {
    params: LifecycleParams,
    shaper: CommandShaper,
    plan: MovePlan,
    start: [f64; NQ],
    phase: Phase,
    phase_since: f64,
    reason: Option<StopReason>,
    stance: StanceEstimator,
    double_since: Option<f64>,
    contact_prev: [bool; 2],
    counts: SupervisorCounts,
    /// Since when the walk finishes after a stale stream, and the stream's
    /// age then (s).
    finishing: Option<(f64, f64)>,
    /// Times (s) the phases were entered: start pose reached, imitation
    /// began, stop began, stopped.
    pub times: PhaseTimes,
}

/// When the phases began (s since the start of the run).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct PhaseTimes {
    /// The start pose was reached.
    pub at_start: Option<f64>,
    /// Imitation began.
    pub imitating: Option<f64>,
    /// The stream went stale while imitating and the walk began to finish.
    pub finishing: Option<f64>,
    /// The human time at which imitation began.
    pub imitating_human_time: Option<f64>,
    /// Stopping began.
    pub stopping: Option<f64>,
    /// At rest.
    pub stopped: Option<f64>,
}

/// Why a supervisor could not be made.
#[derive(Debug)]
pub enum SupervisorError {
    /// Limits, period or measured pose.
    Safety(SafetyError),
    /// A lifecycle setting.
    Params(String),
    /// The stance estimator.
    Stance(String),
}

impl std::fmt::Display for SupervisorError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SupervisorError::Safety(e) => write!(f, "{e}"),
            SupervisorError::Params(m) => write!(f, "lifecycle: {m}"),
            SupervisorError::Stance(m) => write!(f, "stance estimator: {m}"),
        }
    }
}

impl std::error::Error for SupervisorError {}

impl Supervisor {
    /// A supervisor for a robot measured at `q_measured`, to be moved to
    /// `start` (the controller's initial pose), ticking every `dt`.
    pub fn new(
        params: LifecycleParams,
        limits: SafetyLimits,
        dt: f64,
        q_measured: &[f64; NQ],
        start: &[f64; NQ],
    ) -> Result<Self, SupervisorError> {
        params.validate().map_err(SupervisorError::Params)?;
        let shaper = CommandShaper::new(limits, dt, q_measured).map_err(SupervisorError::Safety)?;
        if let Some(joint) = start.iter().position(|v| !v.is_finite()) {
            return Err(SupervisorError::Safety(SafetyError::NotFinite { joint }));
        }
        // the start pose itself must lie within the limits
        for (joint, (&q, l)) in start.iter().zip(limits.joints.iter()).enumerate() {
            if q < l.lower || q > l.upper {
                return Err(SupervisorError::Params(format!(
                    "start pose {q} rad of joint {joint} is outside [{}, {}]",
                    l.lower, l.upper
                )));
            }
        }
        let from = q_measured.map(|q| q);
        let mut from_clamped = from;
        for (q, l) in from_clamped.iter_mut().zip(limits.joints.iter()) {
            *q = q.clamp(l.lower, l.upper);
        }
        let plan = MovePlan::new(
            &from_clamped,
            start,
            &limits,
            params.move_fraction,
            params.min_move_time,
        );
        let stance = StanceEstimator::new(&StanceParams::DEFAULT)
            .map_err(|e| SupervisorError::Stance(format!("{e:?}")))?;
        Ok(Supervisor {
            params,
            shaper,
            plan,
            start: *start,
            phase: Phase::MovingToStart,
            phase_since: 0.0,
            reason: None,
            stance,
            double_since: None,
            contact_prev: [true; 2],
            finishing: None,
            counts: SupervisorCounts::default(),
            times: PhaseTimes::default(),
        })
    }

    /// The phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Why the run stops (once it does).
    pub fn reason(&self) -> Option<StopReason> {
        self.reason
    }

    /// The counters.
    pub fn counts(&self) -> &SupervisorCounts {
        &self.counts
    }

    /// The move to the start pose.
    pub fn plan(&self) -> &MovePlan {
        &self.plan
    }

    /// The shaper (its state is the last command).
    pub fn shaper(&self) -> &CommandShaper {
        &self.shaper
    }

    /// Asks for a stop (the first reason is kept). Ignored once stopping.
    pub fn request_stop(&mut self, t: f64, reason: StopReason) {
        if self.reason.is_none() {
            self.reason = Some(reason);
        }
        if matches!(self.phase, Phase::Stopping | Phase::Stopped) {
            return;
        }
        self.enter(Phase::Stopping, t);
    }

    fn enter(&mut self, phase: Phase, t: f64) {
        self.phase = phase;
        self.phase_since = t;
        match phase {
            Phase::WaitingForDoubleSupport => self.times.at_start = Some(t),
            Phase::Imitating => self.times.imitating = Some(t),
            Phase::Stopping => self.times.stopping = Some(t),
            Phase::Stopped => self.times.stopped = Some(t),
            Phase::MovingToStart => {}
        }
    }

    fn shape(&mut self, target: &[f64; NQ]) -> ([f64; NQ], Shaped) {
        let (q, s) = self.shaper.step(target);
        self.count_shaped(&s);
        (q, s)
    }

    fn count_shaped(&mut self, s: &Shaped) {
        if s.any() {
            self.counts.shaped_ticks += 1;
        }
        if s.velocity != 0 {
            self.counts.velocity_clamped_ticks += 1;
        }
        if s.acceleration != 0 {
            self.counts.acceleration_clamped_ticks += 1;
        }
        if s.position != 0 {
            self.counts.position_clamped_ticks += 1;
        }
    }

    /// One tick at `t` seconds since the start of the run.
    pub fn tick(
        &mut self,
        t: f64,
        human: HumanInput<'_>,
        m: &Measurement,
        controller: &mut impl Stepper,
    ) -> TickOutcome {
        let phase = self.phase;
        if let Some(c) = self.counts.phase_ticks.get_mut(phase.code() as usize) {
            *c += 1;
        }
        // The stance of the person, from every new sample before imitation.
        if human.new
            && matches!(phase, Phase::MovingToStart | Phase::WaitingForDoubleSupport)
            && let Some(s) = human.sample
        {
            // An estimator error (a queue overflow on odd input) restarts it.
            if self.stance.push(s, |_| {}).is_err()
                && let Ok(e) = StanceEstimator::new(&StanceParams::DEFAULT)
            {
                self.stance = e;
                self.double_since = None;
            }
            let double = self.stance.state().is_some_and(|st| st.is_double());
            self.double_since = match (double, self.double_since) {
                (true, None) => Some(s.time),
                (true, Some(since)) => Some(since),
                (false, _) => None,
            };
        }
        let mut out = TickOutcome {
            q_cmd: *self.shaper.q(),
            phase,
            controller: None,
            shaped: Shaped::default(),
            strikes: [false; 2],
        };
        match phase {
            Phase::MovingToStart => {
                let target = self.plan.at(t - self.phase_since);
                let (q, s) = self.shape(&target);
                out.q_cmd = q;
                out.shaped = s;
                let done = t - self.phase_since >= self.plan.duration
                    && self.shaper.at_rest()
                    && q == self.start;
                if done {
                    self.enter(Phase::WaitingForDoubleSupport, t);
                }
            }
            Phase::WaitingForDoubleSupport => {
                let (q, s) = self.shape(&self.start.clone());
                out.q_cmd = q;
                out.shaped = s;
                if let (Some(since), Some(sample)) = (self.double_since, human.sample)
                    && sample.time - since >= self.params.double_support_hold
                    && human.age < self.params.stale_after
                {
                    self.times.imitating_human_time = Some(sample.time);
                    self.enter(Phase::Imitating, t);
                }
            }
            Phase::Imitating => {
                let stale = human.age > self.params.stale_after || human.sample.is_none();
                if stale && self.finishing.is_none() {
                    if self.params.stale_finish > 0.0 && human.sample.is_some() {
                        // finish the walk on the last sample (module docs)
                        if let Err(e) = controller.finish() {
                            self.request_stop(t, StopReason::Controller(e));
                            return self.stop_tick(t, out);
                        }
                        self.finishing = Some((t, human.age));
                        self.times.finishing = Some(t);
                    } else {
                        self.request_stop(t, StopReason::HumanStale { age: human.age });
                        return self.stop_tick(t, out);
                    }
                }
                if let Some((since, age)) = self.finishing
                    && t - since >= self.params.stale_finish
                {
                    self.request_stop(t, StopReason::HumanStale { age });
                    return self.stop_tick(t, out);
                }
                let Some(sample) = human.sample else {
                    self.request_stop(t, StopReason::HumanStale { age: human.age });
                    return self.stop_tick(t, out);
                };
                let o = match controller.step(sample, m) {
                    Ok(o) => o,
                    Err(e) => {
                        self.request_stop(t, StopReason::Controller(e));
                        return self.stop_tick(t, out);
                    }
                };
                if controller.input_rejected() {
                    self.counts.human_rejected += 1;
                }
                if human.last
                    && let Err(e) = controller.finish()
                {
                    self.request_stop(t, StopReason::Controller(e));
                    return self.stop_tick(t, out);
                }
                out.controller = Some(o);
                if let Some(r) = &o.report {
                    if r.fallback && self.params.stop_on_qp_fallback {
                        self.request_stop(t, StopReason::QpFailed(r.status));
                        return self.stop_tick(t, out);
                    }
                    let contact = r.phases.map(|p| p == FootPhase::Contact);
                    for (i, (&c, &before)) in contact.iter().zip(&self.contact_prev).enumerate() {
                        if c && !before {
                            self.counts.steps[i] += 1;
                            out.strikes[i] = true;
                        }
                    }
                    self.contact_prev = contact;
                }
                for (joint, (&v, l)) in o
                    .q_cmd
                    .iter()
                    .zip(self.shaper.limits().joints.iter())
                    .enumerate()
                {
                    if !v.is_finite() {
                        self.request_stop(t, StopReason::CommandNotFinite { joint });
                        return self.stop_tick(t, out);
                    }
                    if v < l.lower - 1e-9 || v > l.upper + 1e-9 {
                        self.request_stop(t, StopReason::LimitWouldBeCrossed { joint, value: v });
                        return self.stop_tick(t, out);
                    }
                }
                let (q, s) = self.shape(&o.q_cmd);
                out.q_cmd = q;
                out.shaped = s;
                if s.any() && self.params.feed_back_shaped {
                    controller.commanded(&q);
                }
                for (joint, (&qs, &qc)) in q.iter().zip(&o.q_cmd).enumerate() {
                    let d = (qs - qc).abs();
                    self.counts.max_deviation = self.counts.max_deviation.max(d);
                    if d > self.params.max_deviation {
                        self.request_stop(
                            t,
                            StopReason::CommandNotFollowable {
                                joint,
                                deviation: d,
                            },
                        );
                        break;
                    }
                }
            }
            Phase::Stopping => return self.stop_tick(t, out),
            Phase::Stopped => {
                out.q_cmd = *self.shaper.q();
            }
        }
        out
    }

    /// Which feet (right, left) the controller had in contact on its last
    /// tick with a report (both before any).
    pub fn feet_in_contact(&self) -> [bool; 2] {
        self.contact_prev
    }

    /// A braking tick (the first one may be the tick a stop was requested in).
    fn stop_tick(&mut self, t: f64, mut out: TickOutcome) -> TickOutcome {
        out.q_cmd = self.shaper.brake();
        out.shaped = Shaped::default();
        if self.shaper.at_rest() && self.phase == Phase::Stopping {
            self.enter(Phase::Stopped, t);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::safety::DEFAULT_ACCELERATION;

    #[test]
    fn the_move_respects_its_fraction_of_the_limits() {
        let l = SafetyLimits::from_model(DEFAULT_ACCELERATION).unwrap();
        let mut a = [0.0; NQ];
        let mut b = [0.0; NQ];
        for j in 0..NQ {
            a[j] = l.joints[j].lower;
            b[j] = l.joints[j].upper;
        }
        let p = MovePlan::new(&a, &b, &l, 0.3, 0.5);
        let dt = 1e-3;
        let n = (p.duration / dt).ceil() as usize + 2;
        let mut prev = p.at(0.0);
        let mut prev_v = [0.0; NQ];
        for k in 1..n {
            let q = p.at(k as f64 * dt);
            for j in 0..NQ {
                let v = (q[j] - prev[j]) / dt;
                assert!(v.abs() <= 0.3 * l.joints[j].velocity * 1.001);
                assert!((v - prev_v[j]).abs() / dt <= 0.3 * l.joints[j].acceleration * 1.01);
                prev_v[j] = v;
            }
            prev = q;
        }
        assert_eq!(p.at(p.duration), b);
    }
}
