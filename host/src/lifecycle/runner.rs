//! The live runner: human input → [`Controller::step`] → shaper → joint
//! interface, once per control period on the real-time thread, with the
//! [`Supervisor`] deciding every command.
//!
//! Threads: the real-time thread (built by [`RtBuilder`]) runs the loop;
//! the receiver thread of a UDP input fills a wait-free handoff
//! ([`HandoffReader::read`] never blocks); the logger thread drains the
//! per-tick records from a lock-free queue into a CSV file. Before the loop,
//! everything is allocated (statistics, log queue, controller); in the loop
//! nothing allocates, locks or does I/O but the joint interface (the one
//! exception is a joint fault, whose message the backend formats once, after
//! which the run is stopping).
//!
//! Stalls: a wake-up after one or more deadlines passed (the virtual machines
//! here stall for tens of milliseconds) runs the tick of its own deadline,
//! then what is done with the missed periods depends on the robot's
//! [`RobotClock`]. Hardware lived them holding its last command: they are
//! skipped (counted), and the controller's time falls behind the person's
//! by them. A simulated robot waited: up to [`RunOptions::catch_up`] of them
//! are run at once, each a whole tick on its own deadline's time (measure,
//! step, shape, write: the simulation advances one period each), so that
//! the simulated robot, the controller and the person's stream stay on one
//! clock; without that, a run on a machine that stalled a fifth of the time
//! walked a fifth slower than the person (its knee μ 20-40 % above the
//! simulation's of the same stream, seen in CI).
use super::{
    HumanInput, LifecycleParams, Phase, PhaseTimes, StopReason, Supervisor, SupervisorCounts,
};
use crate::joint::{JointError, JointInterface, RobotClock};
use crate::mvn_net::{HandoffReader, LiveSample, Receiver, ReceiverStats};
use crate::recording::Recording;
use crate::rt::{
    CsvRecord, LogQueue, LogReport, Periodic, RtBuilder, RtConfig, RtError, TickStats, Wake,
    monotonic_ns, thread_cpu_ns,
};
use crate::safety::SafetyLimits;
use std::io::Write;
use std::path::PathBuf;
use std::sync::atomic::{AtomicI32, Ordering};
use std::time::Instant;
use walkmimic_core::control::controller::Controller;
use walkmimic_core::control::{Measurement, ZmpSource};
use walkmimic_core::human::HumanSample;
use walkmimic_core::metrics::Metrics;
use walkmimic_core::robot::{NQ, ROBOT};

/// Where the human motion comes from.
pub enum Input {
    /// The live Xsens receiver.
    Udp {
        /// The running receiver (stopped at the end of the run).
        receiver: Receiver,
        /// Its handoff.
        reader: HandoffReader<LiveSample>,
    },
    /// A recording, played in real time from the moment the robot reaches
    /// its start pose; after its last sample the person stands for `tail`
    /// seconds (the pattern's delay), then the run stops.
    File {
        /// The recording.
        recording: Recording,
        /// Seconds after the last sample.
        tail: f64,
    },
}

/// How a run goes.
pub struct RunOptions {
    /// Control period (s); the controller's `dt` must equal it.
    pub period: f64,
    /// The real-time thread.
    pub rt: RtConfig,
    /// The lifecycle.
    pub lifecycle: LifecycleParams,
    /// The limits the shaper enforces.
    pub limits: SafetyLimits,
    /// Stop after this long (s from the start of the run).
    pub duration: Option<f64>,
    /// Write a CSV row per tick here.
    pub log: Option<PathBuf>,
    /// A stop flag set by signal handlers (signal number, 0 = none).
    pub stop: Option<&'static AtomicI32>,
    /// How long to keep holding once stopped (s).
    pub hold_after_stop: f64,
    /// A simulated robot ([`RobotClock::Steps`]): at most this many of the
    /// periods missed at one late wake-up are run at once ([`DEFAULT_CATCH_UP`]);
    /// the rest are skipped, as for hardware, and the simulation falls
    /// behind the person by them.
    pub catch_up: u64,
    /// Print phase changes on stderr.
    pub progress: bool,
    /// The current phase ([`Phase::code`]) is stored here every tick (for
    /// whoever watches the run, e.g. a test that starts a stream once the
    /// robot is at its start pose).
    pub phase_watch: Option<std::sync::Arc<std::sync::atomic::AtomicU8>>,
}

