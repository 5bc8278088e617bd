//! Eigenvalues of the linearised closed loop at an equilibrium, and the
//! damping ratios of its six Cartesian modes.
//!
//! Two plants are linearised around the start pose with `x_d = x(q₀)`, both
//! by the simulator's own code ([`impedance_sim::Plant::derivative`] and the
//! torque loop [`impedance_control::JointTorqueController`]), not a copy:
//!
//! - the rigid reduced model (4): `M̄ q̈ + C q̇ + g = τ_d(q, q̇)`, 14 states
//!   (the plant's reduced mode);
//! - the flexible-joint model (1)–(2) with the joint torque loop (3):
//!   `M q̈ + C q̇ + g = τ_J`, `B θ̈ + τ_J = τ_m`, `τ_J = K(θ − q) + D(θ̇ − q̇)`,
//!   `τ_m = τ_d − K_T(τ − τ_d) − K_S τ̇` with the sensed torque
//!   `τ = K(θ − q)` (the plant's flexible mode and its torque sensor), 28
//!   states, friction left out (a Coulomb term has no linearisation at rest:
//!   its smoothed slope would lock the motors).
//!
//! The controller is evaluated in continuous time (no sampling). The
//! Jacobian of the closed-loop vector field is taken by central differences
//! and its eigenvalues by a real Schur decomposition. The Cartesian modes
//! are assigned one-to-one to the undamped modes of `(Λ, K_d)` (generalised
//! eigenvectors, `Λ` from the reduced inertia) through the energy shares of
//! their eigenvectors (see [`cartesian_mode_ratios`]): a complex pair gives
//! `ξ = −Re λ / |λ|`, two real eigenvalues `λ₁, λ₂` give
//! `ξ = −(λ₁ + λ₂) / (2 √(λ₁ λ₂))`. The null-space mode of the null-space
//! experiment comes from the same linearisation at its equilibrium
//! ([`nullspace_mode`]).

use std::cell::RefCell;

use impedance_control::{
    reduced_inertia, ControllerConfig, ImpedanceController, Input, Output, Projection,
};
use impedance_rbd::{crba, ee_jacobian, gravity, Model, Placement};
use impedance_sim::{Integrator, PlantMode, PlantState, RobotParams};
use nalgebra::{Complex, DMatrix, DVector, Matrix6, SMatrix, SVector, SymmetricEigen, Vector6};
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
    /// Share of the potential energy of the assigned closed-loop mode that
    /// lies in this undamped Cartesian mode (0 to 1; the rest is in the
    /// other Cartesian modes, the joint springs and the null-space
    /// stiffness): the quality of the assignment.
    pub assignment_share: f64,
    /// The assigned closed-loop eigenvalues `[Re λ, Im λ]`, 1/s: a complex
    /// pair or two real eigenvalues, each used by one mode only.
    pub eigenvalues: Vec<[f64; 2]>,
    /// Whether the assigned frequency differs from [`ModeRatio::frequency_hz`]
    /// by more than [`FREQUENCY_TOLERANCE`] (relative).
    pub flagged: bool,
}

const AXES: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];

/// Undamped Cartesian modes: generalised eigen-decomposition of `K φ = ω² Λ φ`
/// as `K₁ Λ⁻¹ K₁ = W Ω² Wᵀ`; returns `(ω_k, energy shares W_ik²)` and the
/// map `Ω⁻¹ Wᵀ K₁` from a Cartesian displacement to modal coordinates.
fn undamped_modes(
    lambda: &Matrix6<f64>,
    k: &Matrix6<f64>,
) -> (Vec<(f64, Vector6<f64>)>, Matrix6<f64>) {
    let ek = SymmetricEigen::new(*k);
    let k1 = ek.eigenvectors
        * Matrix6::from_diagonal(&ek.eigenvalues.map(f64::sqrt))
        * ek.eigenvectors.transpose();
    let li = lambda.try_inverse().unwrap_or_else(Matrix6::zeros);
    let s = k1 * li * k1;
    let e = SymmetricEigen::new((s + s.transpose()) * 0.5);
    let modes = (0..6)
        .map(|m| {
            let w = e.eigenvectors.column(m).into_owned();
            (e.eigenvalues[m].max(0.0).sqrt(), w.map(|x| x * x))
        })
        .collect();
    let inv_omega = e.eigenvalues.map(|x| 1.0 / x.max(f64::MIN_POSITIVE).sqrt());
    let modal = Matrix6::from_diagonal(&inv_omega) * e.eigenvectors.transpose() * k1;
    (modes, modal)
}

