//! `impedance`: command-line front end of the impedance project.
//!
//! Exit codes (see [`exit`]): 0 on success (and when the reader of stdout
//! closes the pipe), 1 on a failure at run time (an output that cannot be
//! written, a run that went non-finite), 2 on bad input (a message on
//! stderr names the file, the element or key, and the value).

mod bench;
mod exit;
mod franka;
mod inspect;
mod output;
mod preflight;
mod robot;
mod serve;
mod simulate;

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};

/// The exit codes, as `--help` prints them.
const EXIT_CODES: &str = "Exit status:
  0  success (also when the reader of stdout closes the pipe early)
  1  failure at run time: an output could not be written, a run went non-finite
  2  bad input: a file, key or value that cannot be used (the message names it),
     inputs whose results overflow, wrong arguments";

/// Cartesian impedance control of redundant, flexible-joint robot arms.
#[derive(Parser, Debug)]
#[command(name = "impedance", version, about, after_help = EXIT_CODES)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Evaluate every dynamics quantity of a URDF chain at given joint states
    /// and print them as JSON (the format of the reference fixtures).
    Inspect(inspect::InspectArgs),
    /// Re-create the paper's experiments (Figs. 3-7) in simulation: CSVs,
    /// figures, metrics.json and report.md.
    Reproduce(simulate::ReproduceArgs),
    /// Run one scenario file: a CSV log and summary.json.
    Simulate(simulate::SimulateArgs),
    /// Time the algorithms.
    #[command(subcommand)]
    Bench(BenchCommand),
    /// Serve a virtual robot over its native protocol.
    #[command(subcommand)]
    Serve(ServeCommand),
    /// Run a controller on a robot over its native protocol.
    #[command(subcommand)]
    Run(RunCommand),
}

#[derive(Subcommand, Debug)]
enum RunCommand {
    /// The controller on a Franka FR3 (or the virtual one) over FCI
    /// (protocol version 10) at 1 kHz: the URDF from the robot, gravity left
    /// to the robot, watchdog, torque and rate limits, smooth stop on Ctrl-C.
    Franka(franka::RunFrankaArgs),
}

#[derive(Subcommand, Debug)]
enum ServeCommand {
    /// A virtual Franka Research 3 on FCI (protocol version 10, libfranka
    /// 0.18-0.21): the flexible-joint simulator with the robot's torque loop,
    /// gravity compensation and reflexes.
    Franka(serve::FrankaArgs),
}

#[derive(Subcommand, Debug)]
enum BenchCommand {
    /// Median ns per call of each dynamics algorithm on random configurations.
    Dynamics(bench::DynamicsArgs),
    /// Median ns per controller cycle for every law × projection × damping design.
    Control(bench::ControlArgs),
    /// ns per plant step, real-time factor and accuracy of a 10 s run.
    Sim(simulate::BenchSimArgs),
    /// Round trip of the 1 kHz FCI loop: the client against the virtual FR3
    /// in real-time mode on loopback.
    Franka(franka::BenchFrankaArgs),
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
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return usage(&e),
    };
    let result = match cli.command {
        Command::Inspect(args) => inspect::run(&args),
        Command::Bench(BenchCommand::Dynamics(args)) => bench::run_dynamics(&args),
        Command::Bench(BenchCommand::Control(args)) => bench::run_control(&args),
        Command::Bench(BenchCommand::Sim(args)) => simulate::run_bench_sim(&args),
        Command::Reproduce(args) => simulate::run_reproduce(&args),
        Command::Simulate(args) => simulate::run_simulate(&args),
        Command::Serve(ServeCommand::Franka(args)) => serve::run_franka(&args),
        Command::Run(RunCommand::Franka(args)) => franka::run_franka(&args),
        Command::Bench(BenchCommand::Franka(args)) => franka::run_bench_franka(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => report(&e),
    }
}

/// Help, version or a usage error from the argument parser: clap's exit code
/// (0 for help and version, 2 for wrong arguments), unless printing the help
/// fails.
fn usage(e: &clap::Error) -> ExitCode {
    let printed = e.print();
    if e.use_stderr() {
        return ExitCode::from(exit::Class::BadInput.code());
    }
    match printed {
        Ok(()) => ExitCode::SUCCESS,
        Err(io) => report(&output::stdout_error(io)),
    }
}

/// Prints the error (unless stdout was closed) and returns its exit code.
fn report(e: &anyhow::Error) -> ExitCode {
    let class = exit::class_of(e);
    if class != exit::Class::ClosedPipe {
        // Nothing more can be done if stderr fails too.
        let _ = writeln!(std::io::stderr(), "error: {}", exit::message(e));
    }
    ExitCode::from(class.code())
}
