//! Metrics of logged responses: step responses (overshoot, damping ratio,
//! settling time, steady-state error, cross-coupling) and null-space
//! oscillation phases (Cartesian error, amplitude, period); and the records
//! they are kept in: [`Metrics`] (`metrics.json`, read by the report) and
//! [`SweepPoint`] (`sweep-stiffness.json`).

use serde::{Deserialize, Serialize};

use crate::analysis::{ModeRatio, NullspaceMode};

/// Damping ratio from the fractional overshoot of a second-order step
/// response, `ξ = −ln(OS) / √(π² + ln²(OS))`; 1 for no overshoot.
pub fn xi_from_overshoot(os: f64) -> f64 {
    if os <= 0.0 {
        return 1.0;
    }
    let l = os.ln();
    -l / (std::f64::consts::PI * std::f64::consts::PI + l * l).sqrt()
}

/// The fractional overshoot of a second-order system with damping ratio
/// `xi < 1`: `exp(−π ξ / √(1 − ξ²))`; 0 for `ξ ≥ 1`.
pub fn overshoot_from_xi(xi: f64) -> f64 {
    if xi >= 1.0 {
        0.0
    } else {
        (-std::f64::consts::PI * xi / (1.0 - xi * xi).sqrt()).exp()
    }
}

/// Metrics of one step along one axis.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct StepMetrics {
    /// `(peak − final) / (final − initial)`, %, ≥ 0.
    pub overshoot_pct: f64,
    /// Damping ratio estimated from the overshoot.
    pub xi_estimated: f64,
    /// Time after the step until the response stays within 2 % of the step
    /// around its final value, s.
    pub settling_time_s: f64,
    /// `|final − commanded|`, mm.
    pub steady_state_error_mm: f64,
    /// Peak motion of the other two axes during the step window, mm.
    pub max_cross_coupling_mm: f64,
    /// Cross-coupling left at the end of the window (mean of its last
    /// 0.3 s, largest of the two axes), mm: shows that it decays.
    pub final_cross_coupling_mm: f64,
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 {
        f64::NAN
    } else {
        s / n as f64
    }
}

/// Step metrics of `y` (along the stepped axis) and `others` (the other two
/// axes), all positions in m, sampled at `t`; the setpoint steps by
/// `step` m at `t_step` and holds until `t_end`.
pub fn step_metrics(
    t: &[f64],
    y: &[f64],
    others: [&[f64]; 2],
    t_step: f64,
    t_end: f64,
    step: f64,
) -> StepMetrics {
    let idx = |tt: f64| t.partition_point(|x| *x < tt);
    let (i0, i1) = (idx(t_step), idx(t_end).min(t.len()));
    let before = mean((idx(t_step - 0.2)..i0).map(|k| y[k]));
    let tail_start = idx(t_end - 0.3);
    let final_value = mean((tail_start..i1).map(|k| y[k]));
    let sign = step.signum();
    let peak = (i0..i1)
        .map(|k| sign * (y[k] - before))
        .fold(f64::NEG_INFINITY, f64::max);
    let travel = sign * (final_value - before);
    let overshoot = ((peak - travel) / travel).max(0.0);
    let band = 0.02 * step.abs();
    let mut settle = 0.0;
    for k in (i0..i1).rev() {
        if (y[k] - final_value).abs() > band {
            settle = t[(k + 1).min(i1 - 1)] - t_step;
            break;
        }
    }
    let mut cross = 0.0_f64;
    let mut cross_final = 0.0_f64;
    for o in others {
        let o0 = o[i0.saturating_sub(1)];
        for &v in &o[i0..i1] {
            cross = cross.max((v - o0).abs());
        }
        cross_final = cross_final.max(mean((tail_start..i1).map(|k| o[k] - o0)).abs());
    }
    StepMetrics {
        overshoot_pct: 100.0 * overshoot,
        xi_estimated: xi_from_overshoot(overshoot),
        settling_time_s: settle,
        steady_state_error_mm: 1000.0 * (travel - step.abs()).abs(),
        max_cross_coupling_mm: 1000.0 * cross,
        final_cross_coupling_mm: 1000.0 * cross_final,
    }
}

