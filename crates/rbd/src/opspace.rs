//! Operational-space quantities: Cartesian inertia `Λ = (J M⁻¹ Jᵀ)⁻¹`, the
//! static null-space projector `N1 = I − J⁺J` and Khatib's dynamically
//! consistent projector `N3 = I − Jᵀ Λ J M⁻¹`.
//!
//! The functions take the joint-space inertia explicitly, so a controller can
//! pass the reduced inertia `M̄ = M + (I + K_T)⁻¹ B` of a flexible-joint arm
//! instead of the rigid `M`.

use nalgebra::{Matrix6, SMatrix, Vector6};

use crate::error::DynamicsError;
use crate::linalg::Cholesky;

/// Relative rank threshold: singular values of `J` below `RANK_TOL · σ_max`
/// count as zero.
pub const RANK_TOL: f64 = 1e-10;

/// Workspace and results of the operational-space computations for `N`
/// joints. Plain data; reuse it every cycle.
#[derive(Clone, Debug)]
pub struct OpSpace<const N: usize> {
    /// `M⁻¹ Jᵀ`, N×6.
    pub minv_jt: SMatrix<f64, N, 6>,
    /// `J M⁻¹ Jᵀ`, 6×6 (the inverse Cartesian inertia).
    pub lambda_inv: Matrix6<f64>,
    /// `Λ = (J M⁻¹ Jᵀ)⁻¹`, 6×6, kg / kg·m², symmetrised.
    pub lambda: Matrix6<f64>,
    /// Dynamically consistent generalised inverse `J̄ = M⁻¹ Jᵀ Λ`, N×6.
    pub jbar: SMatrix<f64, N, 6>,
    /// `N3 = I − Jᵀ Λ J M⁻¹ = I − Jᵀ J̄ᵀ` (acts on torques).
    pub n3: SMatrix<f64, N, N>,
    /// `N1 = I − J⁺ J`, symmetric.
    pub n1: SMatrix<f64, N, N>,
    /// Singular values of `J`, descending.
    pub sigma: Vector6<f64>,
    /// Rank of `J` by the [`RANK_TOL`] rule.
    pub rank: usize,
}

impl<const N: usize> Default for OpSpace<N> {
    fn default() -> Self {
        Self {
            minv_jt: SMatrix::zeros(),
            lambda_inv: Matrix6::zeros(),
            lambda: Matrix6::zeros(),
            jbar: SMatrix::zeros(),
            n3: SMatrix::identity(),
            n1: SMatrix::identity(),
            sigma: Vector6::zeros(),
            rank: 0,
        }
    }
}

impl<const N: usize> OpSpace<N> {
    /// `Λ = (J M⁻¹ Jᵀ)⁻¹` and `M⁻¹ Jᵀ`, from a factorised `M = L Lᵀ`
    /// (pass [`Cholesky::new`] of `M`, or of any other joint-space inertia).
    /// With `W = J L⁻ᵀ`: `J M⁻¹ Jᵀ = W Wᵀ` (exactly symmetric) and
    /// `J M⁻¹ = W L⁻¹`. O(N²·6).
    ///
    /// # Errors
    /// [`DynamicsError::SingularJacobian`] if `J M⁻¹ Jᵀ` is not positive
    /// definite in floating point.
    pub fn compute_lambda(
        &mut self,
        m_chol: &Cholesky<N>,
        j: &SMatrix<f64, 6, N>,
    ) -> Result<&Matrix6<f64>, DynamicsError> {
        let mut j_minv = *j;
        self.lambda_inv = m_chol.congruence_inverse(&mut j_minv);
        self.minv_jt = j_minv.transpose();
        let chol = Cholesky::new(&self.lambda_inv).ok_or(DynamicsError::SingularJacobian)?;
        let l = chol.inverse();
        // A rank-deficient J can still factorise on round-off pivots: accept
        // Λ only if it inverts J M⁻¹ Jᵀ to 1e-6.
        let residual = (l * self.lambda_inv - Matrix6::identity()).abs().max();
        if residual.is_nan() || residual > 1e-6 {
            return Err(DynamicsError::SingularJacobian);
        }
        self.lambda = l;
        Ok(&self.lambda)
    }

    /// `N3 = I − Jᵀ Λ J M⁻¹`, after [`OpSpace::compute_lambda`]. Also fills
    /// `J̄ = M⁻¹ Jᵀ Λ`. O(N²·6).
    pub fn compute_n3(&mut self, j: &SMatrix<f64, 6, N>) -> &SMatrix<f64, N, N> {
        self.jbar = self.minv_jt * self.lambda;
        self.n3 = SMatrix::<f64, N, N>::identity() - j.transpose() * self.jbar.transpose();
        &self.n3
    }

