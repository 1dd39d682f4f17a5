//! The simulation runner: a recording (or the built-in human) drives the
//! whole pipeline at 1 kHz — [`Controller::step`] on a joint interface
//! (the kinematic plant by default) — and every tick is recorded for the
//! metrics, the CSV and the plots.
use crate::joint::{JointError, JointInterface};
use crate::plant::{KinematicPlant, PlantNoise};
use crate::recording::Recording;
use std::time::Instant;
use walkmimic_core::control::balance::{MIN_NORMAL_FORCE, SupportPolygon};
use walkmimic_core::control::controller::{
    Controller, ControllerError, ControllerParams, ControllerState,
};
use walkmimic_core::control::imitation::Mode;
use walkmimic_core::control::{FootPhase, Measurement, Support, ZmpSource};
use walkmimic_core::human::HumanSample;
use walkmimic_core::metrics::Metrics;
use walkmimic_core::qp::Status;
use walkmimic_core::robot::{MODEL, NQ, ROBOT};

/// How a simulation runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimOptions {
    /// Controller parameters (mode included).
    pub controller: ControllerParams,
    /// Sensor noise and delay of the kinematic plant's ZMP.
    pub noise: PlantNoise,
    /// Window around a support change left out of the steady ZMP margin (s).
    pub support_change_window: f64,
    /// Extra time after the recording's end (s; default 3: the preview
    /// delay 1.6 s, the longest closing step
    /// (`PatternParams::closing_swing` 0.4 s) and 1 s standing after it,
    /// so the delayed pattern reaches the end of the walk and the robot
    /// is seen to stand).
    pub tail: f64,
}

impl SimOptions {
    /// Defaults for `mode`.
    pub fn new(mode: Mode) -> Self {
        SimOptions {
            controller: ControllerParams::new(mode),
            noise: PlantNoise::default(),
            support_change_window: 0.02,
            tail: 3.0,
        }
    }
}

impl TickRecord {
    /// A tick at `t` before the tracker reports anything: joints at zero,
    /// both feet down and in full activation, NaN for every quantity not
    /// known, nothing solved.
    pub fn new(t: f64) -> Self {
        TickRecord {
            t,
            t_pattern: f64::NAN,
            walking: false,
            q: [0.0; NQ],
            qd: [0.0; NQ],
            knee_ref: [f64::NAN; 2],
            com: [f64::NAN; 3],
            com_ref: [f64::NAN; 2],
            zmp_ref: [f64::NAN; 2],
            zmp_measured: [f64::NAN; 2],
            zmp_command: [f64::NAN; 2],
            zmp_true: [f64::NAN; 2],
            soles: [[f64::NAN; 3]; 2],
            sole_yaw: [f64::NAN; 2],
            support_polygon: SupportPolygon::from_soles(&[]),
            h: [1.0; 2],
            contact: [true; 2],
            support: 0,
            body_rpy: [f64::NAN; 3],
            body_error: f64::NAN,
            zmp_margin: f64::NAN,
            iterations: 0,
            cascaded: false,
            fallback: false,
            relaxed: false,
            com_height_released: false,
            zmp_released: false,
            zmp_widening: 0.0,
            com_relaxed: false,
            swing_foot_relaxed: false,
            acceleration_scale: 1.0,
            loaded: [false; 2],
            tick_ns: 0,
        }
    }
}

