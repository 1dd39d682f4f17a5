//! `walkmimic sim --input FILE|builtin [--controller imitation|conventional|both]
//! [--report DIR] [--json]`: the whole pipeline at 1 kHz on the kinematic
//! plant, with metrics, a CSV of the time series and plots.
use super::inspect::BvhArgs;
use crate::builtin::{self, GaitParams};
use crate::plant::{KinematicPlant, MAX_DELAY, PlantNoise};
use crate::recording::Recording;
use crate::report::{self, Run, RunInfo};
use crate::sim::{SimError, SimOptions, TickRecord, run_in_thread, simulate_on};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use walkmimic_core::control::controller::Controller;
use walkmimic_core::control::imitation::Mode;

/// Which controllers run.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControllerChoice {
    /// The walking imitation of \[P\] IV.
    Imitation,
    /// The conventional ZMP walking controller of \[P\] V-A.
    Conventional,
    /// Both, one after the other.
    Both,
}

impl ControllerChoice {
    fn modes(self) -> Vec<Mode> {
        match self {
            ControllerChoice::Imitation => vec![Mode::Imitation],
            ControllerChoice::Conventional => vec![Mode::Conventional],
            ControllerChoice::Both => vec![Mode::Imitation, Mode::Conventional],
        }
    }
}

/// Parameters of the built-in human (`--input builtin` only); unset ones
/// keep the built-in defaults.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct GaitArgs {
    /// Built-in human: step length (m; default 0.35).
    #[arg(long, value_name = "M")]
    pub step_length: Option<f64>,
    /// Built-in human: cadence (steps/min; default 75).
    #[arg(long, value_name = "STEPS_PER_MIN")]
    pub cadence: Option<f64>,
    /// Built-in human: length of the walk including standing (s; default 12).
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Built-in human: turn rate (deg/s, positive to the left; default 0).
    #[arg(long, value_name = "DEG_PER_S", allow_hyphen_values = true)]
    pub turn_rate: Option<f64>,
}

impl GaitArgs {
    /// The first flag given that only a walk has (`--duration` is also
    /// the standing person's).
    fn walk_only(&self) -> Option<&'static str> {
        [
            (self.step_length, "--step-length"),
            (self.cadence, "--cadence"),
            (self.turn_rate, "--turn-rate"),
        ]
        .into_iter()
        .find_map(|(v, name)| v.map(|_| name))
    }

    fn any(&self) -> Option<&'static str> {
        self.walk_only().or(self.duration.map(|_| "--duration"))
    }

    /// The built-in defaults with the given overrides.
    pub fn params(&self) -> GaitParams {
        let mut p = GaitParams::default();
        if let Some(v) = self.step_length {
            p.step_length = v;
        }
        if let Some(v) = self.cadence {
            p.cadence = v;
        }
        if let Some(v) = self.duration {
            p.duration = v;
        }
        if let Some(v) = self.turn_rate {
            p.turn_rate = v;
        }
        p
    }
}

/// Plant and controller settings.
#[derive(clap::Args, Debug, Clone)]
pub struct PlantArgs {
    /// Standard deviation of white noise on the measured ZMP (m).
    #[arg(long, value_name = "M", default_value_t = 0.0)]
    pub zmp_noise: f64,
    /// Delay of the measured ZMP (ms, whole control ticks).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub zmp_delay_ms: u32,
    /// Seed of the ZMP noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Scale of the URDF's joint velocity limits (default 1; the paper
    /// released them in simulation for its 35 cm steps).
    #[arg(long, value_name = "X")]
    pub velocity_limit_scale: Option<f64>,
    /// The robot: the kinematic plant, or MuJoCo physics (feature `mujoco`;
    /// default: kinematic for `sim`, MuJoCo when built in for `demo`).
    #[arg(long, value_enum)]
    pub physics: Option<Physics>,
    /// MuJoCo only: a push on the pelvis at its centre of mass,
    /// `START,DURATION,FX,FY` (s, s, N, N; world axes). `4,0.1,0,365` is a
    /// lateral shove of 36.5 N s, 4 s in.
    #[arg(long, value_name = "START,DURATION,FX,FY", value_parser = parse_push, allow_hyphen_values = true)]
    pub push: Option<[f64; 4]>,
    /// MuJoCo only: the controller gets no measured ZMP (no balance
    /// feedback: no \[P\] eq. 15 ZMP term, no lean, no foot stabiliser, no
    /// hip strategy).
    #[arg(long)]
    pub no_balance_feedback: bool,
}

