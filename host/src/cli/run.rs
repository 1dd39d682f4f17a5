//! `walkmimic run --input udp://ADDR:PORT|FILE --robot kinematic|mujoco|ethercat:IFACE
//! [--duration S] [--log FILE] [--json]`: the robot imitates the person
//! live. The real-time thread ticks at the control period (1 ms): human
//! input, `Controller::step`, the command shaper, the joint interface; the
//! lifecycle moves the robot to its start pose, waits for the person to
//! stand in double support, imitates, and stops safely on any fault, on a
//! stale stream, at the end of a file, or on SIGINT/SIGTERM (see
//! `walkmimic::lifecycle`).
use super::inspect::BvhArgs;
use crate::joint::JointInterface;
use crate::lifecycle::runner::{DEFAULT_CATCH_UP, Input, RunOptions, report_json, run as run_live};
use crate::lifecycle::{LifecycleParams, StopReason, signals};
use crate::mvn_net::{Receiver, ReceiverConfig};
use crate::plant::{KinematicPlant, PlantNoise};
use crate::safety::{DEFAULT_ACCELERATION, SafetyLimits};
use crate::sim::{SIM_STACK, run_in_thread};
use nalgebra::SVector;
use std::net::{SocketAddr, ToSocketAddrs};
use std::path::PathBuf;
use walkmimic_core::control::controller::{Controller, ControllerParams};
use walkmimic_core::control::imitation::Mode;
use walkmimic_core::kinematics::{Data, Pose, forward_kinematics, frame_placement};
use walkmimic_core::robot::{MODEL, NQ, NV, ROBOT};

/// Which controller runs.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControllerKind {
    /// The walking imitation of \[P\] IV.
    Imitation,
    /// The conventional ZMP walking controller of \[P\] V-A.
    Conventional,
}

/// Arguments.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// `udp://ADDR:PORT` (the live Xsens stream, e.g. udp://0.0.0.0:9763)
    /// or a recording (.mvnx, .bvh, .c3d) played in real time.
    #[arg(long, value_name = "udp://ADDR:PORT|FILE")]
    pub input: String,
    /// The joint interface: `kinematic` (the kinematic plant), `mujoco`
    /// (MuJoCo physics; feature `mujoco`), or `ethercat:IFACE` (feature
    /// `ethercat`).
    #[arg(long, default_value = "kinematic")]
    pub robot: String,
    /// Stop after S seconds.
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Write one CSV row per tick to FILE (from a logger thread).
    #[arg(long, value_name = "FILE")]
    pub log: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
    /// Controller.
    #[arg(long, value_enum, default_value_t = ControllerKind::Imitation)]
    pub controller: ControllerKind,
    /// Control period (ms).
    #[arg(long, value_name = "MS", default_value_t = 1.0)]
    pub period_ms: f64,
    /// The control thread.
    #[command(flatten)]
    pub rt: super::RtArgs,
    /// The human stream is stale after this long without a new sample (ms).
    #[arg(long, value_name = "MS", default_value_t = 100.0)]
    pub stale_ms: f64,
    /// After the stream went stale while imitating, the robot walks on this
    /// long, finishing the walk onto both feet, before it stops (s; 0: brake
    /// at once).
    #[arg(long, value_name = "S", default_value_t = 3.0)]
    pub stale_finish: f64,
    /// Acceleration limit of every joint (rad/s²; URDFs have none).
    #[arg(long, value_name = "RAD_S2", default_value_t = DEFAULT_ACCELERATION)]
    pub max_acceleration: f64,
    /// The person must stand in double support this long before imitation begins (s).
    #[arg(long, value_name = "S", default_value_t = 0.0)]
    pub double_support_hold: f64,
    /// Stop when the shaped command is more than this far from the controller's (rad).
    #[arg(long, value_name = "RAD", default_value_t = LifecycleParams::default().max_deviation)]
    pub max_deviation: f64,
    /// UDP input: accept datagrams only from this sender (port 0: any port).
    #[arg(long, value_name = "ADDR:PORT")]
    pub sender: Option<String>,
    /// UDP input: the character (suit) to follow.
    #[arg(long, default_value_t = 0)]
    pub character_id: u8,
    #[command(flatten)]
    #[allow(missing_docs)]
    pub bvh: BvhArgs,
    /// EtherCAT: the robot sidecar with the `[ethercat]` section (default:
    /// `$WALKMIMIC_ROBOT` or robots/toro.toml).
    #[arg(long, value_name = "FILE")]
    pub sidecar: Option<PathBuf>,
    /// EtherCAT: how long a frame may take to come back (ms; an emulated
    /// ring on a virtual machine needs far more than a real one).
    #[arg(long, value_name = "MS", default_value_t = 100.0)]
    pub pdu_timeout_ms: f64,
    /// Kinematic and MuJoCo robots: where they start, as a fraction of the
    /// start pose's joint angles (0 = all joints at zero, 1 = already at
    /// the start pose).
    #[arg(long, value_name = "X", default_value_t = 0.5)]
    pub plant_start: f64,
    /// Kinematic and MuJoCo robots: when the machine stalled the loop past
    /// several deadlines, run up to this many of the missed periods at once
    /// (0: skip them all, as the loop always does for hardware).
    #[arg(long, value_name = "PERIODS", default_value_t = DEFAULT_CATCH_UP)]
    pub catch_up: u64,
}