/// The per-tick record of the log.
#[derive(Clone, Copy, Debug)]
pub struct TickLog {
    /// Tick number.
    pub tick: u64,
    /// Time (s since the start of the run, on the deadline grid).
    pub t: f64,
    /// Phase code ([`Phase::code`]).
    pub phase: u8,
    /// Wake-up latency (ns).
    pub latency_ns: i64,
    /// Compute time of the previous tick (ns).
    pub compute_ns: i64,
    /// Human sample time (s; NaN before the first).
    pub human_time: f64,
    /// Age of the human sample (s).
    pub human_age: f64,
    /// Whether the controller was walking.
    pub walking: bool,
    /// The command sent (shaped).
    pub q_cmd: [f64; NQ],
    /// The controller's command (NaN when it did not run).
    pub q_ctrl: [f64; NQ],
    /// The measured positions.
    pub q_meas: [f64; NQ],
    /// The measured ZMP (NaN if none).
    pub zmp: [f64; 2],
    /// Shaper masks: velocity, acceleration, position, not finite.
    pub shaped: [u32; 4],
}

impl CsvRecord for TickLog {
    fn header() -> &'static str {
        static HEADER: std::sync::OnceLock<String> = std::sync::OnceLock::new();
        HEADER.get_or_init(|| {
            let mut h = String::from(
                "tick,t,phase,latency_ns,compute_ns,human_time,human_age,walking",
            );
            let names: Vec<&str> = walkmimic_core::robot::MODEL
                .joints
                .iter()
                .map(|j| j.name)
                .collect();
            for p in ["q_cmd", "q_ctrl", "q_meas"] {
                for n in &names {
                    h.push_str(&format!(",{p}_{n}"));
                }
            }
            h.push_str(",zmp_x,zmp_y,shaped_velocity,shaped_acceleration,shaped_position,shaped_not_finite");
            h
        })
    }

    fn write_row(&self, w: &mut dyn Write) -> std::io::Result<()> {
        write!(
            w,
            "{},{:.6},{},{},{},{},{},{}",
            self.tick,
            self.t,
            self.phase,
            self.latency_ns,
            self.compute_ns,
            self.human_time,
            self.human_age,
            u8::from(self.walking)
        )?;
        for a in [&self.q_cmd, &self.q_ctrl, &self.q_meas] {
            for v in a {
                write!(w, ",{v}")?;
            }
        }
        write!(
            w,
            ",{},{},{},{},{},{}",
            self.zmp[0],
            self.zmp[1],
            self.shaped[0],
            self.shaped[1],
            self.shaped[2],
            self.shaped[3]
        )
    }
}

/// What a run did.
pub struct RunReport {
    /// The real-time set-up (JSON).
    pub rt_setup: serde_json::Value,
    /// Warnings of the set-up (empty when real time).
    pub rt_warnings: Vec<String>,
    /// Tick statistics.
    pub stats: Box<TickStats>,
    /// Why it stopped.
    pub reason: Option<StopReason>,
    /// The joint interface's fault, if any.
    pub joint_fault: Option<JointError>,
    /// The phase at the end.
    pub final_phase: Phase,
    /// Counters.
    pub counts: SupervisorCounts,
    /// When the phases began.
    pub times: PhaseTimes,
    /// Duration of the move to the start pose (s).
    pub move_duration: f64,
    /// The stale timeout in force (s).
    pub stale_after: f64,
    /// How long a stale stream's walk is finished before the stop (s).
    pub stale_finish: f64,
    /// Knee tracking and other metrics over the walking ticks.
    pub metrics: Metrics,
    /// Walking ticks.
    pub walking_ticks: u64,
    /// Walking ticks with a measured ZMP, and those within 2 cm of the
    /// support polygon of the feet in contact.
    pub zmp_ticks: [u64; 2],
    /// Smallest ZMP margin of the walking ticks (m).
    pub zmp_margin_min: f64,
    /// New human samples the loop saw.
    pub human_samples: u64,
    /// The receiver's statistics (UDP input).
    pub receiver: Option<ReceiverStats>,
    /// The logger's report (with `--log`).
    pub log: Option<LogReport>,
    /// The last command (rad).
    pub q_final: [f64; NQ],
    /// Largest |velocity| of the command (per joint, rad/s), and largest
    /// |acceleration| (rad/s²), measured on the commands sent.
    pub command_peaks: ([f64; NQ], [f64; NQ]),
    /// Which feet (right, left) the controller had in contact on its last
    /// walking tick.
    pub feet_down: [bool; 2],
}

