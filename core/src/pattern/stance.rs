//! # Stance estimation (\[P\] III-B, Fig. 4)
//!
//! A foot supports the body when its speed stays below a threshold for a
//! minimum time (\[P\] after \[8\]). Per foot, the speed is
//!
//! ```text
//!   s = min( |v_ankle| , |v_ball| )
//! ```
//!
//! (the ankle joint centre stops first at heel strike; the ball of the foot
//! stays put through heel-off until toe-off), from the source's velocities
//! when it gives them, else from differences of consecutive positions
//! (dated at the middle of their interval); never from positions alone.
//! The speed is smoothed by a centred moving average over
//! [`StanceParams::speed_window`], and over at least
//! [`StanceParams::difference_window`] when it comes from differences
//! (zero lag, at the price of half a window of latency). The support condition `C` of a foot then has
//! hysteresis and minimum times:
//!
//! ```text
//!   C: false → true   when s < v_on and the foot is not up  for at least t_on
//!   C: true  → false  when s > v_off or the foot is up       for at least t_off
//! ```
//!
//! where *up* means the ankle and the ball are both at least
//! [`StanceParams::h_off`] above their lowest point of the foot's last
//! support (the floor is taken as level between two supports of a foot).
//! Speed alone dates a slow foot's lift-off late: at 0.44 m/s (the
//! built-in walk's default, and \[P\]'s subject) the swinging foot stays
//! under `v_off` for 160 ms after toe off, and a slow swing dips under
//! `v_on` in mid-air.
//!
//! and the change is dated at the threshold crossing (linear interpolation
//! between the two samples around it), not when it is confirmed: a *strike*
//! is the start of a foot's support, a *foot-off* its end.
//!
//! The finite state machine of Fig. 4 runs on the two conditions `C_r`,
//! `C_l`. The double-support states are named by their *new* support foot:
//! `DSL` is the double support after the left foot struck (coming from `RS`,
//! going to `LS` when the right foot lifts), `DSR` the mirror:
//!
//! ```text
//!   LS  --C_r-->  DSR  --~C_l-->  RS  --C_l-->  DSL  --~C_r-->  LS
//!   DSR --~C_r (and C_l)--> LS   (the right foot touched and lifted again)
//!   DSL --~C_l (and C_r)--> RS
//! ```
//!
//! In single support the support foot's own condition is not used (a
//! support foot that rolls onto its toes stays the support foot until the
//! other one lands). The state at the first sample is `LS`/`RS` when one
//! foot supports, and when both do the double support whose new support
//! foot is the one in front. Events are processed in time order: one foot's
//! change is applied only once the other foot's condition is settled up to
//! that time.
use super::ring::Ring;
use crate::human::{HumanSample, VelocitySource};
use crate::model::Side;

/// The four stance states of \[P\] Fig. 4.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Stance {
    /// Left single support (right foot swinging).
    Ls,
    /// Right single support (left foot swinging).
    Rs,
    /// Double support, left foot the new support (after a left strike).
    Dsl,
    /// Double support, right foot the new support (after a right strike).
    Dsr,
}

impl Stance {
    /// `"LS"`, `"RS"`, `"DSL"` or `"DSR"`.
    pub const fn label(self) -> &'static str {
        match self {
            Stance::Ls => "LS",
            Stance::Rs => "RS",
            Stance::Dsl => "DSL",
            Stance::Dsr => "DSR",
        }
    }

    /// Whether both feet support.
    pub const fn is_double(self) -> bool {
        matches!(self, Stance::Dsl | Stance::Dsr)
    }

    /// The support foot of a single support, the new support foot of a
    /// double support.
    pub const fn support(self) -> Side {
        match self {
            Stance::Ls | Stance::Dsl => Side::Left,
            Stance::Rs | Stance::Dsr => Side::Right,
        }
    }

    /// The swinging foot of a single support.
    pub const fn swing(self) -> Option<Side> {
        match self {
            Stance::Ls => Some(Side::Right),
            Stance::Rs => Some(Side::Left),
            _ => None,
        }
    }
}