/// Eigenvector of `a` for the eigenvalue `lambda` by inverse iteration
/// with a complex LU factorisation of `a − μ I`, `μ` next to `lambda`.
fn eigenvector(a: &DMatrix<f64>, lambda: Complex<f64>) -> Option<DVector<Complex<f64>>> {
    let n = a.nrows();
    let mu = lambda + Complex::new(1e-9 * (1.0 + lambda.norm()), 1e-9 * (1.0 + lambda.norm()));
    let shifted = DMatrix::<Complex<f64>>::from_fn(n, n, |i, j| {
        Complex::new(a[(i, j)], 0.0) - if i == j { mu } else { Complex::new(0.0, 0.0) }
    });
    let lu = shifted.lu();
    let mut x = DVector::<Complex<f64>>::from_fn(n, |i, _| Complex::new(1.0 + 0.1 * i as f64, 0.3));
    for _ in 0..3 {
        x = lu.solve(&x)?;
        let norm = x.norm();
        if !(norm.is_finite() && norm > 0.0) {
            return None;
        }
        x /= Complex::new(norm, 0.0);
    }
    Some(x)
}

/// Largest relative difference between the frequency of an assigned
/// closed-loop mode and the undamped mode it is assigned to before the
/// assignment is flagged ([`ModeRatio::flagged`]).
pub const FREQUENCY_TOLERANCE: f64 = 0.25;

/// One closed-loop mode: a complex pair `(λ, λ̄)` or two real eigenvalues,
/// with the Cartesian part of its potential energy and the split of that
/// part over the undamped modes.
#[derive(Clone, Debug)]
struct ClosedLoopMode {
    lambdas: [Complex<f64>; 2],
    /// `E_cart / (E_cart + E_joint + E_null)`: the share of the mode's
    /// potential energy held by the Cartesian stiffness `K_d` (the rest is
    /// in the joint springs `K` and the null-space stiffness `k_N`).
    cartesian: f64,
    /// `ω_k² |η_k|² / Σ_j ω_j² |η_j|²`, the share of the Cartesian elastic
    /// energy on undamped mode `k` (`η = Ω⁻¹ Wᵀ K₁ J δq`).
    shares: Vector6<f64>,
}

impl ClosedLoopMode {
    /// `(ξ, ω)`: `ξ = −Re λ / |λ|`, `ω = |λ|` for a pair,
    /// `ξ = −(λ₁ + λ₂)/(2√(λ₁λ₂))`, `ω = √(λ₁λ₂)` for two real eigenvalues.
    fn xi_omega(&self) -> (f64, f64) {
        let [l1, l2] = self.lambdas;
        if l1.im.abs() > 0.0 {
            return (-l1.re / l1.norm(), l1.norm());
        }
        let prod = l1.re * l2.re;
        if prod <= 0.0 {
            return (f64::NAN, f64::NAN);
        }
        let w = prod.sqrt();
        (-(l1.re + l2.re) / (2.0 * w), w)
    }

    /// Its score on undamped mode `k`: the share of its potential energy in
    /// that Cartesian mode.
    fn score(&self, k: usize) -> f64 {
        self.cartesian * self.shares[k]
    }
}

/// What weighs an eigenvector's potential energy at the linearisation
/// point: the Cartesian map and stiffness, the joint springs (flexible
/// plant) and the null-space stiffness.
struct EnergyWeights {
    j: SMatrix<f64, 6, 7>,
    /// `Ω⁻¹ Wᵀ K₁`: Cartesian displacement to mass-normalised modal
    /// coordinates of `(Λ, K_d)`.
    modal: Matrix6<f64>,
    /// Undamped frequencies `ω_k`, rad/s.
    omegas: [f64; 6],
    /// Joint stiffness `K` on the flexible plant (state `(q, q̇, θ, θ̇)`).
    k_joint: Option<SVector<f64, 7>>,
    /// `k_N` (mean), N·m/rad, and the unit null-space row `V`.
    k_n: f64,
    v: SVector<f64, 7>,
}