/// The joint interface of a run.
enum Backend {
    Kinematic,
    #[cfg(feature = "mujoco")]
    Mujoco,
    #[cfg(feature = "ethercat")]
    Ethercat(String, Box<crate::ethercat::EthercatConfig>),
}

#[cfg(not(feature = "ethercat"))]
fn ethercat_backend(r: &str, _a: &Args) -> Result<Backend, Box<dyn std::error::Error>> {
    Err(format!(
        "--robot {r}: this walkmimic was built without the EtherCAT backend (cargo feature `ethercat`)"
    )
    .into())
}

#[cfg(feature = "ethercat")]
fn ethercat_backend(r: &str, a: &Args) -> Result<Backend, Box<dyn std::error::Error>> {
    let iface = r.trim_start_matches("ethercat:");
    if iface.is_empty() {
        return Err("--robot ethercat:IFACE needs an interface name".into());
    }
    let sidecar = a.sidecar.clone().unwrap_or_else(|| {
        std::path::PathBuf::from(
            std::env::var("WALKMIMIC_ROBOT").unwrap_or_else(|_| "robots/toro.toml".into()),
        )
    });
    let s = walkmimic_codegen::Sidecar::read(&sidecar)?;
    let spec = s.ethercat.as_ref().ok_or_else(|| {
        format!(
            "{}: no [ethercat] section (see robots/README.md); pass the robot's sidecar with --sidecar",
            sidecar.display()
        )
    })?;
    let mut cfg = crate::ethercat::EthercatConfig::from_sidecar(
        spec,
        std::time::Duration::from_secs_f64(a.period_ms * 1e-3),
    )?;
    if !(a.pdu_timeout_ms > 0.0 && a.pdu_timeout_ms.is_finite()) {
        return Err(format!("--pdu-timeout-ms {} is not positive", a.pdu_timeout_ms).into());
    }
    cfg.pdu_timeout = std::time::Duration::from_secs_f64(a.pdu_timeout_ms * 1e-3);
    Ok(Backend::Ethercat(iface.to_string(), Box::new(cfg)))
}

/// The kinematic plant standing at `fraction` of the start pose's angles,
/// its right sole where the start pose puts it.
pub fn plant_at_fraction(
    controller: &Controller,
    fraction: f64,
    dt: f64,
) -> Result<KinematicPlant, Box<dyn std::error::Error + Send + Sync>> {
    let (base, q) = start_at_fraction(controller, fraction)?;
    Ok(KinematicPlant::new(base, q, dt, PlantNoise::default())?)
}

