//! `impedance run franka` and `impedance bench franka`: the controller on a
//! Franka arm (real, or virtual) over FCI.

use std::net::IpAddr;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Duration;

use anyhow::{anyhow, Result};
use clap::Args;
use impedance_control::AnyFactory;
use impedance_franka::run::{run, RunConfig, RunOptions};
use impedance_franka::{bench, rt};
use impedance_sim::Scenario;

use crate::exit::{bad_input, failure};
use crate::output::outln;

/// Arguments of `run franka`.
#[derive(Args, Debug)]
pub struct RunFrankaArgs {
    /// The robot's address (FCI activated; TCP port 1337 there).
    #[arg(long)]
    pub host: IpAddr,
    /// Controller file: `[controller]` as in a scenario, `[franka]` for the
    /// robot side (collision thresholds, joint impedance, limits, watchdog).
    #[arg(long)]
    pub config: PathBuf,
    /// Scenario whose trajectory, events, duration and log channels to run
    /// (its plant, sensors and controller sections are not used).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Run length, s (default: the scenario's; without a scenario, until Ctrl-C).
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Directory for `<name>.csv` and `summary.json`.
    #[arg(long, value_name = "DIR")]
    pub log: Option<PathBuf>,
    /// URDF to build the model from instead of the one the robot serves.
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// Service port (a robot: 1337).
    #[arg(long, default_value_t = 1337)]
    pub port: u16,
    /// Timeout of each service command, s.
    #[arg(long, default_value_t = 5.0, value_name = "S")]
    pub timeout: f64,
}

/// Arguments of `bench franka`.
#[derive(Args, Debug)]
pub struct BenchFrankaArgs {
    /// Seconds of motion.
    #[arg(long, default_value_t = 60.0)]
    pub seconds: f64,
    /// Loopback address for the virtual FR3.
    #[arg(long, default_value = "127.0.0.90")]
    pub bind: IpAddr,
    /// Robot file of the virtual FR3.
    #[arg(long, default_value = "robots/fr3/fr3.toml")]
    pub robot: PathBuf,
    /// Print one line of JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs `impedance run franka`: the summary on stdout, the error on stderr.
pub fn run_franka(args: &RunFrankaArgs) -> Result<()> {
    let config = RunConfig::load(&args.config).map_err(bad_input)?;
    let scenario = match &args.scenario {
        Some(p) => Some(Scenario::load(p).map_err(bad_input)?),
        None => None,
    };
    if !(args.timeout.is_finite() && args.timeout > 0.0) {
        return Err(bad_input(anyhow!(
            "--timeout: must be positive, found {}",
            args.timeout
        )));
    }
    if config.franka.realtime {
        if let Err(e) = rt::lock_memory() {
            eprintln!("warning: memory not locked ({e}); page faults may delay cycles");
        }
    }
    if let Err(e) = rt::catch_interrupts() {
        eprintln!("warning: Ctrl-C will end the process without a smooth stop ({e})");
    }
    let opts = RunOptions {
        host: args.host,
        port: args.port,
        config,
        scenario,
        duration: args.duration,
        log_dir: args.log.clone(),
        urdf: args.urdf.clone(),
        timeout: Duration::from_secs_f64(args.timeout),
    };
    let outcome = run::<AnyFactory>(&opts, Arc::new(AtomicBool::new(false)));
    if let Some(s) = &outcome.summary {
        outln!("{}", serde_json::to_string_pretty(s)?)?;
        if opts.config.franka.realtime && !s.franka.realtime_priority {
            eprintln!("warning: the control loop ran without real-time priority");
        }
    }
    match outcome.error {
        None => Ok(()),
        Some(e) if e.is_input() => Err(bad_input(e)),
        Some(e) => Err(failure(e)),
    }
}

/// Runs `impedance bench franka`.
pub fn run_bench_franka(args: &BenchFrankaArgs) -> Result<()> {
    if !(args.seconds.is_finite() && args.seconds > 0.0) {
        return Err(bad_input(anyhow!(
            "--seconds: must be positive, found {}",
            args.seconds
        )));
    }
    let r = bench::bench_franka(&args.robot, args.bind, args.seconds).map_err(failure)?;
    if args.json {
        outln!(
            "{}",
            serde_json::json!({
                "round_trip_us": {
                    "p50": r.round_trip_us.p50,
                    "p99": r.round_trip_us.p99,
                    "p999": r.round_trip_us.p999,
                    "max": r.round_trip_us.max,
                },
                "missed_cycles": r.missed_cycles,
                "cycles": r.cycles,
                "client_cycle_ns": r.client_cycle_ns,
            })
        )?;
    } else {
        outln!("{}", serde_json::to_string_pretty(&r)?)?;
    }
    Ok(())
}