impl EnergyWeights {
    /// `(|η|, E_cart / E_pot, shares)` of the eigenvector `x` (complex
    /// amplitudes): `E_cart = ½ δxᴴ K_d δx = ½ Σ ω_k² |η_k|²`,
    /// `E_joint = ½ Σ K_i |δθ_i − δq_i|²`, `E_null = ½ k_N |V δq|²`.
    fn content(&self, x: &DVector<Complex<f64>>) -> (Vector6<f64>, f64, Vector6<f64>) {
        let mut w_re = Vector6::zeros();
        let mut w_im = Vector6::zeros();
        for r in 0..6 {
            for c in 0..7 {
                w_re[r] += self.j[(r, c)] * x[c].re;
                w_im[r] += self.j[(r, c)] * x[c].im;
            }
        }
        let (mr, mi) = (self.modal * w_re, self.modal * w_im);
        let eta = Vector6::from_fn(|k, _| (mr[k] * mr[k] + mi[k] * mi[k]).sqrt());
        let energy = Vector6::from_fn(|k, _| self.omegas[k] * self.omegas[k] * eta[k] * eta[k]);
        let e_cart = energy.sum();
        let e_joint = self.k_joint.map_or(0.0, |k| {
            (0..7).map(|i| k[i] * (x[14 + i] - x[i]).norm_sqr()).sum()
        });
        let null = (0..7).fold(Complex::new(0.0, 0.0), |acc, i| acc + x[i] * self.v[i]);
        let e_null = self.k_n.max(0.0) * null.norm_sqr();
        let total = e_cart + e_joint + e_null;
        let cartesian = if total > 0.0 { e_cart / total } else { 0.0 };
        let shares = if e_cart > 0.0 {
            energy / e_cart
        } else {
            Vector6::zeros()
        };
        (eta, cartesian, shares)
    }
}

/// A real eigenvalue with its modal amplitudes `|η|`, Cartesian energy
/// share and shares over the undamped modes (see [`EnergyWeights::content`]).
type RealCandidate = (Complex<f64>, Vector6<f64>, f64, Vector6<f64>);

/// `Λ` (6 × 6), the Jacobian `J` (6 × 7) and `M̄` (7 × 7).
type CartesianInertia = (Matrix6<f64>, SMatrix<f64, 6, 7>, SMatrix<f64, 7, 7>);

/// The closed-loop modes of `a` that can be Cartesian modes: each complex
/// pair, and the real eigenvalues paired greedily (most Cartesian first)
/// with the real eigenvalue whose modal shape is closest (an overdamped
/// mode's two eigenvalues share one shape). Eigenvalues slower than 5 % of
/// the slowest undamped mode (the free null-space motion, drifts) and modes
/// with less than 10 % Cartesian energy are left out.
fn closed_loop_modes(
    a: &DMatrix<f64>,
    eigs: &[Complex<f64>],
    w: &EnergyWeights,
) -> Vec<ClosedLoopMode> {
    let floor = 0.05 * w.omegas.iter().copied().fold(f64::INFINITY, f64::min);
    let mut modes = Vec::new();
    let mut reals: Vec<RealCandidate> = Vec::new();
    for &l in eigs {
        let complex = l.im.abs() > 1e-7 * l.norm();
        if (complex && l.im < 0.0) || l.norm() < floor {
            continue;
        }
        let lr = if complex { l } else { Complex::new(l.re, 0.0) };
        let Some(x) = eigenvector(a, lr) else {
            continue;
        };
        let (eta, cartesian, shares) = w.content(&x);
        if cartesian < 0.1 {
            continue;
        }
        if complex {
            modes.push(ClosedLoopMode {
                lambdas: [l, l.conj()],
                cartesian,
                shares,
            });
        } else {
            reals.push((lr, eta, cartesian, shares));
        }
    }
    reals.sort_by(|p, q| q.2.total_cmp(&p.2));
    let shape = |eta: &Vector6<f64>| eta / eta.norm().max(f64::MIN_POSITIVE);
    let mut used = vec![false; reals.len()];
    for i in 0..reals.len() {
        if used[i] {
            continue;
        }
        let si = shape(&reals[i].1);
        let partner = (i + 1..reals.len()).filter(|&k| !used[k]).max_by(|&p, &q| {
            si.dot(&shape(&reals[p].1))
                .total_cmp(&si.dot(&shape(&reals[q].1)))
        });
        let Some(k) = partner else {
            continue;
        };
        used[i] = true;
        used[k] = true;
        modes.push(ClosedLoopMode {
            lambdas: [reals[i].0, reals[k].0],
            cartesian: 0.5 * (reals[i].2 + reals[k].2),
            shares: (reals[i].3 + reals[k].3) * 0.5,
        });
    }
    modes
}

