//! One scenario as one point of a sweep: a base scenario with overrides,
//! run to the end, and the metrics of its setpoint steps (from
//! [`crate::metrics::step_metrics`], as `reproduce` measures them), its
//! largest commanded torque and its run time. `reproduce --sweep` and the
//! Python package's `sweep` both measure their runs here.

use std::path::Path;
use std::time::Instant;

use impedance_sim::{DynSimulator, Log, Scenario, ScenarioSpec, SimError};
use serde::Serialize;

use crate::metrics::{step_metrics, StepMetrics};

/// The Cartesian axes, in log order.
const AXES: [&str; 3] = ["x", "y", "z"];

/// One setpoint step of a scenario's trajectory along one axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepSpec {
    /// The axis, 0 = x, 1 = y, 2 = z.
    pub axis: usize,
    /// Start of the step's segment, s.
    pub t_start: f64,
    /// End of the segment, s.
    pub t_end: f64,
    /// The step of the setpoint along `axis`, m.
    pub step: f64,
}

/// The steps of a scenario's trajectory: one per segment and axis whose
/// `offset` (m, relative to the start pose) changes, in segment order.
pub fn step_schedule(sc: &Scenario) -> Vec<StepSpec> {
    let mut t = 0.0;
    let mut prev = [0.0; 3];
    let mut out = Vec::new();
    for seg in &sc.spec.trajectory {
        let off = seg.offset.unwrap_or(prev);
        for (axis, (o, p)) in off.iter().zip(prev).enumerate() {
            if (o - p).abs() > 1e-9 {
                out.push(StepSpec {
                    axis,
                    t_start: t,
                    t_end: t + seg.duration,
                    step: o - p,
                });
            }
        }
        prev = off;
        t += seg.duration;
    }
    out
}

/// The logged end-effector position per axis (`x_x[m]`, `x_y[m]`,
/// `x_z[m]`), m, and the time column, s.
fn positions(log: &Log) -> Result<(Vec<f64>, [Vec<f64>; 3]), String> {
    let col = |name: &str| {
        log.column(name)
            .map(|c| log.series(c).collect::<Vec<f64>>())
            .ok_or_else(|| format!("the log has no column `{name}` (log the `x` channel)"))
    };
    Ok((
        col("t[s]")?,
        [col("x_x[m]")?, col("x_y[m]")?, col("x_z[m]")?],
    ))
}

/// The metrics of each step of the scenario's schedule, from its log.
///
/// # Errors
/// The log lacks the time or the end-effector position.
pub fn log_step_metrics(sc: &Scenario, log: &Log) -> Result<Vec<(StepSpec, StepMetrics)>, String> {
    let (t, pos) = positions(log)?;
    Ok(step_schedule(sc)
        .into_iter()
        .map(|s| {
            let others = [&pos[(s.axis + 1) % 3][..], &pos[(s.axis + 2) % 3][..]];
            let m = step_metrics(&t, &pos[s.axis], others, s.t_start, s.t_end, s.step);
            (s, m)
        })
        .collect())
}

/// One step's metrics with the step.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct StepResult {
    /// `x`, `y` or `z`.
    pub axis: String,
    /// Start of the step, s.
    pub t_start_s: f64,
    /// End of its segment, s.
    pub t_end_s: f64,
    /// The step, m.
    pub step_m: f64,
    /// Its metrics.
    #[serde(flatten)]
    pub metrics: StepMetrics,
}

/// The metrics of one run.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct RunMetrics {
    /// The scenario's name.
    pub scenario: String,
    /// `completed` or `failed`.
    pub status: String,
    /// The error of a failed run.
    pub error: Option<String>,
    /// Each step of the trajectory with its metrics.
    pub steps: Vec<StepResult>,
    /// The largest overshoot of the steps, %; `None` without steps.
    pub overshoot_pct: Option<f64>,
    /// The smallest damping ratio estimated from the steps' overshoot.
    pub xi_estimated: Option<f64>,
    /// The longest 2 % settling time of the steps, s.
    pub settling_time_s: Option<f64>,
    /// The largest steady-state error of the steps, mm.
    pub steady_state_error_mm: Option<f64>,
    /// The largest `|τ_d|` commanded over all joints and cycles, N·m.
    pub max_torque_nm: f64,
    /// Simulated time, s.
    pub simulated_s: f64,
    /// Wall time of the simulation loop, s (the one number that differs
    /// between runs of the same point).
    pub runtime_s: f64,
}

fn fold(steps: &[StepResult], f: impl Fn(&StepMetrics) -> f64, max: bool) -> Option<f64> {
    steps
        .iter()
        .map(|s| f(&s.metrics))
        .reduce(|a, b| if max { a.max(b) } else { a.min(b) })
}