/// Metrics of one phase of the null-space experiment.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct PhaseMetrics {
    /// `N1`, `N2` or `N3`.
    pub projection: String,
    /// Start and end of the window evaluated, s.
    pub window_s: [f64; 2],
    /// Largest `‖e_x‖_t` (translational error), mm.
    pub max_cart_error_mm: f64,
    /// RMS of `‖e_x‖_t`, mm.
    pub rms_cart_error_mm: f64,
    /// Largest `‖V (q − q_N)‖₂`, rad.
    pub nullspace_amplitude_rad: f64,
    /// Mean period of the null-space oscillation (upward zero crossings of
    /// the signed null-space coordinate about its mean), s; `null` if fewer
    /// than two crossings.
    pub period_s: Option<f64>,
    /// Half the peak-to-peak excursion of the signed null-space coordinate
    /// over the last [`FINAL_WINDOW_S`] of the window, rad: whether the
    /// oscillation is still there at its end.
    #[serde(default)]
    pub final_amplitude_rad: f64,
}

/// The end of a phase over which [`PhaseMetrics::final_amplitude_rad`] is
/// measured, s.
pub const FINAL_WINDOW_S: f64 = 2.0;

/// Phase metrics over `[t0, t1]` from the translational error norm (m), the
/// projected joint error (rad) and the signed null-space coordinate (rad).
pub fn phase_metrics(
    projection: &str,
    t: &[f64],
    e_norm: &[f64],
    null_err: &[f64],
    null_coord: &[f64],
    t0: f64,
    t1: f64,
) -> PhaseMetrics {
    let idx = |tt: f64| t.partition_point(|x| *x < tt);
    let (i0, i1) = (idx(t0), idx(t1).min(t.len()));
    let e = &e_norm[i0..i1];
    let max = e.iter().copied().fold(0.0, f64::max);
    let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len().max(1) as f64).sqrt();
    let amp = null_err[i0..i1].iter().copied().fold(0.0, f64::max);
    let c = &null_coord[i0..i1];
    let m = mean(c.iter().copied());
    let mut crossings = Vec::new();
    for k in 1..c.len() {
        let (a, b) = (c[k - 1] - m, c[k] - m);
        if a < 0.0 && b >= 0.0 {
            let f = a / (a - b);
            crossings.push(t[i0 + k - 1] + f * (t[i0 + k] - t[i0 + k - 1]));
        }
    }
    let period = if crossings.len() >= 2 {
        Some((crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64)
    } else {
        None
    };
    let tail = &c[idx(t1 - FINAL_WINDOW_S).clamp(i0, i1) - i0..];
    let (lo, hi) = tail
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(*x), b.max(*x))
        });
    let final_amplitude = if tail.is_empty() {
        0.0
    } else {
        0.5 * (hi - lo)
    };
    PhaseMetrics {
        projection: projection.to_string(),
        window_s: [t0, t1],
        max_cart_error_mm: 1000.0 * max,
        rms_cart_error_mm: 1000.0 * rms,
        nullspace_amplitude_rad: amp,
        period_s: period,
        final_amplitude_rad: final_amplitude,
    }
}

/// Per-axis step metrics with their context, as in `metrics.json`.
#[derive(Clone, Debug, Serialize)]
pub struct DampingMetrics {
    /// Experiment.
    pub experiment: String,
    /// `factorization` or `double_diagonalization`.
    pub design: String,
    /// `x`, `y` or `z`.
    pub axis: String,
    /// ξ requested on that axis.
    pub xi_requested: f64,
    /// Motor friction on.
    pub friction: bool,
    /// The torque loop's friction compensation (`none`, `feedforward`,
    /// `observer`).
    pub compensation: String,
    /// The step's metrics.
    #[serde(flatten)]
    pub step: StepMetrics,
}