/// The optimal one-to-one assignment of closed-loop modes to the six
/// undamped Cartesian modes: the injective map that maximises the sum of
/// the scores ([`ClosedLoopMode::score`]), found exactly by dynamic
/// programming over the subsets of undamped modes (64 states per
/// candidate). Returns per undamped mode the assigned closed-loop mode, if
/// there are enough candidates.
fn assign_closed_loop(modes: &[ClosedLoopMode]) -> Vec<Option<ClosedLoopMode>> {
    const FULL: usize = 1 << 6;
    // best[mask]: the best score with the undamped modes of `mask` taken,
    // and the candidate each took.
    let mut best: Vec<Option<(f64, [usize; 6])>> = vec![None; FULL];
    best[0] = Some((0.0, [usize::MAX; 6]));
    for (c, m) in modes.iter().enumerate() {
        let prev = best.clone();
        for (mask, entry) in prev.iter().enumerate() {
            let Some((score, taken)) = entry else {
                continue;
            };
            for k in (0..6).filter(|k| mask & (1 << k) == 0) {
                let next = mask | (1 << k);
                let s = score + m.score(k);
                if best[next].is_none_or(|(b, _)| s > b) {
                    let mut t = *taken;
                    t[k] = c;
                    best[next] = Some((s, t));
                }
            }
        }
    }
    match best[FULL - 1] {
        Some((_, taken)) => taken.iter().map(|&c| Some(modes[c].clone())).collect(),
        None => vec![None; 6],
    }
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

/// The controller as a function `τ_d(q, q̇)` (N·m).
type TorqueLaw<'a> = dyn Fn(&SVector<f64, 7>, &SVector<f64, 7>) -> SVector<f64, 7> + 'a;

/// The closed-loop vector field `ẋ = f(x)` of the plant `mode` (its
/// simulator code, friction off) under `tau_d(q, q̇)`: the state is
/// `(q, q̇)` for the reduced mode, `(q, q̇, θ, θ̇)` for the flexible mode,
/// whose motor torque comes from the torque loop (3) fed by the plant's
/// torque sensor.
fn closed_loop<'a>(
    plant: &'a RefCell<impedance_sim::Plant<7>>,
    robot: &RobotParams<7>,
    tau_d: &'a TorqueLaw<'a>,
) -> impl Fn(&[f64]) -> Vec<f64> + 'a {
    let torque_loop = robot.torque_loop();
    let sv = |x: &[f64], k: usize| SVector::<f64, 7>::from_column_slice(&x[7 * k..7 * k + 7]);
    move |x: &[f64]| {
        let mut p = plant.borrow_mut();
        let flexible = p.mode == PlantMode::Flexible;
        let (q, qd) = (sv(x, 0), sv(x, 1));
        let (theta, theta_dot) = if flexible {
            (sv(x, 2), sv(x, 3))
        } else {
            (q, qd)
        };
        p.state = PlantState {
            q,
            qd,
            theta,
            theta_dot,
        };
        let td = tau_d(&q, &qd);
        let tau_m = if flexible {
            torque_loop.update(&td, &p.spring_torque(), &p.spring_torque_rate())
        } else {
            td
        };
        let s = p.state;
        let d = p.derivative(0.0, &s, &tau_m).unwrap_or(PlantState {
            q: SVector::zeros(),
            qd: SVector::zeros(),
            theta: SVector::zeros(),
            theta_dot: SVector::zeros(),
        });
        let mut out: Vec<f64> = d.q.iter().chain(d.qd.iter()).copied().collect();
        if flexible {
            out.extend(d.theta.iter().chain(d.theta_dot.iter()));
        }
        out
    }
}

