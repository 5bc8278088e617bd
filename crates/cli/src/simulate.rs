//! `impedance simulate`, `impedance reproduce` and `impedance bench sim`.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use clap::Args;
use impedance_experiments::reproduce::{reproduce, Options};
use impedance_sim::dynamic::{bench_sim, DynSimulator};
use impedance_sim::{robot_dof, LogMode, Scenario};
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};

use crate::exit::{bad_input, failure};
use crate::output::outln;
use crate::robot::check_dof;

/// Arguments of `impedance simulate`.
#[derive(Args, Debug)]
pub struct SimulateArgs {
    /// Scenario file (TOML).
    scenario: PathBuf,
    /// Output directory for `<name>.csv` and `summary.json`.
    #[arg(long, default_value = "out")]
    out: PathBuf,
}

/// Arguments of `impedance reproduce`.
#[derive(Args, Debug)]
pub struct ReproduceArgs {
    /// Experiments to run (default: all): nullspace,
    /// damping-factorization-0.7, damping-factorization-0.3-1.0-0.3,
    /// damping-double-diag-0.3-1.0-0.3.
    names: Vec<String>,
    /// Output directory.
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Directory of the paper's scenario files.
    #[arg(long, default_value = "scenarios/paper")]
    scenarios: PathBuf,
    /// Instead of the experiments, sweep a parameter: `stiffness` repeats
    /// the damping experiment over the translational stiffness and compares
    /// requested with achieved damping per design; `joint-stiffness`
    /// repeats Figs. 6 and 7 over the joint stiffness (K × 0.5 to 8, K_S
    /// following as 1/√K, and the rigid limit).
    #[arg(long, value_name = "PARAMETER")]
    sweep: Option<String>,
}

/// Arguments of `impedance bench sim`.
#[derive(Args, Debug)]
pub struct BenchSimArgs {
    /// Scenario to time (default: the LWR-like arm with the full impedance
    /// controller and the torque loop for 10 s).
    #[arg(long, default_value = "scenarios/sim/bench-impedance.toml")]
    scenario: PathBuf,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

fn bar(total: u64, label: &str) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::new(total);
    if let Ok(style) = ProgressStyle::with_template("{prefix:>32} [{bar:30}] {percent:>3}%") {
        b.set_style(style.progress_chars("=> "));
    }
    b.set_prefix(label.to_string());
    b
}

/// Checks that a scenario and its robot load, before anything runs: every
/// error here is bad input (the files are read, nothing is written).
fn check_scenario(scenario: &Path) -> Result<()> {
    let sc = Scenario::load(scenario).map_err(bad_input)?;
    let dof = robot_dof(&sc.robot_file).map_err(bad_input)?;
    check_dof(dof, &sc.robot_file)
}

/// Runs `impedance simulate`: the log is streamed to the CSV as the run
/// goes (bounded memory for any duration), the summary printed; a run
/// that failed or wrote non-finite values is a failure (exit 1).
pub fn run_simulate(args: &SimulateArgs) -> Result<()> {
    check_scenario(&args.scenario)?;
    let scenario = Scenario::load(&args.scenario).map_err(bad_input)?;
    let mut sim = DynSimulator::with_log(&scenario, LogMode::Stream).map_err(bad_input)?;
    let pb = bar(1000, &args.scenario.display().to_string());
    let summary = sim.run_to_dir(&args.out, &mut |p| {
        pb.set_position((1000.0 * p.t / p.duration) as u64);
    });
    pb.finish_and_clear();
    let summary = summary?;
    outln!("{}", serde_json::to_string_pretty(&summary)?)?;
    match summary.status.as_str() {
        "completed" => Ok(()),
        "non_finite" => {
            let nf = &summary.non_finite;
            let first = match (&nf.first, nf.first_t) {
                (Some(w), Some(t)) => format!(", the first at t = {t} s in `{w}`"),
                _ => String::new(),
            };
            let fields = if nf.summary_fields.is_empty() {
                String::new()
            } else {
                format!(
                    "; not finite in the summary: {}",
                    nf.summary_fields.join(", ")
                )
            };
            Err(failure(anyhow::anyhow!(
                "{}: the run wrote non-finite values: {} in {} CSV rows, {} controller ticks with non-finite statistics{first}{fields} (summary.json: `non_finite`)",
                args.scenario.display(),
                nf.values,
                nf.rows,
                nf.stats_ticks
            )))
        }
        _ => Err(failure(anyhow::anyhow!(
            "{}: the run failed: {}",
            args.scenario.display(),
            summary.error.unwrap_or_default()
        ))),
    }
}

/// Runs `impedance reproduce`.
pub fn run_reproduce(args: &ReproduceArgs) -> Result<()> {
    let multi = MultiProgress::new();
    let bars = std::sync::Mutex::new(std::collections::HashMap::<String, ProgressBar>::new());
    let progress = |name: &str, f: f64| {
        if let Ok(mut b) = bars.lock() {
            let pb = b
                .entry(name.to_string())
                .or_insert_with(|| multi.add(bar(100, name)));
            pb.set_position((100.0 * f) as u64);
        }
    };
    let opts = Options {
        scenarios: args.scenarios.clone(),
        out: args.out.clone(),
        names: args.names.clone(),
    };
    if let Some(p) = &args.sweep {
        let (n, stem) = match p.as_str() {
            "stiffness" => (
                impedance_experiments::reproduce::sweep_stiffness(&opts, &progress)?.len(),
                "sweep-stiffness",
            ),
            "joint-stiffness" => (
                impedance_experiments::reproduce::sweep_joint_stiffness(&opts, &progress)?.len(),
                "sweep-joint-stiffness",
            ),
            _ => bail!("--sweep {p}: the sweeps are: stiffness, joint-stiffness"),
        };
        if let Ok(b) = bars.lock() {
            for pb in b.values() {
                pb.finish_and_clear();
            }
        }
        outln!(
            "{n} points; wrote {}/{stem}.md, .json, .png, .svg",
            args.out.display()
        )?;
        return Ok(());
    }
    let metrics = reproduce(&opts, &progress)?;
    if let Ok(b) = bars.lock() {
        for pb in b.values() {
            pb.finish_and_clear();
        }
    }
    outln!(
        "{} runs, experiments {:.1} s, total {:.1} s; wrote {}/report.md, {}/metrics.json and the figures",
        metrics.runs.len(),
        metrics.experiments_runtime_s,
        metrics.runtime_s,
        args.out.display(),
        args.out.display()
    )?;
    Ok(())
}

/// Runs `impedance bench sim`.
pub fn run_bench_sim(args: &BenchSimArgs) -> Result<()> {
    check_scenario(&args.scenario)?;
    let b = bench_sim(&args.scenario)?;
    if args.json {
        outln!(
            "{}",
            serde_json::json!({
                "ns_per_step": b.ns_per_step,
                "realtime_factor": b.realtime_factor,
                "max_q_error_rad": b.max_q_error_rad,
                "plant_hz": b.plant_hz,
            })
        )?;
    } else {
        outln!("{}", serde_json::to_string_pretty(&b)?)?;
    }
    Ok(())
}
