//! The `walkmimic` command line: one module per subcommand.
use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod inspect;
mod kinematics;
mod model;
mod mvn;
pub mod qp;
mod replay;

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
