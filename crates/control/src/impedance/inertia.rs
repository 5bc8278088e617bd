//! The operational-space step of the cycle: the reduced inertia (4), the
//! Cartesian inertia (12) with its softening near singularities, and the
//! singularity measure that also decides how N1 is applied.

use nalgebra::{Matrix6, SMatrix};

use super::ImpedanceController;
use crate::linalg::{gram, Cholesky};
use crate::robot::reduced_inertia;
use crate::tolerances::RIDGE_FLOOR;

/// What the inertia step reports.
#[derive(Clone, Copy, Debug)]
pub(super) struct InertiaStep {
    /// Smallest singular value of `J` (from `J Jᵀ`).
    pub sigma_min: f64,
    /// Whether `Λ⁻¹` was softened by the singularity ridge.
    pub regularized: bool,
    /// 1-norm condition number `‖Λ⁻¹‖₁ ‖Λ‖₁`.
    pub cond_lambda: f64,
}

/// The singularity ridge on `Λ⁻¹` (kg⁻¹, kg⁻¹·m⁻², world axes), in place:
/// below `σ_min(J) < σ₀` it adds `δ² (1 − (σ_min/σ₀)²) max(d_k, f_b d̄_b)`
/// to each diagonal entry `d_k` of `Λ⁻¹`, with `d̄_b` the largest diagonal
/// entry of the entry's block (translational or rotational) and `f_b` =
/// [`RIDGE_FLOOR`]. The ridge is relative to the diagonal (so
/// unit-consistent across the two blocks) and grows smoothly from 0 at
/// `σ_min = σ₀` to `δ²` at `σ_min = 0`; it keeps `Λ`, the damping and the
/// torques bounded through a singular configuration. The floor is for the
/// directions the end effector cannot move in at all: at an exact
/// singularity where a row of `J` vanishes (the stretched arm, `q = 0`: no
/// velocity along the arm) the row and column of `Λ⁻¹` are exactly zero,
/// a ridge relative to them adds nothing and `Λ⁻¹` cannot be factorised;
/// with the floor such an entry gets `δ² f_b d̄_b`, so that `Λ` stays
/// below `1 / (δ² f_b d̄_b)` in it (and, with `J` exactly zero there, adds no
/// torque). Entries above the floor, and every configuration with
/// `σ_min ≥ σ₀`, are unchanged. Returns whether the ridge acted.
pub fn singularity_ridge(
    lambda_inv: &mut Matrix6<f64>,
    sigma_min: f64,
    sigma_0: f64,
    delta2_max: f64,
) -> bool {
    let acts = sigma_min < sigma_0;
    if !acts {
        return false;
    }
    let r = sigma_min / sigma_0;
    let delta2 = delta2_max * (1.0 - r * r);
    let raw = *lambda_inv;
    for block in [0, 3] {
        let top = (block..block + 3).fold(0.0_f64, |m, k| m.max(raw[(k, k)]));
        let floor = RIDGE_FLOOR * top;
        for k in block..block + 3 {
            lambda_inv[(k, k)] += delta2 * raw[(k, k)].max(floor);
        }
    }
    true
}

/// 1-norm condition number `‖A‖₁ ‖A⁻¹‖₁` of `A` from `A` and `A⁻¹`.
pub fn condition_1(a: &Matrix6<f64>, a_inv: &Matrix6<f64>) -> f64 {
    let norm1 = |m: &Matrix6<f64>| {
        (0..6).fold(0.0_f64, |a, c| {
            a.max(m.column(c).iter().map(|x| x.abs()).sum())
        })
    };
    norm1(a) * norm1(a_inv)
}

impl<const N: usize> ImpedanceController<N> {
    /// From the model terms in `self.data`: `M̄ = M + (I + K_T)⁻¹ B` (4)
    /// (N×N, kg·m²), `Yᵀ = J M̄⁻¹` and `Λ⁻¹ = J M̄⁻¹ Jᵀ` (with `M̄ = L Lᵀ`
    /// and `W = J L⁻ᵀ`: `Λ⁻¹ = W Wᵀ`, exactly symmetric, `Yᵀ = W L⁻¹`), the
    /// Cartesian inertia `Λ = (J M̄⁻¹ Jᵀ)⁻¹` (12) (6×6, kg and kg·m², world
    /// axes at the end effector) softened by [`singularity_ridge`], and
    /// `σ_min(J)` by warm inverse iteration on `J Jᵀ`. Near singularities
    /// (`σ_min < 2σ₀`, or `J Jᵀ` not factorisable) the SVD of `J` is
    /// updated for the rank decision of N1. Writes `terms.m_bar`, `y_t`,
    /// `lambda_inv`, `lambda`; `None` if `M̄`, `Λ⁻¹` or the SVD fail.
    pub(super) fn cartesian_inertia(&mut self) -> Option<InertiaStep> {
        let j = &self.data.j;
        let t = &mut self.terms;
        // Two independent factorisations, side by side so that their
        // dependency chains overlap: J Jᵀ (σ_min(J), N1) and M̄ = L Lᵀ.
        let jjt = gram(j);
        let jjt_chol = Cholesky::new(&jjt);
        t.m_bar = self.data.m;
        reduced_inertia(&mut t.m_bar, &self.b_scaled);
        let chol = Cholesky::new(&t.m_bar)?;
        t.y_t = *j;
        t.lambda_inv = chol.congruence_inverse(&mut t.y_t);
        // σ_min(J) from J Jᵀ: the singularity measure. The SVD of J is
        // computed only near singularities, where N1 needs its rank decision.
        self.n1_factor_valid = jjt_chol.is_some();
        let sigma_min = match &jjt_chol {
            Some(ch) => {
                self.jjt_min.update(&jjt, ch);
                self.n1_factor = j.transpose();
                ch.forward_rows(&mut self.n1_factor);
                self.jjt_min.value.max(0.0).sqrt()
            }
            None => 0.0,
        };
        let s = &self.settings;
        self.use_svd = sigma_min < 2.0 * s.singularity_sigma || jjt_chol.is_none();
        if self.use_svd && !self.svd.update(j) {
            return None;
        }
        let regularized = singularity_ridge(
            &mut t.lambda_inv,
            sigma_min,
            s.singularity_sigma,
            s.singularity_damping,
        );
        t.lambda = Cholesky::new(&t.lambda_inv)?.inverse();
        Some(InertiaStep {
            sigma_min,
            regularized,
            cond_lambda: condition_1(&t.lambda_inv, &t.lambda),
        })
    }

    /// `Λ̇` at the last cycle's state (6×6, kg/s and kg·m²/s): from
    /// `dM̄/dt = C + Cᵀ`, `Λ̇ = −Λ (J̇ Y + Yᵀ J̇ᵀ − Yᵀ (C + Cᵀ) Y) Λ`. For
    /// analysis; the cycle needs only `Λ̇ ṽ` ([`super::laws::half_lambda_dot_times`]).
    pub fn lambda_dot(&self) -> Matrix6<f64> {
        let y: SMatrix<f64, N, 6> = self.terms.y_t.transpose();
        let c = &self.data.c;
        let mdot = c + c.transpose();
        let jy = self.data.jdot * y;
        let dli = jy + jy.transpose() - y.transpose() * mdot * y;
        -(self.terms.lambda * dli * self.terms.lambda)
    }
}