/// Why a run could not run.
#[derive(Debug)]
pub enum RunError {
    /// The real-time thread.
    Rt(RtError),
    /// The supervisor's set-up.
    Setup(String),
    /// The joint interface failed before the loop.
    Joint(JointError),
    /// The log file.
    Log(std::io::Error),
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunError::Rt(e) => write!(f, "{e}"),
            RunError::Setup(m) => write!(f, "{m}"),
            RunError::Joint(e) => write!(f, "{e}"),
            RunError::Log(e) => write!(f, "log file: {e}"),
        }
    }
}

impl std::error::Error for RunError {}

/// [`RunOptions::catch_up`] by default: 100 periods, the default stale
/// timeout at 1 kHz.
pub const DEFAULT_CATCH_UP: u64 = 100;

/// Log queue capacity (records): 8 s at 1 kHz.
pub const LOG_QUEUE: usize = 8192;

// The UDP variant holds the current sample in place (no allocation).
#[allow(clippy::large_enum_variant)]
enum Source<'a> {
    Udp {
        reader: &'a mut HandoffReader<LiveSample>,
        last_seq: u64,
        current: Option<LiveSample>,
    },
    File {
        rec: &'a Recording,
        tail: f64,
        started: Option<f64>,
        next: usize,
    },
}

struct Sampled<'a> {
    sample: Option<&'a HumanSample>,
    new: bool,
    age: f64,
    // the sample is the input's last (a file at its end)
    last: bool,
    ended: bool,
}

impl Source<'_> {
    /// The human input at run time `t` (phase decides when a file starts).
    fn poll(&mut self, t: f64, playing: bool) -> Sampled<'_> {
        match self {
            Source::Udp {
                reader,
                last_seq,
                current,
            } => {
                let s = reader.read();
                let mut new = false;
                if s.seq != 0 && s.seq != *last_seq {
                    *last_seq = s.seq;
                    *current = Some(s);
                    new = true;
                }
                match current {
                    Some(c) => Sampled {
                        age: c.received_at.elapsed().as_secs_f64(),
                        sample: Some(&c.human),
                        new,
                        last: false,
                        ended: false,
                    },
                    None => Sampled {
                        sample: None,
                        new: false,
                        age: f64::INFINITY,
                        last: false,
                        ended: false,
                    },
                }
            }
            Source::File {
                rec,
                tail,
                started,
                next,
            } => {
                if started.is_none() && playing {
                    *started = Some(t);
                }
                let Some(t0) = *started else {
                    return Sampled {
                        sample: None,
                        new: false,
                        age: f64::INFINITY,
                        last: false,
                        ended: false,
                    };
                };
                let first = rec.samples.first().map_or(0.0, |s| s.time);
                let tr = first + (t - t0);
                let mut new = false;
                while *next < rec.samples.len() && rec.samples[*next].time <= tr + 1e-12 {
                    *next += 1;
                    new = true;
                }
                let last = rec.samples.last().map_or(0.0, |s| s.time);
                Sampled {
                    sample: next.checked_sub(1).and_then(|i| rec.samples.get(i)),
                    new,
                    age: 0.0,
                    last: *next == rec.samples.len(),
                    ended: tr > last + *tail,
                }
            }
        }
    }
}

