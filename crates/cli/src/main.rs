//! `impedance`: command-line front end of the impedance project.
//!
//! Exit codes: 0 on success, 2 on bad input (a clear message on stderr
//! names the file, the element and the value), 1 on an internal failure.

mod bench;
mod inspect;
mod robot;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};

/// Cartesian impedance control of redundant, flexible-joint robot arms.
#[derive(Parser, Debug)]
#[command(name = "impedance", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Evaluate every dynamics quantity of a URDF chain at given joint states
    /// and print them as JSON (the format of the reference fixtures).
    Inspect(inspect::InspectArgs),
    /// Time the algorithms.
    #[command(subcommand)]
    Bench(BenchCommand),
}

#[derive(Subcommand, Debug)]
enum BenchCommand {
    /// Median ns per call of each dynamics algorithm on random configurations.
    Dynamics(bench::DynamicsArgs),
}

/// Which robot: a URDF, its end-effector frame and the locked joints.
#[derive(Args, Debug, Clone)]
pub struct RobotArgs {
    /// URDF file.
    #[arg(long)]
    pub urdf: PathBuf,
    /// End-effector frame: any link name of the URDF.
    #[arg(long)]
    pub ee: String,
    /// Hold a joint fixed at a value (rad or m), e.g. `--lock panda_finger_joint1=0.02`.
    /// Joints off the chain to the end effector are locked at 0 unless given here.
    #[arg(long = "lock", value_name = "NAME=VALUE", value_parser = robot::parse_lock)]
    pub locks: Vec<(String, f64)>,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Inspect(args) => inspect::run(&args),
        Command::Bench(BenchCommand::Dynamics(args)) => bench::run_dynamics(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