/// `START,DURATION,FX,FY`: four finite numbers, the times not negative.
fn parse_push(s: &str) -> Result<[f64; 4], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("{s:?}: {e} (give START,DURATION,FX,FY in s, s, N, N)"))?;
    let [start, duration, fx, fy] = v[..] else {
        return Err(format!(
            "{s:?}: {} numbers, not 4 (give START,DURATION,FX,FY in s, s, N, N)",
            v.len()
        ));
    };
    if !v.iter().all(|x| x.is_finite()) || start < 0.0 || duration < 0.0 {
        return Err(format!(
            "{s:?}: the start and duration must be finite and not negative, the forces finite"
        ));
    }
    Ok([start, duration, fx, fy])
}

/// Which robot the controller drives.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Physics {
    /// The kinematic plant (joints where commanded, multibody ZMP).
    Kinematic,
    /// MuJoCo: servos, contacts, foot F/T sensors (feature `mujoco`).
    Mujoco,
}

impl Default for PlantArgs {
    fn default() -> Self {
        PlantArgs {
            zmp_noise: 0.0,
            zmp_delay_ms: 0,
            seed: 1,
            velocity_limit_scale: None,
            physics: None,
            push: None,
            no_balance_feedback: false,
        }
    }
}

/// Arguments.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Recording (.mvnx, .bvh, .c3d), `builtin` (the built-in human) or
    /// `standing` (the built-in human standing still for `--duration` s,
    /// default 12).
    #[arg(long, value_name = "FILE|builtin|standing")]
    pub input: String,
    /// Which controller(s) to run.
    #[arg(long, value_enum, default_value_t = ControllerChoice::Both)]
    pub controller: ControllerChoice,
    /// Write metrics.json, timeseries.csv and the PNG plots into DIR.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    /// Print the metrics as JSON (and no progress bar).
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    #[allow(missing_docs)]
    pub gait: GaitArgs,
    #[command(flatten)]
    #[allow(missing_docs)]
    pub plant: PlantArgs,
    #[command(flatten)]
    #[allow(missing_docs)]
    pub bvh: BvhArgs,
}

/// A simple progress bar on stderr (only drawn when stderr is a terminal).
struct Progress {
    label: &'static str,
    total: f64,
    enabled: bool,
    last: Instant,
    start: Instant,
}

impl Progress {
    fn new(label: &'static str, total: f64, enabled: bool) -> Progress {
        let now = Instant::now();
        Progress {
            label,
            total,
            enabled,
            last: now - Duration::from_secs(1),
            start: now,
        }
    }