/// Closed-loop damping ratios of one design and ξ set.
#[derive(Clone, Debug, Serialize)]
pub struct EigenEntry {
    /// Design.
    pub design: String,
    /// ξ per axis requested.
    pub xi_requested: [f64; 6],
    /// Rigid reduced model (4).
    pub rigid_reduced: Vec<ModeRatio>,
    /// Flexible joints with the torque loop.
    pub flexible: Vec<ModeRatio>,
}

/// The null-space mode of one projection, linearised on both plants.
#[derive(Clone, Debug, Serialize)]
pub struct PeriodPrediction {
    /// `N1`, `N2` or `N3`.
    pub projection: String,
    /// On the rigid reduced model (4).
    pub rigid_reduced: NullspaceMode,
    /// On the flexible-joint model with the torque loop.
    pub flexible: NullspaceMode,
}

/// One design and joint stiffness of the joint-stiffness analysis: the
/// Cartesian modes of the damping experiment's closed loop linearised on
/// the flexible plant with `K ← s K`, `K_S ← K_S / √s`, `D ← √s D`, or
/// with `K_S` and `D` held (`scale` = `None`: the rigid limit, the reduced
/// model (4)).
#[derive(Clone, Debug, Serialize)]
pub struct JointStiffnessPoint {
    /// Design.
    pub design: String,
    /// ξ per axis requested.
    pub xi_requested: [f64; 6],
    /// The factor `s` on the robot file's joint stiffness; `None` for the
    /// rigid limit.
    pub scale: Option<f64>,
    /// Whether `K_S` and `D` follow the joint stiffness (`false`: held at
    /// the robot file's values, to separate the torque loop's lag from the
    /// joint elasticity).
    pub k_s_follows: bool,
    /// The six Cartesian modes.
    pub modes: Vec<ModeRatio>,
}

/// Everything the reproduction measured.
#[derive(Clone, Debug, Serialize, Default)]
pub struct Metrics {
    /// Null-space experiment: the switching run's phases and the single runs.
    pub nullspace: serde_json::Value,
    /// Step metrics per damping run and axis.
    pub damping: Vec<DampingMetrics>,
    /// Closed-loop eigenvalue analysis at the start pose.
    pub eigen: Vec<EigenEntry>,
    /// The null-space mode of each projection from the linearised closed
    /// loop of the null-space experiment (the predicted periods).
    pub nullspace_modes: Vec<PeriodPrediction>,
    /// The flexible-plant damping ratios of the linearised damping
    /// experiments over the joint stiffness.
    pub joint_stiffness: Vec<JointStiffnessPoint>,
    /// The torque loop's friction compensation and the joint stiffness of
    /// the robot: `observer_gain_per_s`, `torque_period_s`,
    /// `passivity_margin_min` (N·m·s/rad) and its `passivity_margin_joint`
    /// (1-based), `feedforward_smoothing_rad_per_s`,
    /// `friction_smoothing_rad_per_s`, `joint_stiffness_n_m_per_rad`.
    pub compensation: serde_json::Value,
    /// Wall time of the whole command, s.
    pub runtime_s: f64,
    /// Wall time of the simulations alone (in parallel), s.
    pub experiments_runtime_s: f64,
    /// Simulated seconds and wall seconds per run.
    pub runs: Vec<serde_json::Value>,
    /// Per experiment, as its scenario set it up: the start pose `q0_deg`
    /// and, where the controller has one, the null-space excitation limit
    /// `nullspace_amplitude_rad`.
    pub setup: serde_json::Map<String, serde_json::Value>,
}

