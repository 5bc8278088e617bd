//! Metrics of the runs: the null-space phases, the step responses of the
//! damping experiments (with the linearised closed loop from `eigen`), and
//! the setup and timing of each run, read from the logs and scenarios.

use impedance_control::{ControllerConfig, Settings};
use impedance_sim::{Log, Scenario};
use serde_json::json;

use super::eigen::{eigen_entries, joint_stiffness_entries, period_predictions};
use super::figures;
use super::output::Outputs;
use super::run::{controller_config, RunResult, Variant};
use super::{run_error, Options, ReproduceError, AXES};
use crate::metrics::{phase_metrics, DampingMetrics, Metrics, PhaseMetrics, StepMetrics};

/// Time left out at the start of each null-space phase (build-up and
/// switching transient), s.
const SETTLE_S: f64 = 1.0;

/// The metrics of all runs; writes the figures as it goes.
pub(super) fn measure(
    opts: &Options,
    results: &[RunResult],
    out: &Outputs<'_>,
) -> Result<Metrics, ReproduceError> {
    let mut metrics = Metrics::default();
    let null_runs: Vec<&RunResult> = results
        .iter()
        .filter(|r| r.spec.experiment == "nullspace")
        .collect();
    if !null_runs.is_empty() {
        metrics.nullspace = nullspace_metrics(&null_runs, out)?;
        metrics.nullspace_modes = period_predictions(opts)?;
    }
    let is_damping = |r: &&RunResult| r.spec.experiment.starts_with("damping");
    for r in results.iter().filter(is_damping) {
        metrics.damping.extend(damping_metrics(r, out)?);
    }
    if results.iter().any(|r| is_damping(&r)) {
        metrics.eigen = eigen_entries(opts)?;
        metrics.joint_stiffness = joint_stiffness_entries(opts)?;
    }
    if let Some(r) = results.first() {
        metrics.compensation = compensation_entry(&r.spec.scenario)?;
    }
    for r in results {
        metrics
            .setup
            .entry(r.spec.experiment.clone())
            .or_insert_with(|| setup_entry(&r.spec.scenario));
        metrics.runs.push(run_entry(r));
    }
    Ok(metrics)
}

/// How an experiment's scenario set it up: start pose and, where the
/// controller has one, the null-space excitation limit.
fn setup_entry(sc: &Scenario) -> serde_json::Value {
    let spec = &sc.spec;
    let amplitude = spec
        .controller
        .get("nullspace")
        .and_then(|n| n.get("amplitude"))
        .and_then(|a| a.as_float().or_else(|| a.as_integer().map(|i| i as f64)));
    json!({
        "q0_deg": spec.initial.q_deg,
        "nullspace_amplitude_rad": amplitude,
    })
}

/// The robot's friction compensation, its passivity margin and the joint
/// stiffness, from the robot file of `sc`.
fn compensation_entry(sc: &Scenario) -> Result<serde_json::Value, ReproduceError> {
    let robot =
        impedance_sim::load_robot::<7>(&sc.robot_file).map_err(|e| run_error(&sc.name, e))?;
    let p = &robot.params;
    let c = &p.compensation;
    let margin = c.observer_passivity_margin(&p.b, &p.viscous);
    let joint = margin.imin();
    Ok(json!({
        "observer_gain_per_s": c.observer_gain,
        "torque_period_s": 1.0 / sc.spec.rates.torque,
        "passivity_margin_min": margin[joint],
        "passivity_margin_joint": joint + 1,
        "feedforward_smoothing_rad_per_s": c.smoothing,
        "friction_smoothing_rad_per_s": p.friction_eps,
        "joint_stiffness_n_m_per_rad": p.k.as_slice(),
    }))
}

/// How far the signed null-space coordinate of a run moved from its start
/// to its end, rad (`null` if the log has none).
fn null_drift(log: &Log) -> Option<f64> {
    let c = col(log, "null_coord[rad]").ok()?;
    Some((c.last()? - c.first()?).abs())
}

/// Simulated and wall time of a run, and the events its controller refused.
fn run_entry(r: &RunResult) -> serde_json::Value {
    json!({
        "null_drift_rad": null_drift(&r.log),
        "name": r.spec.name,
        "variant": r.spec.variant.key(),
        "simulated_s": r.spec.scenario.spec.duration,
        "wall_s": r.wall_s,
        "realtime_factor": r.spec.scenario.spec.duration / r.wall_s.max(1e-9),
        "event_errors": r.event_errors,
    })
}