/// One tick of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickRecord {
    /// Time (s, from the start of the run).
    pub t: f64,
    /// Delayed pattern time (s, recording clock; NaN while waiting).
    pub t_pattern: f64,
    /// Whether the controller was walking.
    pub walking: bool,
    /// Commanded joint positions.
    pub q: [f64; NQ],
    /// Commanded joint velocities.
    pub qd: [f64; NQ],
    /// Knee references (adapted, delayed human), right and left.
    pub knee_ref: [f64; 2],
    /// Reference-state COM.
    pub com: [f64; 3],
    /// Pattern COM (x, y).
    pub com_ref: [f64; 2],
    /// Reference ZMP of the pattern.
    pub zmp_ref: [f64; 2],
    /// ZMP the balance controller measured.
    pub zmp_measured: [f64; 2],
    /// Multibody ZMP of the command (what the ZMP rows bound).
    pub zmp_command: [f64; 2],
    /// The ZMP the robot reported (the plant's multibody ZMP, with its
    /// sensor noise and delay), in the robot's own world.
    pub zmp_true: [f64; 2],
    /// Sole origins (reference state).
    pub soles: [[f64; 3]; 2],
    /// Sole headings.
    pub sole_yaw: [f64; 2],
    /// Activation per foot.
    pub h: [f64; 2],
    /// Whether each foot is in contact (tracker phase).
    pub contact: [bool; 2],
    /// The support polygon of the feet in contact (the controller's, at
    /// `soles`; empty before it reports).
    pub support_polygon: SupportPolygon,
    /// Support state of the pattern (0 double, 1 right single, 2 left single).
    pub support: u8,
    /// Body roll, pitch, yaw.
    pub body_rpy: [f64; 3],
    /// Body orientation error (rad).
    pub body_error: f64,
    /// ZMP margin to the support polygon (m).
    pub zmp_margin: f64,
    /// QP iterations this tick.
    pub iterations: u32,
    /// Whether two QPs ran.
    pub cascaded: bool,
    /// Whether the safe fallback command was used.
    pub fallback: bool,
    /// Whether the QP's equalities were relaxed into costs this tick.
    pub relaxed: bool,
    /// Whether the COM-height row was lifted this tick.
    pub com_height_released: bool,
    /// Whether the ZMP rows were lifted this tick.
    pub zmp_released: bool,
    /// How far (m) the ZMP rows' edges were moved outward this tick (their
    /// margin, when it was spent).
    pub zmp_widening: f64,
    /// Whether the COM x/y rows became a cost this tick.
    pub com_relaxed: bool,
    /// Whether an airborne foot's equalities became a cost this tick.
    pub swing_foot_relaxed: bool,
    /// The factor the joint acceleration bounds were widened by this tick
    /// (1: they held; `∞`: dropped).
    pub acceleration_scale: f64,
    /// Which feet the robot's sensors find loaded (normal force above
    /// 10 N; both `false` without force sensing).
    pub loaded: [bool; 2],
    /// Time of `Controller::step` (ns).
    pub tick_ns: u64,
}

/// A run's result.
pub struct SimResult {
    /// Controller mode.
    pub mode: Mode,
    /// Every tick.
    pub ticks: Vec<TickRecord>,
    /// The accumulated metrics (walking ticks only).
    pub metrics: Metrics,
    /// QP status counts (name, count).
    pub statuses: Vec<(String, u64)>,
    /// Tick time percentiles (ns): median, p99, max.
    pub tick_ns: [u64; 3],
    /// Strikes the tracker saw (foot touchdowns), per side.
    pub steps: [u32; 2],
    /// The joint velocity limit scale used.
    pub velocity_limit_scale: f64,
    /// The step limit the pattern used ([`StepLimit::NONE`] when the
    /// human's footprints go unlimited).
    ///
    /// [`StepLimit::NONE`]: walkmimic_core::pattern::StepLimit::NONE
    pub step_limit: walkmimic_core::pattern::StepLimit,
    /// The controller's parameters as it ran (a physical robot's carry
    /// `ControllerParams::on_physical_robot`'s settings): the report states
    /// the COM advance, balance gains, ZMP offset and swing ramp from them.
    pub params: ControllerParams,
}

/// The nearest-rank `p`-quantile of `sorted` (ascending); `None` if empty.
pub(crate) fn nearest_rank<T: Copy>(sorted: &[T], p: f64) -> Option<T> {
    let n = sorted.len();
    (n > 0).then(|| sorted[((p * n as f64).ceil() as usize).clamp(1, n) - 1])
}

/// The commanded joint accelerations of a run's walking ticks (the change
/// of each commanded joint velocity over the tick).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccelerationStats {
    /// The largest over every joint and tick (rad/s²).
    pub max: f64,
    /// The 99th percentile of each tick's largest (rad/s²).
    pub p99: f64,
    /// Ticks with some joint above the limit given.
    pub over: u64,
    /// Walking ticks counted (each after a walking tick).
    pub ticks: u64,
}