/// Runs the robot live (see the [module docs](self)). `controller` must be
/// initialised; `robot` is read for the starting pose.
pub fn run<J: JointInterface + Send>(
    robot: &mut J,
    controller: &mut Controller,
    mut input: Input,
    opts: &RunOptions,
) -> Result<RunReport, RunError> {
    let dt = opts.period;
    let ctrl_dt = controller.params().tracker.qp.dt;
    if (ctrl_dt - dt).abs() > 1e-12 || dt.is_nan() || dt <= 0.0 {
        return Err(RunError::Setup(format!(
            "control period {dt} s differs from the controller's dt {ctrl_dt} s"
        )));
    }
    let state = robot.read().map_err(RunError::Joint)?;
    let start = controller.initial_pose().1;
    let mut sup = Supervisor::new(opts.lifecycle, opts.limits, dt, &state.q, &start)
        .map_err(|e| RunError::Setup(e.to_string()))?;
    let move_duration = sup.plan().duration;
    let log_file = match &opts.log {
        Some(p) => Some(std::fs::File::create(p).map_err(|e| {
            RunError::Log(std::io::Error::new(
                e.kind(),
                format!("{}: {e}", p.display()),
            ))
        })?),
        None => None,
    };
    let mut queue: Box<LogQueue<TickLog, LOG_QUEUE>> = Box::default();
    let mut stats = Box::new(TickStats::new((dt * 1e9).round() as i64));
    let (mut producer, consumer) = queue.split();
    let log_stop = consumer.stop_flag();
    let period_ns = (dt * 1e9).round() as i64;
    let (reader_opt, receiver) = match &mut input {
        Input::Udp { reader, .. } => (Some(reader), true),
        Input::File { .. } => (None, false),
    };
    let _ = receiver;
    let mut source = match reader_opt {
        Some(reader) => Source::Udp {
            reader,
            last_seq: 0,
            current: None,
        },
        None => match &input {
            Input::File { recording, tail } => Source::File {
                rec: recording,
                tail: *tail,
                started: None,
                next: 0,
            },
            Input::Udp { .. } => unreachable!("matched above"),
        },
    };
    let hold_ticks = (opts.hold_after_stop / dt).ceil().max(1.0) as u64;
    let progress = opts.progress;
    let catch_up = opts.catch_up;
    let duration = opts.duration;
    let stop_flag = opts.stop;
    let phase_watch = opts.phase_watch.clone();

    struct LoopOut {
        reason_fault: Option<JointError>,
        metrics: Metrics,
        walking_ticks: u64,
        zmp_ticks: [u64; 2],
        zmp_margin_min: f64,
        human_samples: u64,
        peaks: ([f64; NQ], [f64; NQ]),
        warnings: Vec<String>,
        setup: serde_json::Value,
    }

    let result = std::thread::scope(|scope| -> Result<(LoopOut, Option<LogReport>), RunError> {
        let logger = match log_file {
            Some(f) => Some(
                consumer
                    .spawn_scoped(scope, "walkmimic-log", f)
                    .map_err(RunError::Log)?,
            ),
            None => None,
        };
        let sup_ref = &mut sup;
        let stats_ref = &mut *stats;
        let rt = RtBuilder::new(opts.rt.clone()).spawn_scoped(scope, move |setup| {
            let warnings = setup.warnings();
            if progress {
                for w in &warnings {
                    eprintln!("walkmimic run: warning: {w}");
                }
            }
            let setup_json = setup.to_json();
            let mut fault: Option<JointError> = None;
            let mut metrics = Metrics::new();
            let mut walking_ticks = 0u64;
            let mut zmp_ticks = [0u64; 2];
            let mut zmp_margin_min = f64::INFINITY;
            let mut human_samples = 0u64;
            let mut peaks = ([0.0; NQ], [0.0; NQ]);
            let mut prev_cmd = *sup_ref.shaper().q();
            let mut prev_v = [0.0; NQ];
            let mut last_compute = 0i64;
            let mut stopped_ticks = 0u64;
            let mut last_phase = sup_ref.phase();
            let mut timer = Periodic::start(period_ns);
            let t0 = timer.next_deadline_ns();
            let knees = [ROBOT.legs[0].knee, ROBOT.legs[1].knee];
            // One tick of the deadline `wake` was for; true once the run
            // has held its stop long enough.
            let clock = robot.clock();
            let mut tick = |wake: &Wake| -> bool {
                let cpu0 = thread_cpu_ns();
                let t = (wake.deadline_ns - t0) as f64 * 1e-9;
                // measurement
                let (q_meas, zmp) = match robot.read() {
                    Ok(s) => (s.q, (s.wrenches, s.zmp)),
                    Err(e) => {
                        if fault.is_none() {
                            fault = Some(e);
                        }
                        sup_ref.request_stop(t, StopReason::JointFault);
                        (*sup_ref.shaper().q(), (None, None))
                    }
                };
                let zmp_src = match zmp {
                    (Some(w), _) => ZmpSource::Wrenches(w),
                    (None, Some(p)) => ZmpSource::Point(p),
                    (None, None) => ZmpSource::None,
                };
                let m = Measurement { q: q_meas, zmp: zmp_src };
                // stop requests
                if let Some(flag) = stop_flag {
                    let sig = flag.load(Ordering::Relaxed);
                    if sig != 0 {
                        sup_ref.request_stop(t, StopReason::Signal(sig));
                    }
                }
                if let Some(d) = duration
                    && t >= d
                {
                    sup_ref.request_stop(t, StopReason::DurationElapsed);
                }
                let playing = !matches!(sup_ref.phase(), Phase::MovingToStart);
                let h = source.poll(t, playing);
                if h.new {
                    human_samples += 1;
                }
                if h.ended {
                    sup_ref.request_stop(t, StopReason::InputEnded);
                }
                let human_time = h.sample.map_or(f64::NAN, |s| s.time);
                let out = sup_ref.tick(
                    t,
                    HumanInput {
                        sample: h.sample,
                        new: h.new,
                        age: h.age,
                        last: h.last,
                    },
                    &m,
                    controller,
                );
                if let Err(e) = robot.write(&out.q_cmd) {
                    if fault.is_none() {
                        fault = Some(e);
                    }
                    sup_ref.request_stop(t, StopReason::JointFault);
                }
                // command peaks
                for j in 0..NQ {
                    let v = (out.q_cmd[j] - prev_cmd[j]) / dt;
                    peaks.0[j] = f64::max(peaks.0[j], v.abs());
                    peaks.1[j] = f64::max(peaks.1[j], ((v - prev_v[j]) / dt).abs());
                    prev_v[j] = v;
                }
                prev_cmd = out.q_cmd;
                // metrics of the walking ticks (as `walkmimic sim` keeps them)
                let mut walking = false;
                let mut q_ctrl = [f64::NAN; NQ];
                if let Some(o) = &out.controller {
                    q_ctrl = o.q_cmd;
                    if let (Some(r), Some(_)) = (&o.report, &o.frame) {
                        walking = true;
                        walking_ticks += 1;
                        metrics.record_foot_phases(&r.phases);
                        if let Some(k) = o.knee_reference() {
                            metrics.record_knee_errors(
                                [out.q_cmd[knees[0]] - k[0], out.q_cmd[knees[1]] - k[1]],
                                dt,
                            );
                        }
                        metrics.record_com_height(r.com[2]);
                        // the ZMP the controller measured (from the foot
                        // sensors, in its own world), as `walkmimic sim`
                        // keeps it; none without a ZMP source
                        if zmp != (None, None) {
                            let margin = r.support.margin(r.zmp_measured);
                            zmp_ticks[0] += 1;
                            if margin >= -0.02 {
                                zmp_ticks[1] += 1;
                            }
                            zmp_margin_min = zmp_margin_min.min(margin);
                        }
                    }
                }
                let phase = sup_ref.phase();
                if let Some(w) = &phase_watch {
                    w.store(phase.code(), Ordering::Relaxed);
                }
                if progress && phase != last_phase {
                    match phase {
                        Phase::WaitingForDoubleSupport => eprintln!(
                            "walkmimic run: at the start pose ({t:.3} s); waiting for the person to stand in double support"
                        ),
                        Phase::Imitating => eprintln!("walkmimic run: imitating ({t:.3} s)"),
                        Phase::Stopping => eprintln!(
                            "walkmimic run: stopping ({t:.3} s): {}",
                            sup_ref.reason().map(|r| r.to_string()).unwrap_or_default()
                        ),
                        Phase::Stopped => eprintln!("walkmimic run: stopped, holding ({t:.3} s)"),
                        Phase::MovingToStart => {}
                    }
                    last_phase = phase;
                }
                producer.push(TickLog {
                    tick: ((wake.deadline_ns - t0) / period_ns) as u64 + 1,
                    t,
                    phase: out.phase.code(),
                    latency_ns: wake.latency_ns,
                    compute_ns: last_compute,
                    human_time,
                    human_age: h.age,
                    walking,
                    q_cmd: out.q_cmd,
                    q_ctrl,
                    q_meas,
                    zmp: match zmp {
                        (None, Some(p)) => p,
                        _ => [f64::NAN; 2],
                    },
                    shaped: [
                        out.shaped.velocity,
                        out.shaped.acceleration,
                        out.shaped.position,
                        out.shaped.not_finite,
                    ],
                });
                let end = monotonic_ns();
                last_compute = end - wake.woke_ns;
                stats_ref.record_with_cpu(wake, end, thread_cpu_ns() - cpu0);
                if phase == Phase::Stopped {
                    stopped_ticks += 1;
                }
                stopped_ticks >= hold_ticks
            };
            let mut done = false;
            let mut caught_up = 0;
            while !done {
                let wake = timer.wait();
                done = tick(&wake);
                // the periods a stall made the loop miss: a simulated robot
                // lives them now, hardware lived them holding its command
                let late = match clock {
                    RobotClock::Steps => wake.missed.min(catch_up),
                    RobotClock::Wall => 0,
                };
                for k in 1..=late as i64 {
                    if done {
                        break;
                    }
                    let deadline_ns = wake.deadline_ns + k * period_ns;
                    let woke_ns = monotonic_ns();
                    let wake = Wake {
                        deadline_ns,
                        woke_ns,
                        latency_ns: woke_ns - deadline_ns,
                        missed: 0,
                    };
                    done = tick(&wake);
                    caught_up += 1;
                }
            }
            stats_ref.caught_up = caught_up;
            LoopOut {
                reason_fault: fault,
                metrics,
                walking_ticks,
                zmp_ticks,
                zmp_margin_min,
                human_samples,
                peaks,
                warnings,
                setup: setup_json,
            }
        });
        let rt = match rt {
            Ok(h) => h,
            Err(e) => {
                log_stop.store(true, Ordering::Release);
                return Err(RunError::Rt(e));
            }
        };
        let joined = rt.join();
        log_stop.store(true, Ordering::Release);
        let log = match logger {
            Some(h) => Some(
                h.join()
                    .unwrap_or_else(|e| std::panic::resume_unwind(e))
                    .map_err(RunError::Log)?,
            ),
            None => None,
        };
        let out = joined
            .unwrap_or_else(|e| std::panic::resume_unwind(e))
            .map_err(RunError::Rt)?;
        Ok((out, log))
    });
    let (out, log) = result?;
    let receiver = match input {
        Input::Udp { receiver, .. } => Some(receiver.stop()),
        Input::File { .. } => None,
    };
    Ok(RunReport {
        rt_setup: out.setup,
        rt_warnings: out.warnings,
        stats,
        reason: sup.reason(),
        joint_fault: out.reason_fault,
        final_phase: sup.phase(),
        counts: *sup.counts(),
        times: sup.times,
        move_duration,
        stale_after: opts.lifecycle.stale_after,
        stale_finish: opts.lifecycle.stale_finish,
        metrics: out.metrics,
        walking_ticks: out.walking_ticks,
        zmp_ticks: out.zmp_ticks,
        zmp_margin_min: out.zmp_margin_min,
        human_samples: out.human_samples,
        receiver,
        log,
        q_final: *sup.shaper().q(),
        command_peaks: out.peaks,
        feet_down: if out.walking_ticks > 0 {
            sup.feet_in_contact()
        } else {
            [false; 2]
        },
    })
}

