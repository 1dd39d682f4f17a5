//! `walkmimic demo`: the built-in human walks, both controllers imitate it
//! on the kinematic plant, the report goes to `./walkmimic-report/` and a
//! summary table is printed.
use super::sim::{GaitArgs, Input, Job, Physics, PlantArgs, execute};
use std::path::PathBuf;
use walkmimic_core::control::imitation::Mode;

/// Arguments.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Report directory.
    #[arg(long, value_name = "DIR", default_value = "walkmimic-report")]
    pub report: PathBuf,
    /// Print the metrics as JSON instead of the table.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    #[allow(missing_docs)]
    pub gait: GaitArgs,
    #[command(flatten)]
    #[allow(missing_docs)]
    pub plant: PlantArgs,
}

/// Runs it.
pub fn run(mut a: Args) -> super::CliResult {
    // MuJoCo when it is built in, else (said plainly) the kinematic plant
    let physics = *a.plant.physics.get_or_insert(if cfg!(feature = "mujoco") {
        Physics::Mujoco
    } else {
        Physics::Kinematic
    });
    if !cfg!(feature = "mujoco") && !a.json {
        println!(
            "walkmimic demo: MuJoCo is not built in, falling back to the kinematic plant \
             (for physics: `bash host/mujoco-setup.sh`, then build with `--features mujoco`)"
        );
    }
    if !a.json {
        let p = a.gait.params();
        let robot = match physics {
            Physics::Mujoco => "on MuJoCo physics",
            Physics::Kinematic => "on the kinematic plant",
        };
        println!(
            "walkmimic demo: the built-in human ({} m steps at {} steps/min for {} s) imitated by \
             the walking-imitation and the conventional controller {robot}, 1 kHz",
            p.step_length, p.cadence, p.duration
        );
    }
    execute(Job {
        input: Input::Builtin(a.gait.params()),
        modes: vec![Mode::Imitation, Mode::Conventional],
        plant: a.plant,
        report: Some(a.report),
        json: a.json,
        bvh: Default::default(),
    })
}