/// Parameters of the support conditions (see the [module docs](self)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StanceParams {
    /// `v_on` (m/s): below it a foot starts to support.
    pub v_on: f64,
    /// `t_on` (s): how long the speed must stay below `v_on`.
    pub t_on: f64,
    /// `v_off` (m/s, ≥ `v_on`): above it a foot stops supporting.
    pub v_off: f64,
    /// `t_off` (s): how long the speed must stay above `v_off`.
    pub t_off: f64,
    /// `h_off` (m): a supporting foot whose ankle and ball are both this
    /// much above their lowest point of the support is off the ground too
    /// (for `t_off`), whatever its speed. A slow swing foot stays under
    /// `v_off` long after toe-off: on the built-in walk's closing step the
    /// ball was 7 cm up before the speed reached 0.8 m/s, and the single
    /// support the robot got was 0.21 s of a 0.55 s swing.
    pub h_off: f64,
    /// Width (s) of the centred moving average of the speed (0: none).
    pub speed_window: f64,
    /// Width (s) of the centred moving average applied at least when the
    /// speed comes from differences of positions (no velocities in the
    /// source, or backward differences).
    pub difference_window: f64,
}

impl StanceParams {
    /// Defaults tuned on the recordings in `shared/mocap`: `v_on` =
    /// 0.65 m/s, `t_on` = 80 ms, `v_off` = 0.8 m/s, `t_off` = 50 ms, no
    /// extra smoothing of velocities given by the source (the recordings'
    /// are already filtered; Xsens velocities are measured), a 0.1 s
    /// centred average of speeds from differences. On the C3D gait-lab walk every
    /// foot-strike event is matched within 43 ms (the lab's left strikes sit
    /// at a higher foot speed than its right ones: detections are up to
    /// 42 ms late on the left and 43 ms early on the right); white noise of
    /// 0.05 m/s per velocity component moves no strike by more than 17 ms
    /// on any recording.
    ///
    /// The stance speed `min(|v_ankle|, |v_ball|)` stays below 0.35 m/s in
    /// these walks and the swing speed above 1 m/s except within ~50 ms of
    /// contact, so the thresholds sit well clear of noise of 0.05 m/s per
    /// component. `h_off` = 2.5 cm: on the C3D walk it moves no foot-off
    /// by more than 24 ms (the worst stays at 55 ms early; 2 cm gives
    /// 64 ms), on the BVH walks the double supports change by under 5 ms
    /// on average; on the built-in walk the foot-offs come 100 ms after
    /// the generator's toe offs instead of 158 ms (130 and 318 ms on the
    /// first and closing steps).
    pub const DEFAULT: StanceParams = StanceParams {
        v_on: 0.65,
        t_on: 0.08,
        v_off: 0.8,
        t_off: 0.05,
        h_off: 0.025,
        speed_window: 0.0,
        difference_window: 0.1,
    };

    fn check(&self) -> Result<(), (&'static str, f64)> {
        crate::param::positive(&[
            ("v_on", self.v_on),
            ("v_off", self.v_off),
            ("h_off", self.h_off),
        ])?;
        crate::param::nonnegative(&[
            ("t_on", self.t_on),
            ("t_off", self.t_off),
            ("speed_window", self.speed_window),
            ("difference_window", self.difference_window),
        ])?;
        if self.v_off < self.v_on {
            return Err(("v_off (must be >= v_on)", self.v_off));
        }
        if self.speed_window > MAX_WINDOW_S {
            return Err(("speed_window (at most 0.2 s)", self.speed_window));
        }
        if self.difference_window > MAX_WINDOW_S {
            return Err(("difference_window (at most 0.2 s)", self.difference_window));
        }
        Ok(())
    }
}

impl Default for StanceParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

const MAX_WINDOW_S: f64 = 0.2;
/// Samples kept for the centred average (0.2 s at up to 320 Hz).
const WINDOW_CAP: usize = 64;

/// A change of one foot's support condition.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootEvent {
    /// Which foot.
    pub side: Side,
    /// `true`: the foot starts supporting (strike); `false`: foot-off.
    pub on: bool,
    /// When (s, source clock): the threshold crossing.
    pub time: f64,
}

/// The support condition of one foot.
#[derive(Clone, Copy, Debug)]
pub struct FootDetector {
    side: Side,
    /// Raw (time, speed, [ankle, ball] height) samples waiting for the
    /// centred average.
    window: Ring<(f64, f64, [f64; 2]), WINDOW_CAP>,
    /// The lowest ankle and ball heights of the current (or, in the air,
    /// the last) support.
    low: Option<[f64; 2]>,
    /// Last processed (time, smoothed speed).
    last: Option<(f64, f64)>,
    /// First processed sample time.
    first: Option<f64>,
    /// Settled condition (None: not yet known).
    value: Option<bool>,
    /// Start of a pending crossing.
    candidate: Option<f64>,
    /// While the condition is unknown: the side of the band of the current run.
    init_side: Option<bool>,
    /// Previous positions for differencing when the source gives no velocity.
    prev_pos: Option<(f64, [f64; 3], [f64; 3])>,
}

