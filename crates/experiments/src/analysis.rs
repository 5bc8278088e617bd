//! Eigenvalues of the linearised closed loop at an equilibrium, and the
//! damping ratios of its six Cartesian modes.
//!
//! Two plants are linearised around the start pose with `x_d = x(q₀)`:
//!
//! - the rigid reduced model (4): `M̄ q̈ + C q̇ + g = τ_d(q, q̇)`, 14 states;
//! - the flexible-joint model (1)–(2) with the joint torque loop (3):
//!   `M q̈ + C q̇ + g = τ_J`, `B θ̈ + τ_J = τ_m`, `τ_J = K(θ − q) + D(θ̇ − q̇)`,
//!   `τ_m = τ_d − K_T(τ_J − τ_d) − K_S τ̇_J`, 28 states, friction left out
//!   (a Coulomb term has no linearisation at rest: its smoothed slope would
//!   lock the motors).
//!
//! The controller is evaluated in continuous time (no sampling). The
//! Jacobian of the closed-loop vector field is taken by central differences
//! and its eigenvalues by a real Schur decomposition. The Cartesian modes
//! are matched to the undamped modes of `(Λ, K_d)` (generalised
//! eigenvectors, `Λ` from the reduced inertia), each mode to the eigenvalue
//! pair nearest its frequency: a complex pair gives `ξ = −Re λ / |λ|`, two
//! real eigenvalues `λ₁, λ₂` give `ξ = −(λ₁ + λ₂) / (2 √(λ₁ λ₂))`.

use impedance_control::{ControllerConfig, ImpedanceController, Input, Output};
use impedance_rbd::{crba, ee_jacobian, gravity, nonlinear_effects, Model, Placement};
use impedance_sim::RobotParams;
use nalgebra::{Complex, DMatrix, Matrix6, SMatrix, SVector, SymmetricEigen, Vector6};
use serde::Serialize;

/// Which plant to linearise.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Plant {
    /// The rigid reduced model (4).
    RigidReduced,
    /// The flexible-joint model with the torque loop.
    FlexibleWithTorqueLoop,
}

/// One Cartesian mode of the linearised closed loop.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ModeRatio {
    /// Axis holding most of the mode's elastic energy (`x`, …, `yaw`).
    pub axis: String,
    /// Share of the mode's elastic energy on that axis.
    pub axis_share: f64,
    /// Undamped frequency of the mode from `(Λ, K_d)`, Hz.
    pub frequency_hz: f64,
    /// Damping ratio requested for that axis.
    pub xi_requested: f64,
    /// Damping ratio of the matched closed-loop eigenvalues.
    pub xi_achieved: f64,
    /// Natural frequency of the matched eigenvalues, Hz.
    pub eigen_frequency_hz: f64,
}

const AXES: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];

/// Undamped Cartesian modes: generalised eigen-decomposition of `K φ = ω² Λ φ`
/// as `K₁ Λ⁻¹ K₁ = W Ω² Wᵀ`; returns `(ω_k, energy shares W_ik²)`.
fn undamped_modes(lambda: &Matrix6<f64>, k: &Matrix6<f64>) -> Vec<(f64, Vector6<f64>)> {
    let ek = SymmetricEigen::new(*k);
    let k1 = ek.eigenvectors
        * Matrix6::from_diagonal(&ek.eigenvalues.map(f64::sqrt))
        * ek.eigenvectors.transpose();
    let li = lambda.try_inverse().unwrap_or_else(Matrix6::zeros);
    let s = k1 * li * k1;
    let e = SymmetricEigen::new((s + s.transpose()) * 0.5);
    (0..6)
        .map(|m| {
            let w = e.eigenvectors.column(m).into_owned();
            (e.eigenvalues[m].max(0.0).sqrt(), w.map(|x| x * x))
        })
        .collect()
}