/// A closed loop ready to linearise: the controller as `τ_d(q, q̇)` about a
/// fixed setpoint, the plant, and the reference quantities of the start pose.
struct Loop {
    ctrl: RefCell<ImpedanceController<7>>,
    settings: impedance_control::Settings<7>,
    x_d: Placement,
    plant: RefCell<impedance_sim::Plant<7>>,
    mode: PlantMode,
}

impl Loop {
    /// The controller `config` (with the robot's `B`, `K_T` unless it gives
    /// them) holding the pose `x(q0)`, on `plant` built from `robot`.
    fn new(
        model: &Model<7>,
        robot: &RobotParams<7>,
        config: &ControllerConfig,
        q0: &SVector<f64, 7>,
        plant: Plant,
    ) -> Result<Self, String> {
        let mut cfg = config.clone();
        cfg.with_robot_defaults(robot, true);
        let ctrl = ImpedanceController::new(model, &cfg).map_err(|e| e.to_string())?;
        let settings = ctrl.settings().clone();
        let mut data = model.make_data();
        ee_jacobian(model, &mut data, q0);
        let x_d: Placement = data.o_m_ee;
        let mode = match plant {
            Plant::RigidReduced => PlantMode::Reduced,
            Plant::FlexibleWithTorqueLoop => PlantMode::Flexible,
        };
        let mut sim_plant = impedance_sim::Plant::new(
            model.clone(),
            robot.clone(),
            mode,
            Integrator::Rk4,
            1e-4,
            PlantState::at_rest(*q0),
        );
        sim_plant.friction = false;
        Ok(Self {
            ctrl: RefCell::new(ctrl),
            settings,
            x_d,
            plant: RefCell::new(sim_plant),
            mode,
        })
    }

    /// `τ_d(q, q̇)` of the controller, N·m.
    fn tau_d(&self, q: &SVector<f64, 7>, qd: &SVector<f64, 7>) -> SVector<f64, 7> {
        let mut out = Output::default();
        self.ctrl
            .borrow_mut()
            .update(&Input::hold(*q, *qd, self.x_d), &mut out);
        out.tau_d
    }

    /// The static equilibrium `τ_d(q, 0) = g(q)` next to `q0` (Newton on a
    /// central-difference Jacobian, steps of at most 0.1 rad).
    fn equilibrium(
        &self,
        model: &Model<7>,
        q0: &SVector<f64, 7>,
    ) -> Result<SVector<f64, 7>, String> {
        let mut data = model.make_data();
        let zero = SVector::<f64, 7>::zeros();
        let mut residual =
            |q: &SVector<f64, 7>| self.tau_d(q, &zero) - *gravity(model, &mut data, q);
        let mut q = *q0;
        for _ in 0..100 {
            let r = residual(&q);
            if r.norm() < 1e-10 {
                return Ok(q);
            }
            let h = 1e-6;
            let mut jac = SMatrix::<f64, 7, 7>::zeros();
            for c in 0..7 {
                let mut qp = q;
                let mut qm = q;
                qp[c] += h;
                qm[c] -= h;
                let col = (residual(&qp) - residual(&qm)) / (2.0 * h);
                jac.set_column(c, &col);
            }
            let mut step = jac
                .lu()
                .solve(&(-r))
                .ok_or("singular equilibrium Jacobian")?;
            let n = step.norm();
            if n > 0.1 {
                step *= 0.1 / n;
            }
            q += step;
        }
        let r = residual(&q).norm();
        if r < 1e-6 {
            Ok(q)
        } else {
            Err(format!(
                "no equilibrium found near q0 (residual {r:.2e} N m)"
            ))
        }
    }

    /// The Jacobian of the closed-loop vector field at rest at `q` (with the
    /// springs loaded by gravity on the flexible plant).
    fn linearise(
        &self,
        model: &Model<7>,
        robot: &RobotParams<7>,
        q: &SVector<f64, 7>,
    ) -> DMatrix<f64> {
        let g = {
            let mut d = model.make_data();
            *gravity(model, &mut d, q)
        };
        let tau_d = |q: &SVector<f64, 7>, qd: &SVector<f64, 7>| self.tau_d(q, qd);
        let f = closed_loop(&self.plant, robot, &tau_d);
        let mut x0: Vec<f64> = q
            .iter()
            .copied()
            .chain(std::iter::repeat_n(0.0, 7))
            .collect();
        if self.mode == PlantMode::Flexible {
            let theta0 = SVector::<f64, 7>::from_fn(|i, _| q[i] + g[i] / robot.k[i]);
            x0.extend(theta0.iter().copied().chain(std::iter::repeat_n(0.0, 7)));
        }
        jacobian(&f, &x0, &vec![1.0; x0.len()])
    }
}