impl FootDetector {
    /// A detector for `side`.
    pub const fn new(side: Side) -> Self {
        FootDetector {
            side,
            window: Ring::new((0.0, 0.0, [0.0; 2])),
            low: None,
            last: None,
            first: None,
            value: None,
            candidate: None,
            init_side: None,
            prev_pos: None,
        }
    }

    /// The settled condition (None until known).
    pub fn value(&self) -> Option<bool> {
        self.value
    }

    /// Up to when the condition is settled: `None` while it is unknown.
    pub fn settled_until(&self) -> Option<f64> {
        self.value?;
        match self.candidate {
            Some(c) => Some(c),
            None => self.last.map(|l| l.0),
        }
    }

    /// The raw speed of this foot in `s` (or from differences with the
    /// previous sample when the source gives no velocities).
    fn raw_speed(&mut self, s: &HumanSample) -> Option<(f64, f64, bool, [f64; 2])> {
        let i = self.side.index();
        let (foot, toe) = (s.feet.get(i)?, s.toes.get(i)?);
        let height = [foot.position[2], toe.position[2]];
        let norm = |v: &[f64; 3]| libm::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        let out = match s.velocity_source {
            VelocitySource::Measured | VelocitySource::CentralDifference => {
                Some((s.time, norm(&foot.velocity).min(norm(&toe.velocity)), false))
            }
            // A backward difference belongs to the middle of its interval;
            // it is noisy, so it is filtered.
            VelocitySource::BackwardDifference => {
                let t = self
                    .prev_pos
                    .map_or(s.time, |(t0, _, _)| 0.5 * (t0 + s.time));
                Some((t, norm(&foot.velocity).min(norm(&toe.velocity)), true))
            }
            VelocitySource::Unknown => match self.prev_pos {
                Some((t0, pf, pt)) if s.time > t0 => {
                    let dt = s.time - t0;
                    let d = |a: &[f64; 3], b: &[f64; 3]| {
                        [(a[0] - b[0]) / dt, (a[1] - b[1]) / dt, (a[2] - b[2]) / dt]
                    };
                    Some((
                        0.5 * (t0 + s.time),
                        norm(&d(&foot.position, &pf)).min(norm(&d(&toe.position, &pt))),
                        true,
                    ))
                }
                _ => None,
            },
        };
        self.prev_pos = Some((s.time, foot.position, toe.position));
        out.map(|(t, v, d)| (t, v, d, height))
    }

    /// Feeds one sample; returns the change it settles, if any.
    pub fn push(&mut self, s: &HumanSample, p: &StanceParams) -> Option<FootEvent> {
        let (t, speed, differenced, height) = self.raw_speed(s)?;
        if !speed.is_finite() {
            return None;
        }
        let window = if differenced {
            p.speed_window.max(p.difference_window)
        } else {
            p.speed_window
        };
        let half = 0.5 * window;
        if half <= 0.0 {
            return self.process(t, speed, height, p);
        }
        if self.window.is_full() {
            self.window.pop_front();
        }
        // Cannot fail: one slot was just freed if needed.
        let _ = self.window.push((t, speed, height));
        // Process the oldest unprocessed sample whose window is complete.
        let done = self.last.map(|l| l.0);
        let mut out = None;
        let n = self.window.len();
        for k in 0..n {
            let Some(&(tc, _, hc)) = self.window.get(k) else {
                break;
            };
            if done.is_some_and(|d| tc <= d) {
                continue;
            }
            if t < tc + half {
                break;
            }
            let (mut sum, mut cnt) = (0.0, 0.0);
            for j in 0..n {
                if let Some(&(tj, vj, _)) = self.window.get(j)
                    && (tj - tc).abs() <= half + 1e-9
                {
                    sum += vj;
                    cnt += 1.0;
                }
            }
            if cnt > 0.0
                && let Some(e) = self.process(tc, sum / cnt, hc, p)
            {
                out = Some(e);
            }
        }
        // Drop samples older than any future centre's window.
        while let Some(&(t0, _, _)) = self.window.get(0) {
            if self.last.is_some_and(|l| t0 < l.0 - half - 1e-9) {
                self.window.pop_front();
            } else {
                break;
            }
        }
        out
    }