/// Runs a scenario to the end and measures it. A run that fails on the
/// way (a non-finite state) is returned with `status = "failed"` and no
/// steps.
///
/// # Errors
/// The scenario cannot be set up (robot, controller, events), or its log
/// lacks the end-effector position.
pub fn run_metrics(sc: &Scenario) -> Result<RunMetrics, SimError> {
    let mut sim = DynSimulator::new(sc)?;
    let start = Instant::now();
    let result = sim.run(&mut |_| {});
    let runtime_s = start.elapsed().as_secs_f64();
    let max_torque_nm = sim
        .summary(runtime_s)
        .stats
        .max_tau_d_nm
        .iter()
        .copied()
        .fold(0.0, f64::max);
    let (status, error, steps) = match result {
        Ok(_) => {
            let steps = log_step_metrics(sc, sim.log())
                .map_err(|m| SimError::invalid(&sc.file.display().to_string(), "log", m))?
                .into_iter()
                .map(|(s, metrics)| StepResult {
                    axis: AXES[s.axis].to_string(),
                    t_start_s: s.t_start,
                    t_end_s: s.t_end,
                    step_m: s.step,
                    metrics,
                })
                .collect();
            ("completed", None, steps)
        }
        Err(e) => ("failed", Some(e.to_string()), Vec::new()),
    };
    Ok(RunMetrics {
        scenario: sc.name.clone(),
        status: status.into(),
        error,
        overshoot_pct: fold(&steps, |m| m.overshoot_pct, true),
        xi_estimated: fold(&steps, |m| m.xi_estimated, false),
        settling_time_s: fold(&steps, |m| m.settling_time_s, true),
        steady_state_error_mm: fold(&steps, |m| m.steady_state_error_mm, true),
        steps,
        max_torque_nm,
        simulated_s: sim.time(),
        runtime_s,
    })
}

/// Merges `overrides` into the scenario table `base`: a table merges key
/// by key (recursively), any other value replaces the base's; a key with
/// dots (`controller.stiffness.translational`) names a nested table.
///
/// # Errors
/// A dotted key that runs through a value that is not a table, naming it.
pub fn apply_overrides(base: &mut toml::Table, overrides: &toml::Table) -> Result<(), String> {
    for (key, value) in overrides {
        let mut parts = key.split('.').peekable();
        let mut table = &mut *base;
        let mut path = String::new();
        while let Some(part) = parts.next() {
            if !path.is_empty() {
                path.push('.');
            }
            path.push_str(part);
            if parts.peek().is_none() {
                match (table.get_mut(part), value) {
                    (Some(toml::Value::Table(t)), toml::Value::Table(o)) => {
                        apply_overrides(t, o).map_err(|e| format!("{path}.{e}"))?;
                    }
                    _ => {
                        table.insert(part.to_string(), value.clone());
                    }
                }
            } else {
                let next = table
                    .entry(part.to_string())
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()));
                table = next
                    .as_table_mut()
                    .ok_or_else(|| format!("{path}: not a table, cannot hold `{key}`"))?;
            }
        }
    }
    Ok(())
}

/// The scenario `base` (a parsed scenario table, resolved as if read from
/// `path`) with `overrides` merged in ([`apply_overrides`]).
///
/// # Errors
/// An override that does not fit, or a scenario error (naming the key).
pub fn scenario_with_overrides(
    base: &toml::Table,
    overrides: &toml::Table,
    path: &Path,
) -> Result<Scenario, SimError> {
    let mut table = base.clone();
    apply_overrides(&mut table, overrides).map_err(|m| {
        let key = m.split(':').next().unwrap_or_default().to_string();
        SimError::invalid(&path.display().to_string(), key, m)
    })?;
    let spec: ScenarioSpec =
        toml::Value::Table(table)
            .try_into()
            .map_err(|e: toml::de::Error| SimError::Toml {
                file: path.display().to_string(),
                message: e.to_string().trim_end().to_string(),
            })?;
    Scenario::from_spec(spec, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> toml::Table {
        text.parse().expect("TOML")
    }

    #[test]
    fn overrides_merge_tables_and_replace_values() {
        let mut base = table(
            "duration = 1.0\n[controller]\ntype = \"impedance\"\n[controller.stiffness]\ntranslational = [1, 2, 3]\nrotational = [4, 5, 6]\n",
        );
        let o = table(
            "duration = 2.0\n\"controller.damping.design\" = \"factorization\"\n[controller.stiffness]\ntranslational = [7, 8, 9]\n",
        );
        apply_overrides(&mut base, &o).expect("merges");
        let expected = table(
            "duration = 2.0\n[controller]\ntype = \"impedance\"\n[controller.stiffness]\ntranslational = [7, 8, 9]\nrotational = [4, 5, 6]\n[controller.damping]\ndesign = \"factorization\"\n",
        );
        assert_eq!(base, expected);
        let e = apply_overrides(&mut base, &table("\"duration.x\" = 1\n")).expect_err("no table");
        assert!(e.starts_with("duration:"), "{e}");
    }
}