// ---------------------------------------------------------------------------
// Log columns
// ---------------------------------------------------------------------------

/// Series of a log by column name.
fn col(log: &Log, name: &str) -> Result<Vec<f64>, String> {
    log.column(name)
        .map(|c| log.series(c).collect())
        .ok_or_else(|| format!("the log has no column `{name}`"))
}

/// The logged end-effector position, one series per axis, m.
fn positions(log: &Log) -> Result<Vec<Vec<f64>>, String> {
    AXES.iter()
        .map(|a| col(log, &format!("x_{a}[m]")))
        .collect()
}

/// Translational error norm, m, per row.
fn error_norm(log: &Log) -> Result<Vec<f64>, String> {
    let (ex, ey, ez) = (
        col(log, "e_x[m]")?,
        col(log, "e_y[m]")?,
        col(log, "e_z[m]")?,
    );
    Ok(ex
        .iter()
        .zip(&ey)
        .zip(&ez)
        .map(|((a, b), c)| (a * a + b * b + c * c).sqrt())
        .collect())
}

// ---------------------------------------------------------------------------
// Null space
// ---------------------------------------------------------------------------

/// The logged signals of a null-space run.
pub(super) struct NullTraces {
    /// Time, s.
    pub(super) t: Vec<f64>,
    /// `‖e_x‖_t`, translational error norm, m.
    pub(super) e_norm: Vec<f64>,
    /// `‖V (q − q_N)‖₂`, rad.
    pub(super) null_error: Vec<f64>,
    /// The signed null-space coordinate, rad.
    pub(super) null_coord: Vec<f64>,
}

impl NullTraces {
    fn read(log: &Log) -> Result<Self, String> {
        Ok(NullTraces {
            t: col(log, "t[s]")?,
            e_norm: error_norm(log)?,
            null_error: col(log, "null_error[rad]")?,
            null_coord: col(log, "null_coord[rad]")?,
        })
    }

    /// The signals the figures draw.
    fn series(&self) -> figures::NullSeries<'_> {
        figures::NullSeries {
            t: &self.t,
            e_norm: &self.e_norm,
            null_error: &self.null_error,
        }
    }

    /// Phase metrics of projection `p` over `[t0, t1]`.
    fn phase(&self, p: &str, t0: f64, t1: f64) -> PhaseMetrics {
        phase_metrics(
            p,
            &self.t,
            &self.e_norm,
            &self.null_error,
            &self.null_coord,
            t0,
            t1,
        )
    }
}

/// The null-space record of `metrics.json`: per variant (`observer`, the
/// primary runs; `uncompensated`; `nofriction`) the phases of the switching
/// run (`phases`) and the single-projection runs (`single`). Writes each
/// switching run's figure and the figure of the single runs of the primary
/// and the friction-free variant.
fn nullspace_metrics(
    results: &[&RunResult],
    out: &Outputs<'_>,
) -> Result<serde_json::Value, ReproduceError> {
    let mut value = serde_json::Map::new();
    for v in Variant::ALL {
        let runs: Vec<&&RunResult> = results.iter().filter(|r| r.spec.variant == v).collect();
        if runs.is_empty() {
            continue;
        }
        let mut entry = serde_json::Map::new();
        let mut singles: Vec<PhaseMetrics> = Vec::new();
        let mut single_traces: Vec<(&str, NullTraces)> = Vec::new();
        for r in runs {
            let traces = NullTraces::read(&r.log).map_err(|m| run_error(&r.spec.name, m))?;
            let duration = r.spec.scenario.spec.duration;
            match r.spec.single {
                Some(p) => {
                    singles.push(traces.phase(p.name(), SETTLE_S, duration));
                    single_traces.push((p.name(), traces));
                }
                None => {
                    let switches = switches(&r.spec.scenario);
                    let phases = switched_phases(&traces, &switches, duration);
                    let markers = figures::switch_markers(&switches);
                    out.stack(
                        &r.spec.name,
                        &figures::nullspace_switched(&traces.series(), markers, v.label()),
                    )?;
                    entry.insert("phases".into(), to_json(&phases));
                }
            }
        }
        if !single_traces.is_empty() {
            if v != Variant::Uncompensated {
                let series: Vec<_> = single_traces
                    .iter()
                    .map(|(p, tr)| (*p, tr.series()))
                    .collect();
                out.stack(
                    &format!("nullspace-single{}", v.suffix()),
                    &figures::nullspace_single(&series, v.label()),
                )?;
            }
            entry.insert("single".into(), to_json(&singles));
        }
        value.insert(v.key().into(), serde_json::Value::Object(entry));
    }
    Ok(serde_json::Value::Object(value))
}