    fn draw(&self, t: f64) {
        let frac = if self.total > 0.0 {
            (t / self.total).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let width = 30;
        let done = (frac * width as f64).round() as usize;
        let elapsed = self.start.elapsed().as_secs_f64();
        let speed = if elapsed > 0.0 { t / elapsed } else { 0.0 };
        eprint!(
            "\r{:<13}[{}{}] {:>3.0}%  {:.1}/{:.1} s simulated  ({:.0}x real time) ",
            self.label,
            "#".repeat(done),
            "-".repeat(width - done),
            100.0 * frac,
            t,
            self.total,
            speed
        );
    }

    fn tick(&mut self, t: f64) {
        if self.enabled && self.last.elapsed() >= Duration::from_millis(100) {
            self.last = Instant::now();
            self.draw(t);
        }
    }

    fn finish(&self) {
        if self.enabled {
            self.draw(self.total);
            eprintln!();
        }
    }
}

/// Runs one controller on `recording` on the kinematic plant, with a
/// progress bar when `progress` is set. Call on a [`run_in_thread`] thread.
pub fn run_one(
    recording: &Recording,
    options: &SimOptions,
    progress: bool,
) -> Result<Run, SimError> {
    let mut controller = Box::new(Controller::EMPTY);
    controller.init(&options.controller)?;
    let (base, q0) = *controller.initial_pose();
    let dt = options.controller.tracker.qp.dt;
    let mut plant = KinematicPlant::new(base, q0, dt, options.noise)?;
    let span = match (recording.samples.first(), recording.samples.last()) {
        (Some(a), Some(b)) => b.time - a.time,
        _ => 0.0,
    };
    let mut bar = Progress::new(
        report::mode_name(options.controller.mode),
        span + options.tail,
        progress,
    );
    let n = ((span + options.tail) / dt).ceil() as usize + 1;
    let mut zmp_plant = Vec::with_capacity(n);
    let mut com_plant = Vec::with_capacity(n);
    let result = simulate_on(
        recording,
        options,
        &mut controller,
        &mut plant,
        |rec: &TickRecord, p: &KinematicPlant| {
            zmp_plant.push(p.zmp_true());
            let c = p.data().com;
            com_plant.push([c.x, c.y, c.z]);
            bar.tick(rec.t);
        },
    )?;
    bar.finish();
    Ok(Run {
        result,
        zmp_plant,
        com_plant,
    })
}

/// Where the human comes from.
pub enum Input {
    /// A recording file.
    File(PathBuf),
    /// The built-in human with these parameters.
    Builtin(GaitParams),
    /// The built-in human standing still for this long (s).
    Standing(f64),
}

/// What [`execute`] is asked to do.
pub struct Job {
    /// The human.
    pub input: Input,
    /// Controllers, in order.
    pub modes: Vec<Mode>,
    /// Plant and controller settings.
    pub plant: PlantArgs,
    /// Report directory.
    pub report: Option<PathBuf>,
    /// JSON on stdout instead of the table.
    pub json: bool,
    /// BVH loading options.
    pub bvh: BvhArgs,
}

/// The simulation options of `mode` with the command line's settings,
/// checked.
pub fn options_for(mode: Mode, plant: &PlantArgs) -> Result<SimOptions, String> {
    let mut o = SimOptions::new(mode);
    if !(plant.zmp_noise.is_finite() && plant.zmp_noise >= 0.0) {
        return Err(format!(
            "--zmp-noise {} must be a finite, non-negative standard deviation in metres",
            plant.zmp_noise
        ));
    }
    let dt_ms = o.controller.tracker.qp.dt * 1000.0;
    let ticks = (f64::from(plant.zmp_delay_ms) / dt_ms).round() as usize;
    if ticks > MAX_DELAY {
        return Err(format!(
            "--zmp-delay-ms {} exceeds the plant's longest delay, {} ms",
            plant.zmp_delay_ms,
            MAX_DELAY as f64 * dt_ms
        ));
    }
    o.noise = PlantNoise {
        zmp_std: plant.zmp_noise,
        zmp_delay_ticks: ticks,
        seed: plant.seed,
    };
    if let Some(s) = plant.velocity_limit_scale {
        if !(s.is_finite() && s > 0.0) {
            return Err(format!(
                "--velocity-limit-scale {s} must be a positive, finite factor"
            ));
        }
        o.controller.tracker.qp.velocity_limit_scale = s;
    }
    Ok(o)
}

fn load(job: &Job) -> Result<(Recording, String), Box<dyn std::error::Error>> {
    match &job.input {
        Input::Builtin(p) => {
            let rec = builtin::generate(p)?;
            let desc = format!(
                "builtin (step {} m, cadence {} steps/min, duration {} s, turn {} deg/s)",
                p.step_length, p.cadence, p.duration, p.turn_rate
            );
            Ok((rec, desc))
        }
        Input::Standing(duration) => {
            let rec = builtin::standing(*duration).map_err(|e| format!("--input standing: {e}"))?;
            Ok((rec, format!("standing ({duration} s)")))
        }
        Input::File(path) => {
            if !path.exists() {
                return Err(format!(
                    "--input {}: no such file (give a .mvnx, .bvh or .c3d recording, or `builtin`)",
                    path.display()
                )
                .into());
            }
            let rec = job
                .bvh
                .load(path)
                .map_err(|e| format!("--input {}: {e}", path.display()))?;
            if rec.samples.is_empty() {
                return Err(
                    format!("--input {}: the recording has no samples", path.display()).into(),
                );
            }
            Ok((rec, path.display().to_string()))
        }
    }
}

/// Loads the input, runs the controllers, prints and writes the report.
pub fn execute(job: Job) -> super::CliResult {
    let options: Vec<SimOptions> = job
        .modes
        .iter()
        .map(|&m| options_for(m, &job.plant))
        .collect::<Result<_, _>>()?;
    let mujoco_only = [
        (job.plant.push.is_some(), "--push"),
        (job.plant.no_balance_feedback, "--no-balance-feedback"),
    ];
    if let Some((_, flag)) = mujoco_only
        .into_iter()
        .find(|&(given, _)| given && job.plant.physics != Some(Physics::Mujoco))
    {
        return Err(format!(
            "{flag} acts on MuJoCo physics: add --physics mujoco (the kinematic plant \
             puts the joints where they are commanded; nothing pushes it)"
        )
        .into());
    }
    if job.plant.physics == Some(Physics::Mujoco) {
        #[cfg(not(feature = "mujoco"))]
        return Err(
            "--physics mujoco: this walkmimic was built without MuJoCo; run \
                    `bash host/mujoco-setup.sh` and build with `--features mujoco`"
                .into(),
        );
        #[cfg(feature = "mujoco")]
        {
            let (recording, input) = load(&job)?;
            return crate::mujoco::cli::execute(&job, recording, input, options);
        }
    }
    let (recording, input) = load(&job)?;
    let progress = !job.json && std::io::stderr().is_terminal();
    let runs = run_in_thread(move || -> Result<Vec<Run>, SimError> {
        options
            .iter()
            .map(|o| run_one(&recording, o, progress))
            .collect()
    })?;
    let info = RunInfo {
        input,
        zmp_noise_m: job.plant.zmp_noise,
        zmp_delay_ms: f64::from(job.plant.zmp_delay_ms),
    };
    let files = match &job.report {
        Some(dir) => report::write_report(dir, &runs, &info)?,
        None => Vec::new(),
    };
    if job.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&report::summary_json(&runs, &info))?
        );
    } else {
        println!("input: {}", info.input);
        if info.zmp_noise_m > 0.0 || info.zmp_delay_ms > 0.0 {
            println!(
                "ZMP sensor: noise {} m, delay {} ms",
                info.zmp_noise_m, info.zmp_delay_ms
            );
        }
        print!("{}", report::summary_table(&runs));
        if let Some(dir) = &job.report {
            print_files(dir, &files);
        }
    }
    Ok(())
}

fn print_files(dir: &Path, files: &[PathBuf]) {
    let names: Vec<String> = files
        .iter()
        .map(|f| {
            f.file_name().map_or_else(
                || f.display().to_string(),
                |n| n.to_string_lossy().into_owned(),
            )
        })
        .collect();
    println!("report: {}/ ({})", dir.display(), names.join(", "));
    if !cfg!(feature = "plot") {
        println!("(built without the `plot` feature: no PNG plots)");
    }
}

/// Runs it.
pub fn run(a: Args) -> super::CliResult {
    let input = if a.input == "builtin" {
        Input::Builtin(a.gait.params())
    } else if a.input == "standing" {
        if let Some(flag) = a.gait.walk_only() {
            return Err(format!("{flag} applies only to --input builtin").into());
        }
        Input::Standing(a.gait.duration.unwrap_or(12.0))
    } else {
        if let Some(flag) = a.gait.any() {
            return Err(format!("{flag} applies only to --input builtin").into());
        }
        Input::File(PathBuf::from(&a.input))
    };
    execute(Job {
        input,
        modes: a.controller.modes(),
        plant: a.plant,
        report: a.report,
        json: a.json,
        bvh: a.bvh,
    })
}