/// Pairs closed-loop eigenvalues with modes of frequency `omegas`: returns
/// per mode `(ξ, ω)`. Eigenvalues with `|λ| < floor` (null-space, rigid
/// drift) are ignored.
fn match_modes(eigs: &[Complex<f64>], omegas: &[f64], floor: f64) -> Vec<(f64, f64)> {
    let mut complex: Vec<(f64, f64)> = Vec::new(); // (ξ, ω)
    let mut real: Vec<f64> = Vec::new();
    for l in eigs {
        let mag = l.norm();
        if mag < floor {
            continue;
        }
        if l.im.abs() > 1e-7 * mag {
            if l.im > 0.0 {
                complex.push((-l.re / mag, mag));
            }
        } else {
            real.push(l.re);
        }
    }
    let mut candidates: Vec<(f64, f64, Vec<usize>)> = Vec::new(); // (ξ, ω, used real indices)
    for (xi, w) in &complex {
        candidates.push((*xi, *w, Vec::new()));
    }
    for a in 0..real.len() {
        for b in (a + 1)..real.len() {
            let (l1, l2) = (real[a], real[b]);
            if l1 * l2 <= 0.0 {
                continue;
            }
            let w = (l1 * l2).sqrt();
            candidates.push((-(l1 + l2) / (2.0 * w), w, vec![a, b]));
        }
    }
    let mut used_real = vec![false; real.len()];
    let mut used_cand = vec![false; candidates.len()];
    let mut order: Vec<usize> = (0..omegas.len()).collect();
    order.sort_by(|a, b| omegas[*a].total_cmp(&omegas[*b]));
    let mut out = vec![(f64::NAN, f64::NAN); omegas.len()];
    for &m in &order {
        let mut best: Option<(f64, usize)> = None;
        for (c, (_, w, reals)) in candidates.iter().enumerate() {
            if used_cand[c] || reals.iter().any(|r| used_real[*r]) {
                continue;
            }
            let d = (w / omegas[m]).ln().abs();
            if best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, c));
            }
        }
        if let Some((_, c)) = best {
            used_cand[c] = true;
            for r in &candidates[c].2 {
                used_real[*r] = true;
            }
            out[m] = (candidates[c].0, candidates[c].1);
        }
    }
    out
}

fn jacobian(f: &dyn Fn(&[f64]) -> Vec<f64>, x0: &[f64], scale: &[f64]) -> DMatrix<f64> {
    let n = x0.len();
    let mut jac = DMatrix::zeros(n, n);
    for c in 0..n {
        let h = 1e-6 * scale[c];
        let mut xp = x0.to_vec();
        let mut xm = x0.to_vec();
        xp[c] += h;
        xm[c] -= h;
        let (fp, fm) = (f(&xp), f(&xm));
        for r in 0..n {
            jac[(r, c)] = (fp[r] - fm[r]) / (2.0 * h);
        }
    }
    jac
}