/// The Cartesian inertia `Λ = (J M̄⁻¹ Jᵀ)⁻¹` (12) at `q` with the reduced
/// inertia (4) of `robot`, and the Jacobian.
fn cartesian_inertia(
    model: &Model<7>,
    robot: &RobotParams<7>,
    q: &SVector<f64, 7>,
) -> Result<CartesianInertia, String> {
    let mut data = model.make_data();
    let mut m_bar = *crba(model, &mut data, q);
    reduced_inertia(&mut m_bar, &robot.reduced_motor_inertia());
    let j = *ee_jacobian(model, &mut data, q);
    let lambda = (j * m_bar.try_inverse().ok_or("M̄ singular")? * j.transpose())
        .try_inverse()
        .ok_or("Λ singular")?;
    Ok((lambda, j, m_bar))
}

/// The unit row `V` spanning the left null space of `Jᵀ` (one redundant
/// degree of freedom): the eigenvector of `JᵀJ` with the smallest eigenvalue.
fn null_row(j: &SMatrix<f64, 6, 7>) -> SVector<f64, 7> {
    let e = SymmetricEigen::new(j.transpose() * j);
    e.eigenvectors.column(e.eigenvalues.imin()).into_owned()
}

/// Damping ratios of the six Cartesian modes of the closed loop linearised
/// at `q0` (with `x_d = x(q0)`), for the controller `config` on `plant`.
/// `B` and `K_T` of the controller's `M̄` come from `robot` unless the
/// configuration gives them, as in the simulation.
///
/// The rows are the undamped modes of `(Λ, K_d)`, each labelled by an axis
/// (the double-diagonalization design's rule); each takes exactly one
/// closed-loop mode (a complex pair or two real eigenvalues), no mode
/// serving two rows: the optimal assignment on the eigenvectors' energy
/// shares (each closed-loop mode scores, on each undamped mode, the share
/// of its potential energy there; the assignment maximises the sum), its
/// quality per row in [`ModeRatio::assignment_share`].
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
    let lp = Loop::new(model, robot, config, q0, plant)?;
    let (lambda, j, _) = cartesian_inertia(model, robot, q0)?;
    let (modes, modal) = undamped_modes(&lambda, &lp.settings.stiffness);
    let omegas: [f64; 6] = std::array::from_fn(|k| modes[k].0);
    let a = lp.linearise(model, robot, q0);
    let eigs: Vec<Complex<f64>> = a.complex_eigenvalues().iter().copied().collect();
    let weights = EnergyWeights {
        j,
        modal,
        omegas,
        k_joint: (lp.mode == PlantMode::Flexible).then_some(robot.k),
        k_n: lp.settings.k_n.mean(),
        v: null_row(&j),
    };
    let assigned = assign_closed_loop(&closed_loop_modes(&a, &eigs, &weights));
    let xi_axes = lp.settings.xi;
    // The mode → axis rule of the double-diagonalization design (greedy
    // on the energy shares); for the other designs the ξ of the dominant axis.
    let shares = Matrix6::from_fn(|i, m| modes[m].1[i]);
    let mode_axis = {
        let w = shares.map(f64::sqrt);
        impedance_control::damping::assign_modes(&w)
    };
    let two_pi = 2.0 * std::f64::consts::PI;
    Ok((0..6)
        .map(|m| {
            let axis = mode_axis[m];
            let frequency_hz = modes[m].0 / two_pi;
            let (xi, omega, share, eigenvalues) = match &assigned[m] {
                Some(cl) => {
                    let (xi, omega) = cl.xi_omega();
                    let ev = cl.lambdas.iter().map(|l| [l.re, l.im]).collect();
                    (xi, omega, cl.score(m), ev)
                }
                None => (f64::NAN, f64::NAN, 0.0, Vec::new()),
            };
            let eigen_frequency_hz = omega / two_pi;
            // A NaN frequency (no mode assigned) is flagged too.
            let near = (eigen_frequency_hz / frequency_hz - 1.0).abs() <= FREQUENCY_TOLERANCE;
            let flagged = !near;
            ModeRatio {
                axis: AXES[axis].to_string(),
                axis_share: modes[m].1[axis],
                frequency_hz,
                xi_requested: xi_axes[axis],
                xi_achieved: xi,
                eigen_frequency_hz,
                assignment_share: share,
                eigenvalues,
                flagged,
            }
        })
        .collect())
}