/// The robot's starting placement for `--plant-start`: joints at
/// `fraction` of the controller's initial pose (clamped to the limits),
/// the right sole where the initial pose has it.
pub fn start_at_fraction(
    controller: &Controller,
    fraction: f64,
) -> Result<(Pose, [f64; NQ]), Box<dyn std::error::Error + Send + Sync>> {
    let (base0, q0) = *controller.initial_pose();
    let mut q = [0.0; NQ];
    for j in 0..NQ {
        q[j] = fraction * q0[j];
        let l = &MODEL.joints[j].limits;
        q[j] = q[j].clamp(l.lower, l.upper);
    }
    let mut data: Data<NQ, NV> = Data::new(&MODEL);
    let sole = ROBOT.legs[0].sole_frame;
    forward_kinematics(&MODEL, &mut data, &base0, &SVector::from(q0))?;
    let world_from_sole = frame_placement(&MODEL, &data, sole)?;
    forward_kinematics(&MODEL, &mut data, &Pose::identity(), &SVector::from(q))?;
    let base_from_sole = frame_placement(&MODEL, &data, sole)?;
    Ok((world_from_sole * base_from_sole.inverse(), q))
}

fn parse_input(a: &Args) -> Result<(Option<SocketAddr>, Option<PathBuf>), String> {
    if let Some(addr) = a.input.strip_prefix("udp://") {
        let sa = addr
            .to_socket_addrs()
            .map_err(|e| format!("--input {}: {e}", a.input))?
            .next()
            .ok_or_else(|| format!("--input {}: no address", a.input))?;
        Ok((Some(sa), None))
    } else {
        Ok((None, Some(PathBuf::from(&a.input))))
    }
}

#[derive(clap::Parser, Debug)]
#[command(name = "walkmimic run")]
struct ArgsOnly {
    #[command(flatten)]
    args: Args,
}

/// Parses `walkmimic run` arguments (`argv[0]` is the program name), as
/// the command line does.
pub fn args_from<I, T>(argv: I) -> Result<Args, clap::Error>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    use clap::Parser;
    ArgsOnly::try_parse_from(argv).map(|a| a.args)
}

/// Runs it: prints the summary (JSON with `--json`); a stop after a fault
/// is an error (after the summary).
pub fn run(a: Args) -> super::CliResult {
    let json = a.json;
    let result = execute(a, None)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&result)?);
    } else {
        print_summary(&result);
    }
    if result["ok"] == serde_json::json!(true) {
        Ok(())
    } else {
        Err(format!(
            "stopped safely after a fault: {}",
            result["stop_message"].as_str().unwrap_or("?")
        )
        .into())
    }
}

