//! `impedance bench franka`: the round trip of the 1 kHz loop on loopback.
//!
//! A virtual FR3 ([`Server`], wall clock at 1 kHz under `SCHED_FIFO` with
//! locked memory where permitted) and the project's client
//! ([`crate::run`]: the impedance controller holding the start pose, its
//! loop thread under `SCHED_FIFO` too) run in one process on a loopback
//! address. The server times every command from sending the state it
//! answers to receiving it (the round trip: two datagrams, the client's
//! wake-up and its whole cycle); a command that is not there when the next
//! cycle starts is a missed cycle. The client times its cycle from a
//! state's arrival to its command's departure.

use std::net::IpAddr;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use impedance_control::AnyFactory;
use serde::Serialize;

use crate::rt;
use crate::run::{execute, prepare, RunConfig, RunError, RunOptions};
use crate::server::{Clock, ServeError, Server, ServerConfig};

/// Percentiles of the round trip, µs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct RoundTrip {
    /// Median.
    pub p50: f64,
    /// 99th percentile.
    pub p99: f64,
    /// 99.9th percentile.
    pub p999: f64,
    /// Largest.
    pub max: f64,
}

/// The benchmark's figures.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct BenchReport {
    /// Round trip, µs.
    pub round_trip_us: RoundTrip,
    /// Robot cycles of the motion whose command did not arrive in time.
    pub missed_cycles: u64,
    /// Robot cycles of the motion.
    pub cycles: u64,
    /// Median client cycle (state arrival to command departure), ns.
    pub client_cycle_ns: u64,
    /// Longest client cycle, ns.
    pub client_cycle_ns_max: u64,
    /// Seconds of motion.
    pub seconds: f64,
    /// Whether the client loop ran under `SCHED_FIFO`.
    pub realtime_priority: bool,
}

/// Failures of the benchmark.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BenchError {
    /// The server could not start.
    #[error(transparent)]
    Serve(#[from] ServeError),
    /// The client failed.
    #[error(transparent)]
    Run(#[from] RunError),
}

fn percentile(sorted: &[u32], p: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let i = ((sorted.len() - 1) as f64 * p).round() as usize;
    f64::from(sorted[i.min(sorted.len() - 1)])
}

/// The controller of the benchmark: the impedance controller of the
/// paper's experiments holding the start pose.
const CONTROLLER: &str = r#"
[controller]
type = "impedance"
law = "passive"
projection = "n3"
[controller.stiffness]
translational = [2000.0, 2000.0, 2000.0]
rotational = [100.0, 100.0, 100.0]
[controller.damping]
design = "double_diagonalization"
xi = [0.7, 0.7, 0.7, 0.7, 0.7, 0.7]
[controller.nullspace]
stiffness = 5.0
damping = 1.0
"#;

/// Runs the benchmark for `seconds` of motion with the virtual FR3 of
/// `robot` on `bind` (a loopback address).
///
/// # Errors
/// The server or the client fails.
pub fn bench_franka(robot: &Path, bind: IpAddr, seconds: f64) -> Result<BenchReport, BenchError> {
    let mut config = ServerConfig::new(robot);
    config.bind = bind;
    config.clock = Clock::Realtime;
    let mut server = Server::bind(config)?;
    server.record_round_trips((seconds * 1000.0) as usize + 2000);
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let _ = rt::lock_memory();
    let server_thread = std::thread::Builder::new()
        .name("virtual-fr3".into())
        .spawn(move || {
            let _ = rt::fifo_priority(rt::FIFO_PRIORITY);
            while !flag.load(Ordering::Relaxed) {
                server.step();
            }
            server
        })
        .map_err(|e| {
            BenchError::Serve(ServeError::Io {
                op: "thread",
                addr: bind.to_string(),
                message: e.to_string(),
            })
        })?;
    let mut cfg = RunConfig::parse(CONTROLLER, &PathBuf::from("bench-franka.toml"))?;
    cfg.franka.robot = Some(robot.display().to_string());
    let opts = RunOptions {
        host: bind,
        port: impedance_fci::COMMAND_PORT,
        config: cfg,
        scenario: None,
        duration: Some(seconds),
        log_dir: None,
        urdf: None,
        timeout: Duration::from_secs(5),
    };
    let outcome =
        prepare::<AnyFactory>(&opts, Arc::new(AtomicBool::new(false))).map(|p| execute(p, None));
    stop.store(true, Ordering::Relaxed);
    let server = server_thread.join().ok();
    let outcome = outcome?;
    if let Some(e) = outcome.error {
        return Err(e.into());
    }
    let s = outcome.summary.unwrap_or_default();
    let (mut trips, counters) = match &server {
        Some(srv) => (srv.round_trips().to_vec(), srv.robot().counters()),
        None => (Vec::new(), Default::default()),
    };
    trips.sort_unstable();
    Ok(BenchReport {
        round_trip_us: RoundTrip {
            p50: percentile(&trips, 0.5),
            p99: percentile(&trips, 0.99),
            p999: percentile(&trips, 0.999),
            max: trips.last().map_or(0.0, |x| f64::from(*x)),
        },
        missed_cycles: counters
            .commands_expected
            .saturating_sub(counters.commands_received),
        cycles: counters.commands_expected,
        client_cycle_ns: s.franka.cycle_ns_p50,
        client_cycle_ns_max: s.franka.cycle_ns_max,
        seconds,
        realtime_priority: s.franka.realtime_priority,
    })
}