/// The null-space mode of the linearised closed loop.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct NullspaceMode {
    /// The projection (`N1`, `N2`, `N3`).
    pub projection: String,
    /// The equilibrium linearised about, rad: `x(q*) = x_d` and no projected
    /// null-space torque.
    pub q_equilibrium: [f64; 7],
    /// Null-space inertia `m_N = V M̄ Vᵀ` at `q*` (`V` the unit row spanning
    /// the left null space of `Jᵀ`), kg·m².
    pub nullspace_inertia: f64,
    /// Null-space stiffness `k_N`, N·m/rad.
    pub stiffness: f64,
    /// The period of a unit-direction model: `2π √(m_N / k_N)` for N1 and
    /// N3, `2π / √k_N` for N2 (unit inertia), s.
    pub period_formula_s: f64,
    /// The null-space eigenvalue `[Re λ, Im λ]` of the linearised loop, 1/s.
    pub eigenvalue: [f64; 2],
    /// `2π / |λ|`: the period of the undamped null-space oscillation, s.
    pub period_s: f64,
    /// `−Re λ / |λ|` (negative for the excited oscillation of `d_N < 0`).
    pub xi: f64,
    /// `‖V δq‖ / ‖x‖` of the eigenvector: how much of it is null-space motion.
    pub null_participation: f64,
}

/// The null-space mode of the closed loop of `config` (its projection,
/// `k_N`, `d_N`) linearised on `plant` at the equilibrium next to `q0`
/// with `x_d = x(q0)`: the eigenvalue pair whose eigenvector has the most
/// null-space motion `V δq`, its period `2π/|λ|`, and the period the
/// null-space inertia alone predicts.
///
/// # Errors
/// A message if the controller cannot be built, no equilibrium is found or
/// no oscillating null-space mode exists.
pub fn nullspace_mode(
    model: &Model<7>,
    robot: &RobotParams<7>,
    config: &ControllerConfig,
    q0: &SVector<f64, 7>,
    plant: Plant,
) -> Result<NullspaceMode, String> {
    let lp = Loop::new(model, robot, config, q0, plant)?;
    let q = lp.equilibrium(model, q0)?;
    let (_, j, m_bar) = cartesian_inertia(model, robot, &q)?;
    let v = null_row(&j);
    let m_n = (v.transpose() * m_bar * v)[(0, 0)];
    let k_n = lp.settings.k_n.mean();
    let two_pi = 2.0 * std::f64::consts::PI;
    let projection = lp.settings.projection;
    let period_formula_s = match projection {
        Projection::N2 => two_pi / k_n.sqrt(),
        _ => two_pi * (m_n / k_n).sqrt(),
    };
    let a = lp.linearise(model, robot, &q);
    let eigs: Vec<Complex<f64>> = a.complex_eigenvalues().iter().copied().collect();
    let mut best: Option<(f64, Complex<f64>)> = None;
    for &l in eigs.iter().filter(|l| l.im > 1e-7 * l.norm()) {
        let Some(x) = eigenvector(&a, l) else {
            continue;
        };
        let (mut re, mut im) = (0.0, 0.0);
        for c in 0..7 {
            re += v[c] * x[c].re;
            im += v[c] * x[c].im;
        }
        let share = (re * re + im * im).sqrt() / x.norm().max(f64::MIN_POSITIVE);
        if best.is_none_or(|(b, _)| share > b) {
            best = Some((share, l));
        }
    }
    let (null_participation, l) = best.ok_or("no oscillating mode")?;
    Ok(NullspaceMode {
        projection: projection.name().to_uppercase(),
        q_equilibrium: std::array::from_fn(|i| q[i]),
        nullspace_inertia: m_n,
        stiffness: k_n,
        period_formula_s,
        eigenvalue: [l.re, l.im],
        period_s: two_pi / l.norm(),
        xi: -l.re / l.norm(),
        null_participation,
    })
}