impl SimResult {
    /// The commanded joint accelerations of the walking ticks, against
    /// `limit` (rad/s²). The kinematic plant integrates any command; the
    /// real-time host's command shaper ([`crate::safety`]) holds every
    /// joint to its acceleration limit, so the ticks over it are where
    /// `walkmimic run` commands differently from `walkmimic sim`.
    pub fn acceleration_stats(&self, limit: f64) -> AccelerationStats {
        let mut per_tick: Vec<f64> = Vec::with_capacity(self.ticks.len());
        for w in self.ticks.windows(2) {
            if !(w[0].walking && w[1].walking) {
                continue;
            }
            let dt = w[1].t - w[0].t;
            if dt <= 0.0 {
                continue;
            }
            let a = w[1]
                .qd
                .iter()
                .zip(&w[0].qd)
                .map(|(b, a)| ((b - a) / dt).abs())
                .fold(0.0, f64::max);
            per_tick.push(a);
        }
        let over = per_tick.iter().filter(|&&a| a > limit).count() as u64;
        let ticks = per_tick.len() as u64;
        per_tick.sort_by(f64::total_cmp);
        let p99 = nearest_rank(&per_tick, 0.99).unwrap_or(f64::NAN);
        AccelerationStats {
            max: per_tick.last().copied().unwrap_or(f64::NAN),
            p99,
            over,
            ticks,
        }
    }
}

/// Why a run failed.
#[derive(Debug)]
pub enum SimError {
    /// The controller could not be built or a tick was refused.
    Controller(ControllerError),
    /// The joint interface faulted.
    Joint(JointError),
    /// The recording has no samples.
    EmptyRecording,
    /// A run option is out of range (named as in the options' fields).
    BadOption {
        /// The option.
        name: &'static str,
        /// Its value.
        value: f64,
    },
}

/// `Ok` when every value is finite and non-negative, else the first that
/// is not, as [`SimError::BadOption`] ([`walkmimic_core::param::nonnegative`]).
pub fn check_nonnegative(options: &[(&'static str, f64)]) -> Result<(), SimError> {
    walkmimic_core::param::nonnegative(options)
        .map_err(|(name, value)| SimError::BadOption { name, value })
}

impl std::fmt::Display for SimError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SimError::Controller(e) => write!(f, "controller: {e}"),
            SimError::Joint(e) => write!(f, "{e}"),
            SimError::EmptyRecording => write!(f, "the recording has no samples"),
            SimError::BadOption { name, value } => write!(
                f,
                "run option {name} = {value} is out of range (finite and non-negative)"
            ),
        }
    }
}

impl std::error::Error for SimError {}

impl From<ControllerError> for SimError {
    fn from(e: ControllerError) -> Self {
        SimError::Controller(e)
    }
}

impl From<JointError> for SimError {
    fn from(e: JointError) -> Self {
        SimError::Joint(e)
    }
}

fn status_name(s: &Status) -> &'static str {
    match s {
        Status::Optimal => "optimal",
        Status::IterationLimit => "iteration_limit",
        Status::Infeasible => "infeasible",
        Status::Cycling => "cycling",
        Status::NotPositiveDefinite { .. } => "not_positive_definite",
        Status::InvalidInput(_) => "invalid_input",
        Status::InvalidSettings(_) => "invalid_settings",
        Status::NumericalFailure => "numerical_failure",
    }
}

/// Runs `recording` through the controller on the kinematic plant.
/// Needs a large stack (the controller lives on it): call from a thread
/// with [`SIM_STACK`] bytes, as [`run_in_thread`] does.
pub fn simulate(recording: &Recording, options: &SimOptions) -> Result<SimResult, SimError> {
    let mut controller = Box::new(Controller::EMPTY);
    controller.init(&options.controller)?;
    let (base, q0) = *controller.initial_pose();
    let dt = options.controller.tracker.qp.dt;
    let mut plant = KinematicPlant::new(base, q0, dt, options.noise)?;
    simulate_on(recording, options, &mut controller, &mut plant, |_, _| {})
}