/// The report as JSON (the `walkmimic run --json` summary).
pub fn report_json(r: &RunReport, robot: &str, input: &str) -> serde_json::Value {
    let us = |ns: u64| ns as f64 / 1000.0;
    let num = |v: f64| {
        if v.is_finite() {
            serde_json::json!(v)
        } else {
            serde_json::Value::Null
        }
    };
    let m = &r.metrics;
    serde_json::json!({
        "robot": robot,
        "input": input,
        "ticks": r.stats.ticks,
        "overruns": r.stats.overruns,
        "missed_deadlines": r.stats.missed_deadlines,
        "caught_up": r.stats.caught_up,
        "compute_overruns": r.stats.compute_overruns,
        "compute_us": {
            "p50": us(r.stats.compute.quantile_ns(0.5)),
            "p99": us(r.stats.compute.quantile_ns(0.99)),
            "max": us(r.stats.compute.max_ns()),
        },
        "cpu_us": {
            "p50": us(r.stats.cpu.quantile_ns(0.5)),
            "p99": us(r.stats.cpu.quantile_ns(0.99)),
            "max": us(r.stats.cpu.max_ns()),
        },
        "latency_us": {
            "p50": us(r.stats.latency.quantile_ns(0.5)),
            "p99": us(r.stats.latency.quantile_ns(0.99)),
            "max": us(r.stats.latency.max_ns()),
        },
        "stats": r.stats.to_json(),
        "rt": r.rt_setup,
        "rt_warnings": r.rt_warnings,
        "stop_reason": r.reason.map(|s| s.name()),
        "stop_message": r.reason.map(|s| s.to_string()),
        "joint_fault": r.joint_fault.as_ref().map(|e| e.to_string()),
        "final_phase": r.final_phase.name(),
        "phase_ticks": {
            "moving_to_start": r.counts.phase_ticks[0],
            "waiting_for_double_support": r.counts.phase_ticks[1],
            "imitating": r.counts.phase_ticks[2],
            "stopping": r.counts.phase_ticks[3],
            "stopped": r.counts.phase_ticks[4],
        },
        "times": r.times,
        "move_duration_s": r.move_duration,
        "stale_after_s": r.stale_after,
        "stale_finish_s": r.stale_finish,
        "steps": { "right": r.counts.steps[0], "left": r.counts.steps[1] },
        "walking_ticks": r.walking_ticks,
        "knee_mu": num(m.knee_mu()),
        "knee_mu_right": num(m.knee_mu_of(0)),
        "knee_mu_left": num(m.knee_mu_of(1)),
        "knee_mu_after_walk_in": num(m.knee_mu_after_walk_in()),
        "zmp_ticks": r.zmp_ticks[0],
        "zmp_within_2cm_ticks": r.zmp_ticks[1],
        "zmp_margin_min_m": num(r.zmp_margin_min),
        "shaper": {
            "shaped_ticks": r.counts.shaped_ticks,
            "velocity_clamped_ticks": r.counts.velocity_clamped_ticks,
            "acceleration_clamped_ticks": r.counts.acceleration_clamped_ticks,
            "position_clamped_ticks": r.counts.position_clamped_ticks,
            "max_deviation_rad": r.counts.max_deviation,
        },
        "feet_down_at_end": { "right": r.feet_down[0], "left": r.feet_down[1] },
        "command_velocity_max": r.command_peaks.0.to_vec(),
        "command_acceleration_max": r.command_peaks.1.to_vec(),
        "human_samples": r.human_samples,
        "human_rejected": r.counts.human_rejected,
        "receiver": r.receiver,
        "log": r.log,
        "q_final": r.q_final.to_vec(),
    })
}

#[allow(dead_code)]
fn _assert_send() {
    fn s<T: Send>() {}
    s::<Box<Controller>>();
    let _ = Instant::now();
}