    /// The hysteresis with minimum times on the smoothed speed.
    fn process(&mut self, t: f64, s: f64, h: [f64; 2], p: &StanceParams) -> Option<FootEvent> {
        if self.last.is_some_and(|l| t <= l.0) {
            return None;
        }
        let prev = self.last;
        self.last = Some((t, s));
        let first = *self.first.get_or_insert(t);
        match self.value {
            None => {
                // Initial condition: a run on one side of the band, long
                // enough; it is the condition at the first sample.
                let side = if s < p.v_on {
                    Some(true)
                } else if s > p.v_off {
                    Some(false)
                } else {
                    None
                };
                match side {
                    None => {
                        self.init_side = None;
                        self.candidate = None;
                    }
                    Some(on) => {
                        if self.init_side != Some(on) {
                            self.init_side = Some(on);
                            self.candidate = Some(if self.candidate.is_none() && t == first {
                                first
                            } else {
                                t
                            });
                        }
                        let since = self.candidate.unwrap_or(t);
                        let need = if on { p.t_on } else { p.t_off };
                        if t - since >= need - 1e-9 {
                            self.value = Some(on);
                            self.candidate = None;
                            self.init_side = None;
                        }
                    }
                }
                None
            }
            Some(v) => {
                let raised = |low: [f64; 2]| (h[0] - low[0]).min(h[1] - low[1]) >= p.h_off;
                let (thr, crossing, need) = if v {
                    let low = match self.low {
                        Some(l) => [l[0].min(h[0]), l[1].min(h[1])],
                        None => h,
                    };
                    self.low = Some(low);
                    (p.v_off, s > p.v_off || raised(low), p.t_off)
                } else {
                    // a slow foot still up in the air is no strike
                    let up = self.low.is_some_and(raised);
                    (p.v_on, s < p.v_on && !up, p.t_on)
                };
                if !crossing {
                    self.candidate = None;
                    return None;
                }
                let tc = match self.candidate {
                    Some(c) => c,
                    None => {
                        let c = match prev {
                            Some((tp, sp)) if (sp - thr) * (s - thr) < 0.0 && tp < t => {
                                tp + (sp - thr) / (sp - s) * (t - tp)
                            }
                            _ => t,
                        };
                        self.candidate = Some(c);
                        c
                    }
                };
                if t - tc >= need - 1e-9 {
                    self.value = Some(!v);
                    self.candidate = None;
                    if !v {
                        // a new support: its own lowest point from here
                        self.low = None;
                    }
                    return Some(FootEvent {
                        side: self.side,
                        on: !v,
                        time: tc,
                    });
                }
                None
            }
        }
    }

    /// Time of the first sample processed.
    pub fn first_time(&self) -> Option<f64> {
        self.first
    }
}

/// A stance change decided by the state machine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StanceChange {
    /// The new state.
    pub state: Stance,
    /// When it begins (s, source clock).
    pub time: f64,
    /// The foot whose strike caused it (`LS → DSR`, `RS → DSL`, or the first
    /// landing after no support), if any.
    pub strike: Option<Side>,
    /// Whether this is the initial state (at the first sample).
    pub initial: bool,
}

/// Why the stance estimator failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StanceError {
    /// A parameter is out of range.
    BadParameter {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// More unprocessed foot events than the queue holds (the other foot's
    /// condition stayed unsettled for too long).
    QueueFull {
        /// Foot whose queue is full.
        side: Side,
    },
}

const QUEUE: usize = 8;

/// Both feet's detectors and the state machine of Fig. 4.
#[derive(Clone, Copy, Debug)]
pub struct StanceEstimator {
    params: StanceParams,
    feet: [FootDetector; 2],
    queue: [Ring<FootEvent, QUEUE>; 2],
    /// Condition per foot as seen by the FSM.
    cond: [Option<bool>; 2],
    state: Option<Stance>,
    /// Whether the left foot was ahead at the first sample.
    left_ahead: bool,
    first_time: Option<f64>,
}

impl StanceEstimator {
    /// An estimator with `params`.
    pub fn new(params: &StanceParams) -> Result<Self, StanceError> {
        params
            .check()
            .map_err(|(name, value)| StanceError::BadParameter { name, value })?;
        Ok(StanceEstimator {
            params: *params,
            feet: [
                FootDetector::new(Side::Right),
                FootDetector::new(Side::Left),
            ],
            queue: [Ring::new(EMPTY_EVENT), Ring::new(EMPTY_EVENT)],
            cond: [None; 2],
            state: None,
            left_ahead: false,
            first_time: None,
        })
    }

    /// The current state, once known.
    pub fn state(&self) -> Option<Stance> {
        self.state
    }