/// Damping ratios of the six Cartesian modes of the closed loop linearised
/// at `q0` (with `x_d = x(q0)`), for the controller `config` on `plant`.
///
/// # Errors
/// A message if the controller cannot be built.
pub fn cartesian_mode_ratios(
    model: &Model<7>,
    robot: &RobotParams<7>,
    config: &ControllerConfig,
    q0: &SVector<f64, 7>,
    plant: Plant,
) -> Result<Vec<ModeRatio>, String> {
    let mut cfg = config.clone();
    let b: Vec<f64> = robot.b.iter().copied().collect();
    let kt: Vec<f64> = robot.k_t.iter().copied().collect();
    cfg.reduced_inertia.motor_inertia = Some(impedance_control::config::ScalarOrVector::Vector(b));
    cfg.reduced_inertia.torque_gain = Some(impedance_control::config::ScalarOrVector::Vector(kt));
    let ctrl = ImpedanceController::new(model, &cfg).map_err(|e| e.to_string())?;
    let settings = ctrl.settings().clone();
    let mut data = model.make_data();
    ee_jacobian(model, &mut data, q0);
    let x_d: Placement = data.o_m_ee;
    // Reference Cartesian modes from Λ(q0) with the reduced inertia.
    let mut m_bar = *crba(model, &mut data, q0);
    for i in 0..7 {
        m_bar[(i, i)] += robot.b[i] / (1.0 + robot.k_t[i]);
    }
    let j = *ee_jacobian(model, &mut data, q0);
    let lambda = (j * m_bar.try_inverse().ok_or("M̄ singular")? * j.transpose())
        .try_inverse()
        .ok_or("Λ singular")?;
    let modes = undamped_modes(&lambda, &settings.stiffness);
    let ctrl_cell = std::cell::RefCell::new(ctrl);
    let tau_d = |q: &SVector<f64, 7>, qd: &SVector<f64, 7>| {
        let mut out = Output::default();
        ctrl_cell
            .borrow_mut()
            .update(&Input::hold(*q, *qd, x_d), &mut out);
        out.tau_d
    };
    let g0 = {
        let mut d = model.make_data();
        *gravity(model, &mut d, q0)
    };
    let sv = |x: &[f64], k: usize| SVector::<f64, 7>::from_column_slice(&x[7 * k..7 * k + 7]);
    let eigs: Vec<Complex<f64>> = match plant {
        Plant::RigidReduced => {
            let f = |x: &[f64]| {
                let (q, qd) = (sv(x, 0), sv(x, 1));
                let mut d = model.make_data();
                let mut m = *crba(model, &mut d, &q);
                for i in 0..7 {
                    m[(i, i)] += robot.b[i] / (1.0 + robot.k_t[i]);
                }
                let nle = *nonlinear_effects(model, &mut d, &q, &qd);
                let qdd = m
                    .cholesky()
                    .map(|c| c.solve(&(tau_d(&q, &qd) - nle)))
                    .unwrap_or_else(SVector::zeros);
                qd.iter().chain(qdd.iter()).copied().collect::<Vec<f64>>()
            };
            let x0: Vec<f64> = q0
                .iter()
                .copied()
                .chain(std::iter::repeat_n(0.0, 7))
                .collect();
            let a = jacobian(&f, &x0, &[1.0; 14]);
            a.complex_eigenvalues().iter().copied().collect()
        }
        Plant::FlexibleWithTorqueLoop => {
            let theta0 = SVector::<f64, 7>::from_fn(|i, _| q0[i] + g0[i] / robot.k[i]);
            let f = |x: &[f64]| {
                let (q, qd, th, thd) = (sv(x, 0), sv(x, 1), sv(x, 2), sv(x, 3));
                let mut d = model.make_data();
                let m: SMatrix<f64, 7, 7> = *crba(model, &mut d, &q);
                let nle = *nonlinear_effects(model, &mut d, &q, &qd);
                let tau_j = SVector::<f64, 7>::from_fn(|i, _| {
                    robot.k[i] * (th[i] - q[i]) + robot.d[i] * (thd[i] - qd[i])
                });
                let tau_j_dot = SVector::<f64, 7>::from_fn(|i, _| robot.k[i] * (thd[i] - qd[i]));
                let td = tau_d(&q, &qd);
                let tau_m = SVector::<f64, 7>::from_fn(|i, _| {
                    td[i] - robot.k_t[i] * (tau_j[i] - td[i]) - robot.k_s[i] * tau_j_dot[i]
                });
                let qdd = m
                    .cholesky()
                    .map(|c| c.solve(&(tau_j - nle)))
                    .unwrap_or_else(SVector::zeros);
                let thdd = SVector::<f64, 7>::from_fn(|i, _| (tau_m[i] - tau_j[i]) / robot.b[i]);
                qd.iter()
                    .chain(qdd.iter())
                    .chain(thd.iter())
                    .chain(thdd.iter())
                    .copied()
                    .collect::<Vec<f64>>()
            };
            let x0: Vec<f64> = q0
                .iter()
                .copied()
                .chain(std::iter::repeat_n(0.0, 7))
                .chain(theta0.iter().copied())
                .chain(std::iter::repeat_n(0.0, 7))
                .collect();
            let a = jacobian(&f, &x0, &[1.0; 28]);
            a.complex_eigenvalues().iter().copied().collect()
        }
    };
    let omegas: Vec<f64> = modes.iter().map(|(w, _)| *w).collect();
    let matched = match_modes(
        &eigs,
        &omegas,
        0.05 * omegas.iter().copied().fold(f64::INFINITY, f64::min),
    );
    let xi_axes = settings.xi;
    // The mode → axis rule of the double-diagonalization design (greedy
    // on the energy shares); for the other designs the ξ of the dominant axis.
    let shares = Matrix6::from_fn(|i, m| modes[m].1[i]);
    let mode_axis = {
        let w = shares.map(f64::sqrt);
        impedance_control::damping::assign_modes(&w)
    };
    Ok((0..6)
        .map(|m| {
            let axis = mode_axis[m];
            ModeRatio {
                axis: AXES[axis].to_string(),
                axis_share: modes[m].1[axis],
                frequency_hz: modes[m].0 / (2.0 * std::f64::consts::PI),
                xi_requested: xi_axes[axis],
                xi_achieved: matched[m].0,
                eigen_frequency_hz: matched[m].1 / (2.0 * std::f64::consts::PI),
            }
        })
        .collect())
}