    /// Singular values and rank of `J`, and `N1 = I − Σ_{σ_k > tol} u_k u_kᵀ`
    /// with `u_k` the right singular vectors of `J` (from
    /// [`right_singular_vectors`]). Exactly symmetric.
    pub fn compute_n1(&mut self, j: &SMatrix<f64, 6, N>) -> &SMatrix<f64, N, N> {
        let (u, sigma) = right_singular_vectors(j);
        let smax = sigma[0];
        let tol = RANK_TOL * smax;
        let mut n1 = SMatrix::<f64, N, N>::identity();
        let mut rank = 0;
        for k in 0..6 {
            if sigma[k] > tol && sigma[k] > 0.0 {
                rank += 1;
                let uk = u.column(k);
                n1 -= uk * uk.transpose();
            }
        }
        self.sigma = sigma;
        self.rank = rank;
        self.n1 = (n1 + n1.transpose()) * 0.5;
        &self.n1
    }
}

/// Singular values of `J` (descending) and the matching right singular
/// vectors (unit columns of the N×6 result; columns for zero singular values
/// are zero), by one-sided Jacobi (Hestenes) orthogonalisation of the columns
/// of `Jᵀ`. Accurate to round-off relative to each singular value; works for
/// any `N`, including `N < 6`. No allocation.
pub fn right_singular_vectors<const N: usize>(
    j: &SMatrix<f64, 6, N>,
) -> (SMatrix<f64, N, 6>, Vector6<f64>) {
    let mut a = j.transpose();
    let mut rotation = Matrix6::identity();
    orthogonalize_columns(&mut a, &mut rotation, f64::EPSILON, 60);
    let mut norms = [0.0; 6];
    for (k, n) in norms.iter_mut().enumerate() {
        *n = a.column(k).norm();
    }
    let mut order = [0usize, 1, 2, 3, 4, 5];
    order.sort_by(|x, y| norms[*y].total_cmp(&norms[*x]));
    let mut u = SMatrix::<f64, N, 6>::zeros();
    let mut sigma = Vector6::zeros();
    for (slot, &k) in order.iter().enumerate() {
        sigma[slot] = norms[k];
        if norms[k] > 0.0 {
            u.set_column(slot, &(a.column(k) / norms[k]));
        }
    }
    (u, sigma)
}

/// One-sided Jacobi (Hestenes) orthogonalisation: rotates pairs of columns of
/// `a` (N×6) until every pair is orthogonal to `tol` relative to the product
/// of their norms, applying the same plane rotations to the columns of
/// `rotation` (6×6), so that `a_in · rotation_in⁻¹ · rotation_out = a_out`.
/// Starting from the previous call's `rotation` (with `a = Jᵀ · rotation`)
/// makes it a warm-started SVD. Returns the number of sweeps that rotated;
/// at most `max_sweeps` are made. No allocation.
pub fn orthogonalize_columns<const N: usize>(
    a: &mut SMatrix<f64, N, 6>,
    rotation: &mut Matrix6<f64>,
    tol: f64,
    max_sweeps: usize,
) -> usize {
    let mut sweeps = 0;
    for _ in 0..max_sweeps {
        let mut rotated = false;
        for p in 0..6 {
            for q in (p + 1)..6 {
                let (mut alpha, mut beta, mut gamma) = (0.0, 0.0, 0.0);
                for r in 0..N {
                    let (x, y) = (a[(r, p)], a[(r, q)]);
                    alpha += x * x;
                    beta += y * y;
                    gamma += x * y;
                }
                if gamma == 0.0 || gamma.abs() <= tol * (alpha * beta).sqrt() {
                    continue;
                }
                rotated = true;
                let zeta = (beta - alpha) / (2.0 * gamma);
                let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                for r in 0..N {
                    let (x, y) = (a[(r, p)], a[(r, q)]);
                    a[(r, p)] = c * x - s * y;
                    a[(r, q)] = s * x + c * y;
                }
                for r in 0..6 {
                    let (x, y) = (rotation[(r, p)], rotation[(r, q)]);
                    rotation[(r, p)] = c * x - s * y;
                    rotation[(r, q)] = s * x + c * y;
                }
            }
        }
        if !rotated {
            break;
        }
        sweeps += 1;
    }
    sweeps
}