    /// The parameters.
    pub fn params(&self) -> &StanceParams {
        &self.params
    }

    /// Feeds one source sample; calls `emit` for every stance change now
    /// settled, in time order.
    pub fn push(
        &mut self,
        s: &HumanSample,
        mut emit: impl FnMut(StanceChange),
    ) -> Result<(), StanceError> {
        if self.first_time.is_none() {
            self.first_time = Some(s.time);
            // Which foot is ahead along the pelvis heading.
            let q = s.segment(crate::human::Segment::Pelvis).orientation;
            let m = crate::human::rot::quat_to_mat(q);
            let fwd = [m[0][0], m[1][0]];
            let d = [
                s.feet[1].position[0] - s.feet[0].position[0],
                s.feet[1].position[1] - s.feet[0].position[1],
            ];
            self.left_ahead = fwd[0] * d[0] + fwd[1] * d[1] > 0.0;
        }
        for (foot, queue) in self.feet.iter_mut().zip(self.queue.iter_mut()) {
            if let Some(e) = foot.push(s, &self.params) {
                queue
                    .push(e)
                    .map_err(|_| StanceError::QueueFull { side: e.side })?;
            }
        }
        self.drain(&mut emit);
        Ok(())
    }

    fn drain(&mut self, emit: &mut impl FnMut(StanceChange)) {
        // Initial state once both initial conditions are known.
        if self.state.is_none() && self.cond == [None, None] {
            let (Some(r), Some(l)) = (self.feet[0].value, self.feet[1].value) else {
                return;
            };
            // The detectors' values may already include queued changes:
            // the initial values are those before the first queued event.
            let init = |v: bool, q: &Ring<FootEvent, QUEUE>| match q.get(0) {
                Some(e) => !e.on,
                None => v,
            };
            let r0 = init(r, &self.queue[0]);
            let l0 = init(l, &self.queue[1]);
            self.cond = [Some(r0), Some(l0)];
            let t0 = self.first_time.unwrap_or(0.0);
            let st = match (r0, l0) {
                (true, true) => Some(if self.left_ahead {
                    Stance::Dsl
                } else {
                    Stance::Dsr
                }),
                (true, false) => Some(Stance::Rs),
                (false, true) => Some(Stance::Ls),
                (false, false) => None,
            };
            if let Some(st) = st {
                self.state = Some(st);
                emit(StanceChange {
                    state: st,
                    time: t0,
                    strike: None,
                    initial: true,
                });
            }
        }
        if self.cond.iter().any(|c| c.is_none()) {
            return;
        }
        loop {
            // Earliest queued event whose other foot is settled up to it.
            let mut pick: Option<usize> = None;
            for k in 0..2 {
                let Some(e) = self.queue[k].get(0) else {
                    continue;
                };
                let other = 1 - k;
                let other_settled = self.feet[other]
                    .settled_until()
                    .is_some_and(|u| u >= e.time);
                let other_earlier = self.queue[other].get(0).is_some_and(|o| o.time < e.time);
                if other_settled && !other_earlier {
                    pick = Some(k);
                    break;
                }
            }
            let Some(k) = pick else { break };
            let Some(e) = self.queue[k].pop_front() else {
                break;
            };
            self.cond[k] = Some(e.on);
            let (r, l) = (self.cond[0] == Some(true), self.cond[1] == Some(true));
            // At most two transitions per event (e.g. RS --C_l--> DSL
            // --~C_r--> LS when the right foot lifted before the left one
            // landed: a double support of zero length).
            for _ in 0..2 {
                let next = match self.state {
                    Some(Stance::Ls) if r => Some((Stance::Dsr, Some(Side::Right))),
                    Some(Stance::Rs) if l => Some((Stance::Dsl, Some(Side::Left))),
                    Some(Stance::Dsr | Stance::Dsl) if r && !l => Some((Stance::Rs, None)),
                    Some(Stance::Dsr | Stance::Dsl) if l && !r => Some((Stance::Ls, None)),
                    None if r => Some((Stance::Rs, Some(Side::Right))),
                    None if l => Some((Stance::Ls, Some(Side::Left))),
                    _ => None,
                };
                match next {
                    Some((st, strike)) if Some(st) != self.state => {
                        self.state = Some(st);
                        emit(StanceChange {
                            state: st,
                            time: e.time,
                            strike,
                            initial: false,
                        });
                    }
                    _ => break,
                }
            }
        }
    }
}

const EMPTY_EVENT: FootEvent = FootEvent {
    side: Side::Right,
    on: false,
    time: 0.0,
};