fn to_json(phases: &[PhaseMetrics]) -> serde_json::Value {
    serde_json::to_value(phases).unwrap_or_default()
}

/// Start time and projection of each phase of a switching run: N1 from 0,
/// then one phase per switching event.
fn switches(sc: &Scenario) -> Vec<(f64, String)> {
    let mut bounds = vec![(0.0, "N1".to_string())];
    for ev in &sc.spec.events {
        let t = ev.get("t").and_then(|v| v.as_float()).unwrap_or(0.0);
        let p = ev
            .get("projection")
            .and_then(|v| v.as_str())
            .unwrap_or("?")
            .to_uppercase();
        bounds.push((t, p));
    }
    bounds
}

/// Metrics of each phase between the switches, leaving out its first
/// [`SETTLE_S`]; the last phase ends at `duration`, s.
fn switched_phases(
    traces: &NullTraces,
    switches: &[(f64, String)],
    duration: f64,
) -> Vec<PhaseMetrics> {
    switches
        .iter()
        .enumerate()
        .map(|(k, (t0, p))| {
            let t1 = switches.get(k + 1).map_or(duration, |b| b.0);
            traces.phase(p, t0 + SETTLE_S, t1)
        })
        .collect()
}

// ---------------------------------------------------------------------------
// Damping
// ---------------------------------------------------------------------------

/// A damping run's log and controller, and the metrics of each of its steps.
pub(super) struct StepRun {
    /// Time, s.
    pub(super) t: Vec<f64>,
    /// End-effector position per axis, m.
    pub(super) pos: Vec<Vec<f64>>,
    /// The controller configuration of the scenario.
    pub(super) cfg: ControllerConfig,
    /// The settings it gives.
    pub(super) settings: Settings<7>,
    /// The stepped axis and the metrics of each step, in schedule order.
    pub(super) steps: Vec<(usize, StepMetrics)>,
}

/// Reads a damping run and measures each step of its schedule.
pub(super) fn step_run(r: &RunResult) -> Result<StepRun, ReproduceError> {
    let err = |m: String| run_error(&r.spec.name, m);
    let t = col(&r.log, "t[s]").map_err(err)?;
    let pos = positions(&r.log).map_err(err)?;
    let cfg = controller_config(&r.spec.scenario).map_err(err)?;
    let settings = cfg.settings::<7>().map_err(|e| err(e.to_string()))?;
    let steps = crate::runs::log_step_metrics(&r.spec.scenario, &r.log)
        .map_err(err)?
        .into_iter()
        .map(|(s, m)| (s.axis, m))
        .collect();
    Ok(StepRun {
        t,
        pos,
        cfg,
        settings,
        steps,
    })
}

/// The step metrics of a damping run, per step; writes its figure.
fn damping_metrics(
    r: &RunResult,
    out: &Outputs<'_>,
) -> Result<Vec<DampingMetrics>, ReproduceError> {
    let run = step_run(r)?;
    let design = run.settings.design.name();
    let rows = run
        .steps
        .iter()
        .map(|(axis, m)| DampingMetrics {
            experiment: r.spec.experiment.clone(),
            design: design.to_string(),
            axis: AXES[*axis].to_string(),
            xi_requested: run.settings.xi[*axis],
            friction: r.spec.variant.friction(),
            compensation: r.spec.variant.compensation().name().to_string(),
            step: m.clone(),
        })
        .collect();
    let xi = [run.settings.xi[0], run.settings.xi[1], run.settings.xi[2]];
    let fig = figures::damping(design, xi, r.spec.variant.label(), &run.t, &run.pos);
    out.figure(&r.spec.name, &fig)?;
    Ok(rows)
}