/// The run loop on any joint interface; `observe` sees every tick.
pub fn simulate_on<J: JointInterface>(
    recording: &Recording,
    options: &SimOptions,
    controller: &mut Controller,
    robot: &mut J,
    mut observe: impl FnMut(&TickRecord, &J),
) -> Result<SimResult, SimError> {
    let samples = &recording.samples;
    let Some(first) = samples.first() else {
        return Err(SimError::EmptyRecording);
    };
    check_nonnegative(&[("tail", options.tail)])?;
    let dt = options.controller.tracker.qp.dt;
    let t0 = first.time;
    let duration = samples.last().map(|s| s.time - t0).unwrap_or(0.0) + options.tail;
    let n_ticks = (duration / dt).ceil() as usize;
    let mut ticks = Vec::with_capacity(n_ticks);
    let mut metrics = Metrics::new();
    let mut statuses: std::collections::BTreeMap<&'static str, u64> = Default::default();
    let mut next = 0usize;
    let mut current: &HumanSample = first;
    let mut prev_qd = [0.0; NQ];
    let mut contact_prev = [true; 2];
    let mut steps = [0u32; 2];
    let mut tick_times = Vec::with_capacity(n_ticks);
    // support changes within the window ahead of a tick are found from the
    // record afterwards; keep the ZMP margins to apply the window both ways
    let mut margins: Vec<(f64, f64, bool)> = Vec::with_capacity(n_ticks);
    for k in 0..n_ticks {
        let t = k as f64 * dt;
        while next < samples.len() && samples[next].time - t0 <= t + 1e-12 {
            current = &samples[next];
            next += 1;
        }
        let state = robot.read()?;
        let zmp = match (state.wrenches, state.zmp) {
            (Some(w), _) => ZmpSource::Wrenches(w),
            (None, Some(p)) => ZmpSource::Point(p),
            (None, None) => ZmpSource::None,
        };
        let m = Measurement { q: state.q, zmp };
        let start = Instant::now();
        let out = controller.step(current, &m)?;
        let tick_ns = start.elapsed().as_nanos() as u64;
        if next == samples.len() {
            // the recording has ended: the walk ends on both feet (again
            // is nothing)
            controller.finish()?;
        }
        robot.write(&out.q_cmd)?;
        let mut rec = TickRecord {
            walking: out.state == ControllerState::Walking,
            q: out.q_cmd,
            qd: out.qd_cmd,
            zmp_true: state.zmp.unwrap_or([f64::NAN; 2]),
            loaded: state
                .wrenches
                .map_or([false; 2], |w| w.map(|f| f.force[2] >= MIN_NORMAL_FORCE)),
            tick_ns,
            ..TickRecord::new(t)
        };
        if let (Some(r), Some(po), Some(frame)) = (out.report, out.pattern, out.frame) {
            tick_times.push(tick_ns);
            rec.t_pattern = po.time;
            // none past the person's last sample: the knee metrics cover
            // the person's motion
            rec.knee_ref = out.knee_reference().unwrap_or([f64::NAN; 2]);
            rec.com = r.com;
            rec.com_ref = po.com;
            rec.zmp_ref = po.zmp_ref;
            rec.zmp_measured = r.zmp_measured;
            rec.zmp_command = r.zmp_command;
            rec.soles = r.soles;
            rec.sole_yaw = r.sole_yaw;
            rec.support_polygon = r.support;
            rec.h = r.h;
            rec.contact = r.phases.map(|p| p == FootPhase::Contact);
            metrics.record_foot_phases(&r.phases);
            rec.support = match frame.support {
                Support::Double => 0,
                Support::Single(walkmimic_core::model::Side::Right) => 1,
                Support::Single(walkmimic_core::model::Side::Left) => 2,
            };
            rec.body_rpy = r.body_rpy;
            rec.body_error = r.body_error;
            rec.iterations = r.iterations;
            rec.cascaded = r.cascaded;
            rec.fallback = r.fallback;
            rec.relaxed = r.relaxed;
            rec.com_height_released = r.com_height_released;
            rec.zmp_released = r.zmp_released;
            rec.zmp_widening = r.zmp_widening;
            rec.com_relaxed = r.com_relaxed;
            rec.swing_foot_relaxed = r.swing_foot_relaxed;
            rec.acceleration_scale = r.acceleration_scale;
            for (i, (&c, &cp)) in rec.contact.iter().zip(&contact_prev).enumerate() {
                if c && !cp {
                    steps[i] += 1;
                }
            }
            contact_prev = rec.contact;
            // the measured ZMP as the controller sees it (from the foot
            // sensors and its own sole estimate), against the polygon of
            // the feet in contact in the same world
            rec.zmp_margin = rec.support_polygon.margin(rec.zmp_measured);
            margins.push((t, rec.zmp_margin, false));
            // metrics
            let knees = [ROBOT.legs[0].knee, ROBOT.legs[1].knee];
            metrics.record_knee_errors(
                [
                    rec.q[knees[0]] - rec.knee_ref[0],
                    rec.q[knees[1]] - rec.knee_ref[1],
                ],
                dt,
            );
            metrics.record_com_height(r.com[2]);
            let mut slip: f64 = 0.0;
            if let Some(tr) = controller.tracker() {
                for (i, f) in tr.feet().iter().enumerate() {
                    if f.phase == FootPhase::Contact {
                        let d = ((r.soles[i][0] - f.contact_start[0]).powi(2)
                            + (r.soles[i][1] - f.contact_start[1]).powi(2))
                        .sqrt();
                        slip = slip.max(d);
                    }
                }
            }
            metrics.record_extremes(slip, r.body_error, rec.q[knees[0]].min(rec.q[knees[1]]));
            let mut pos_margin = f64::INFINITY;
            let mut vel_margin = f64::INFINITY;
            let mut jump: f64 = 0.0;
            for (j, joint) in MODEL.joints.iter().enumerate() {
                let l = &joint.limits;
                pos_margin = pos_margin.min((rec.q[j] - l.lower).min(l.upper - rec.q[j]));
                let vmax = l.velocity * options.controller.tracker.qp.velocity_limit_scale;
                vel_margin = vel_margin.min(1.0 - rec.qd[j].abs() / vmax);
                jump = jump.max((rec.qd[j] - prev_qd[j]).abs());
            }
            metrics.record_joint_margins(pos_margin, vel_margin, jump);
            metrics.record_qp(!r.fallback, r.cascaded, r.iterations);
            *statuses.entry(status_name(&r.status)).or_insert(0) += 1;
        }
        prev_qd = rec.qd;
        observe(&rec, robot);
        ticks.push(rec);
    }
    // ZMP margins with the support-change window on both sides
    let change_times: Vec<f64> = ticks
        .windows(2)
        .filter(|w| w[0].walking && w[1].walking && w[0].support != w[1].support)
        .map(|w| w[1].t)
        .collect();
    let mut ci = 0;
    for (t, margin, _) in &margins {
        while ci + 1 < change_times.len() && change_times[ci + 1] <= *t {
            ci += 1;
        }
        let near = change_times
            .get(ci)
            .is_some_and(|c| (t - c).abs() <= options.support_change_window)
            || change_times
                .get(ci + 1)
                .is_some_and(|c| (c - t).abs() <= options.support_change_window);
        metrics.record_zmp(*margin, near);
    }
    tick_times.sort_unstable();
    let pct = |p: f64| nearest_rank(&tick_times, p).unwrap_or(0);
    Ok(SimResult {
        mode: options.controller.mode,
        ticks,
        metrics,
        statuses: statuses
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect(),
        tick_ns: [pct(0.5), pct(0.99), tick_times.last().copied().unwrap_or(0)],
        steps,
        velocity_limit_scale: options.controller.tracker.qp.velocity_limit_scale,
        step_limit: controller.params().pattern.step_limit,
        params: *controller.params(),
    })
}

/// Stack size for simulation threads (the controller is large and lives on
/// the stack while it is built).
pub const SIM_STACK: usize = 64 << 20;

/// Runs `f` on a thread with [`SIM_STACK`] bytes of stack.
pub fn run_in_thread<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    std::thread::Builder::new()
        .name("walkmimic-sim".into())
        .stack_size(SIM_STACK)
        .spawn(f)
        .expect("spawn simulation thread")
        .join()
        .unwrap_or_else(|e| std::panic::resume_unwind(e))
}