/// Runs the robot and returns the JSON summary (`ok` is false after a
/// fault stop); `phase_watch` receives the lifecycle phase every tick.
pub fn execute(
    a: Args,
    phase_watch: Option<std::sync::Arc<std::sync::atomic::AtomicU8>>,
) -> Result<serde_json::Value, Box<dyn std::error::Error>> {
    if !(a.period_ms > 0.0 && a.period_ms.is_finite()) {
        return Err(format!("--period-ms {} is not positive", a.period_ms).into());
    }
    if !(a.stale_ms > 0.0 && a.stale_ms.is_finite()) {
        return Err(format!("--stale-ms {} is not positive", a.stale_ms).into());
    }
    if !(a.stale_finish >= 0.0 && a.stale_finish.is_finite()) {
        return Err(format!(
            "--stale-finish {} is not a finite, non-negative time",
            a.stale_finish
        )
        .into());
    }
    if !(0.0..=1.0).contains(&a.plant_start) {
        return Err(format!("--plant-start {} is not in [0, 1]", a.plant_start).into());
    }
    let mut rt = a.rt.config("walkmimic-rt")?;
    if let Some(d) = a.duration
        && !(d > 0.0 && d.is_finite())
    {
        return Err(format!("--duration {d} is not positive").into());
    }
    let backend = match a.robot.as_str() {
        "kinematic" => Backend::Kinematic,
        #[cfg(feature = "mujoco")]
        "mujoco" => Backend::Mujoco,
        #[cfg(not(feature = "mujoco"))]
        "mujoco" => {
            return Err("--robot mujoco: this walkmimic was built without MuJoCo (run `bash host/mujoco-setup.sh`, then build with `--features mujoco`)".into());
        }
        r if r.starts_with("ethercat:") => ethercat_backend(r, &a)?,
        r => {
            return Err(
                format!("--robot {r}: expected kinematic, mujoco or ethercat:IFACE").into(),
            );
        }
    };
    let (udp, file) = parse_input(&a)?;
    let limits = SafetyLimits::from_model(a.max_acceleration)?;
    let dt = a.period_ms * 1e-3;
    let mut params = ControllerParams::new(match a.controller {
        ControllerKind::Imitation => Mode::Imitation,
        ControllerKind::Conventional => Mode::Conventional,
    });
    params.tracker.qp.dt = dt;
    // the QP plans within the limits the shaper holds
    params.tracker.qp.acceleration_max = Some(a.max_acceleration);
    // the foot stabiliser and the COM advance are for a robot with its own
    // dynamics and foot sensors
    if !matches!(backend, Backend::Kinematic) {
        params.on_physical_robot();
    }
    let input = match (udp, &file) {
        (Some(bind), _) => {
            let sender = match &a.sender {
                Some(s) => Some(
                    s.to_socket_addrs()
                        .map_err(|e| format!("--sender {s}: {e}"))?
                        .next()
                        .ok_or_else(|| format!("--sender {s}: no address"))?,
                ),
                None => None,
            };
            // the receiver feeds the control thread: real-time too, below it
            let priority = (a.rt.priority > 1).then(|| (a.rt.priority - 10).max(1));
            let (receiver, reader) = Receiver::spawn(ReceiverConfig {
                bind,
                sender,
                character_id: a.character_id,
                priority,
                ..Default::default()
            })
            .map_err(|e| format!("--input {}: {e}", a.input))?;
            if let Some(Err(e)) = receiver.priority() {
                eprintln!("walkmimic run: warning: the receiver thread: {e}");
            }
            if !a.json {
                eprintln!(
                    "walkmimic run: listening for Xsens MVN datagrams on {}",
                    receiver.local_addr()
                );
            }
            Input::Udp { receiver, reader }
        }
        (None, Some(path)) => {
            let recording = a.bvh.load(path)?;
            if recording.samples.is_empty() {
                return Err(format!("{}: the recording has no samples", path.display()).into());
            }
            let tail = crate::sim::SimOptions::new(params.mode).tail;
            Input::File { recording, tail }
        }
        (None, None) => unreachable!("parse_input gives one"),
    };
    let stop = signals::install()?;
    rt.stack_size = SIM_STACK;
    rt.prefault_stack = 1 << 20;
    let opts = RunOptions {
        period: dt,
        rt,
        lifecycle: LifecycleParams {
            stale_after: a.stale_ms * 1e-3,
            stale_finish: a.stale_finish,
            double_support_hold: a.double_support_hold,
            max_deviation: a.max_deviation,
            ..LifecycleParams::default()
        },
        limits,
        duration: a.duration,
        log: a.log.clone(),
        stop: Some(stop),
        hold_after_stop: 0.2,
        catch_up: a.catch_up,
        progress: true,
        phase_watch,
    };
    let plant_start = a.plant_start;
    let input_name = a.input.clone();
    #[cfg_attr(not(feature = "ethercat"), allow(unused_variables))]
    let rt_priority = a.rt.priority;
    let result = run_in_thread(move || -> Result<serde_json::Value, String> {
        let mut controller = Box::new(Controller::EMPTY);
        controller
            .init(&params)
            .map_err(|e| format!("controller: {e}"))?;
        let (report, mut json) = match backend {
            Backend::Kinematic => {
                let mut plant =
                    plant_at_fraction(&controller, plant_start, dt).map_err(|e| e.to_string())?;
                let report = run_live(&mut plant, &mut controller, input, &opts)
                    .map_err(|e| e.to_string())?;
                let json = report_json(&report, plant.name(), &input_name);
                (report, json)
            }
            #[cfg(feature = "mujoco")]
            Backend::Mujoco => {
                use crate::mujoco::{MujocoRobot, PhysicsParams, model};
                let (base, q) =
                    start_at_fraction(&controller, plant_start).map_err(|e| e.to_string())?;
                let physics = PhysicsParams::default();
                let mjcf = model::generate(&model::built_sidecar(), &physics)
                    .map_err(|e| format!("--robot mujoco: {e}"))?;
                let mut robot = MujocoRobot::new(mjcf, physics, &base, &q, dt)
                    .map_err(|e| format!("--robot mujoco: {e}"))?;
                let report = run_live(&mut robot, &mut controller, input, &opts)
                    .map_err(|e| e.to_string())?;
                let mut json = report_json(&report, robot.name(), &input_name);
                // what only a simulated robot can say: whether it fell
                // (pelvis low, or a contact other than the soles)
                json["mujoco"] = serde_json::json!({
                    "fall": robot.fall().map(|f| serde_json::json!({
                        "time_s": f.time,
                        "reason": f.reason.to_string(),
                    })),
                });
                (report, json)
            }
            #[cfg(feature = "ethercat")]
            Backend::Ethercat(iface, cfg) => {
                use crate::ethercat::{EthercatRobot, Transport};
                // the frame I/O thread serves the control thread: real-time too
                let mut cfg = *cfg;
                cfg.io_priority = (rt_priority > 1).then(|| (rt_priority - 5).max(1));
                let mut robot = EthercatRobot::connect(cfg, Transport::Interface(iface.clone()))
                    .map_err(|e| format!("--robot ethercat:{iface}: {e}"))?;
                if let Some(Err(e)) = robot.io_priority() {
                    eprintln!("walkmimic run: warning: the EtherCAT I/O thread: {e}");
                }
                let run = run_live(&mut robot, &mut controller, input, &opts);
                // the orderly shutdown whatever happened
                let down = robot.shutdown();
                let report = run.map_err(|e| e.to_string())?;
                let mut json = report_json(&report, "ethercat", &input_name);
                json["ethercat"] = serde_json::json!({
                    "interface": iface,
                    "stats": robot.stats(),
                    "shutdown": down.err().map(|e| e.to_string()),
                });
                (report, json)
            }
        };
        json["ok"] = serde_json::json!(!matches!(
            report.reason,
            Some(
                StopReason::Controller(_)
                    | StopReason::QpFailed(_)
                    | StopReason::LimitWouldBeCrossed { .. }
                    | StopReason::CommandNotFinite { .. }
                    | StopReason::CommandNotFollowable { .. }
                    | StopReason::JointFault
            )
        ));
        Ok(json)
    })?;
    Ok(result)
}

fn print_summary(j: &serde_json::Value) {
    let g = |p: &str| j.pointer(p).cloned().unwrap_or(serde_json::Value::Null);
    println!(
        "{} ticks, {} overruns ({} deadlines missed, {} of them run late); compute p50 {} µs, p99 {} µs, max {} µs; wake-up latency p99 {} µs, max {} µs",
        g("/ticks"),
        g("/overruns"),
        g("/missed_deadlines"),
        g("/caught_up"),
        g("/compute_us/p50"),
        g("/compute_us/p99"),
        g("/compute_us/max"),
        g("/latency_us/p99"),
        g("/latency_us/max")
    );
    println!(
        "stopped: {} ; steps right {} left {} ; knee mu {} ; walking ticks {}",
        g("/stop_message"),
        g("/steps/right"),
        g("/steps/left"),
        g("/knee_mu"),
        g("/walking_ticks")
    );
    if let Some(r) = j.get("receiver").filter(|r| !r.is_null()) {
        println!("receiver: {r}");
    }
    for w in j["rt_warnings"].as_array().into_iter().flatten() {
        println!("warning: {}", w.as_str().unwrap_or(""));
    }
}