/// One point of the stiffness sweep.
#[derive(Clone, Debug, Serialize)]
pub struct SweepPoint {
    /// Design.
    pub design: String,
    /// Translational stiffness, N/m.
    pub stiffness_n_per_m: f64,
    /// Axis.
    pub axis: String,
    /// ξ requested.
    pub xi_requested: f64,
    /// ξ from the overshoot of the simulated step (1 = no overshoot).
    pub xi_step: f64,
    /// Overshoot, %.
    pub overshoot_pct: f64,
    /// ξ of the linearised rigid reduced model (4).
    pub xi_rigid: f64,
    /// ξ of the linearised flexible-joint model with the torque loop.
    pub xi_flexible: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A second-order step response with known ξ gives back ξ, its
    /// overshoot, and its 2 % settling time.
    #[test]
    fn second_order_step_is_measured() {
        for xi in [0.3_f64, 0.5, 0.7] {
            let wn = 2.0 * std::f64::consts::PI * 2.0;
            let wd = wn * (1.0 - xi * xi).sqrt();
            let phi = (1.0 - xi * xi).sqrt().atan2(xi);
            let t: Vec<f64> = (0..50000).map(|k| k as f64 * 1e-4).collect();
            let y: Vec<f64> = t
                .iter()
                .map(|&tt| {
                    if tt < 0.5 {
                        0.0
                    } else {
                        let s = tt - 0.5;
                        0.04 * (1.0
                            - (-xi * wn * s).exp() / (1.0 - xi * xi).sqrt() * (wd * s + phi).sin())
                    }
                })
                .collect();
            let z = vec![0.0; t.len()];
            let m = step_metrics(&t, &y, [&z, &z], 0.5, 4.99, 0.04);
            assert!((m.xi_estimated - xi).abs() < 2e-3, "{xi}: {m:?}");
            assert!(
                (m.overshoot_pct - 100.0 * overshoot_from_xi(xi)).abs() < 0.2,
                "{m:?}"
            );
            // Envelope bound for the 2 % time: 4/(ξ ωn) is the usual estimate.
            assert!(
                m.settling_time_s > 0.0 && m.settling_time_s < 4.5 / (xi * wn),
                "{m:?}"
            );
            assert!(m.steady_state_error_mm < 0.01);
        }
        assert!((overshoot_from_xi(0.3) - 0.372).abs() < 1e-3);
    }

    #[test]
    fn oscillation_period_and_amplitude() {
        let t: Vec<f64> = (0..10000).map(|k| k as f64 * 1e-3).collect();
        let c: Vec<f64> = t
            .iter()
            .map(|&x| 0.8 * (2.0 * std::f64::consts::PI * x / 1.3).sin())
            .collect();
        let a: Vec<f64> = c.iter().map(|x| x.abs()).collect();
        let e: Vec<f64> = t.iter().map(|_| 0.002).collect();
        let p = phase_metrics("N3", &t, &e, &a, &c, 1.0, 9.0);
        assert!((p.period_s.expect("period") - 1.3).abs() < 1e-3, "{p:?}");
        assert!((p.nullspace_amplitude_rad - 0.8).abs() < 1e-3);
        assert!((p.rms_cart_error_mm - 2.0).abs() < 1e-9);
    }
}

/// One step of the joint-stiffness sweep.
#[derive(Clone, Debug, Serialize)]
pub struct JointStiffnessSweepPoint {
    /// Design.
    pub design: String,
    /// Factor on the robot file's joint stiffness; `None` for the rigid
    /// limit (the reduced model (4)).
    pub scale: Option<f64>,
    /// The joint stiffness in force, per joint, N·m/rad.
    pub joint_stiffness_n_m_per_rad: Vec<f64>,
    /// The torque-derivative gain `K_S` in force, per joint, s.
    pub k_s_s: Vec<f64>,
    /// Axis.
    pub axis: String,
    /// ξ requested.
    pub xi_requested: f64,
    /// Overshoot of the simulated step, %.
    pub overshoot_pct: f64,
    /// The overshoot of a second-order system with the requested ξ, %.
    pub overshoot_requested_pct: f64,
    /// ξ from the overshoot (1 = no overshoot).
    pub xi_step: f64,
    /// ξ of the linearised loop of this plant (flexible with the scaled
    /// joints, or the reduced model in the rigid limit).
    pub xi_linearised: f64,
    /// ξ of the linearised rigid reduced model (4), the design's own value.
    pub xi_rigid: f64,
}
