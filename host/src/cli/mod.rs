//! The `walkmimic` command line: one module per subcommand.
use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod demo;
mod footprints;
mod inspect;
mod kinematics;
mod model;
mod mvn;
mod pattern;
pub mod qp;
mod replay;
pub mod rt_check;
pub mod run;
pub mod sim;

/// walkmimic: a humanoid robot imitates a walking human, live.
#[derive(Parser, Debug)]
#[command(name = "walkmimic", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Print a human-readable summary of the built-in robot model.
    Model(model::Args),
    /// Forward kinematics, Jacobians and COM at one configuration.
    Kinematics(kinematics::Args),
    /// Summarise a recording (MVNX, BVH, C3D): rate, duration, distance, knee range.
    Inspect(inspect::Args),
    /// Stream a recording as Xsens MVN datagrams, like a live suit.
    Replay(replay::Args),
    /// The Xsens MVN network stream: listen live, decode a saved datagram.
    Mvn(mvn::Args),
    /// The QP solver on qpbenchmark `.npz` problems: solve one, or a table.
    Qp(qp::Args),
    /// Stance phases, strikes and robot footprints of a recording.
    Footprints(footprints::Args),
    /// The walking pattern of a recording (footprints, ZMP, COM); `--plot` draws it.
    Pattern(pattern::Args),
    /// Simulate: a recording (or `builtin`) through the controller(s) on the kinematic plant; metrics, CSV, plots.
    Sim(sim::Args),
    /// The built-in human with both controllers; report in ./walkmimic-report/ and a summary table.
    Demo(demo::Args),
    /// Run the robot live: human input (udp:// or a file) -> controller -> joints, on the real-time thread.
    Run(run::Args),
    /// Measure this machine's wake-up latency at the control period (cyclictest-style histogram).
    RtCheck(rt_check::Args),
}

/// Parses the command line and runs the subcommand.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Model(a) => model::run(a),
        Command::Kinematics(a) => kinematics::run(a),
        Command::Inspect(a) => inspect::run(a),
        Command::Replay(a) => replay::run(a),
        Command::Mvn(a) => mvn::run(a),
        Command::Qp(a) => qp::run(a),
        Command::Footprints(a) => footprints::run_cli(a),
        Command::Pattern(a) => pattern::run_cli(a),
        Command::Sim(a) => sim::run(a),
        Command::Demo(a) => demo::run(a),
        Command::Run(a) => run::run(a),
        Command::RtCheck(a) => rt_check::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("walkmimic: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The error every subcommand returns: a message for the user.
pub type CliResult = Result<(), Box<dyn std::error::Error>>;

/// The real-time options of the commands that spawn a real-time thread
/// (`run`, `rt-check`).
#[derive(clap::Args, Clone, Debug)]
pub struct RtArgs {
    /// SCHED_FIFO priority of the real-time thread (1-99; 0: normal
    /// scheduler).
    #[arg(long, default_value_t = crate::rt::thread::DEFAULT_PRIORITY)]
    pub priority: i32,
    /// CPU to pin the real-time thread to (default: the last one).
    #[arg(long)]
    pub cpu: Option<usize>,
    /// Do not lock memory (mlockall).
    #[arg(long)]
    pub no_mlock: bool,
    /// Fail instead of running without real-time privileges.
    #[arg(long)]
    pub require_rt: bool,
}

impl RtArgs {
    /// The thread configuration named `name`, checked.
    pub fn config(&self, name: &str) -> Result<crate::rt::RtConfig, String> {
        if !(0..=99).contains(&self.priority) {
            return Err(format!("--priority {} is outside 0..=99", self.priority));
        }
        let mut cfg = crate::rt::RtConfig::new(name);
        cfg.priority = (self.priority > 0).then_some(self.priority);
        if self.cpu.is_some() {
            cfg.cpu = self.cpu;
        }
        cfg.lock_memory = !self.no_mlock;
        cfg.require_rt = self.require_rt;
        Ok(cfg)
    }
}
