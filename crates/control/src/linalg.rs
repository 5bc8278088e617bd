//! Small dense linear algebra at static sizes, without allocation: an
//! in-place Cholesky factorisation and a warm-started Jacobi eigensolver for
//! symmetric matrices whose eigenvectors change slowly from call to call.

use nalgebra::{SMatrix, SVector};

/// Lower-triangular Cholesky factor `L` of a symmetric positive definite
/// `A = L Lᵀ` (only the lower triangle of `A` is read).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cholesky<const N: usize> {
    /// The factor; the strict upper triangle is zero.
    pub l: SMatrix<f64, N, N>,
}

impl<const N: usize> Cholesky<N> {
    /// Factorises `a`; `None` if a pivot is not positive and finite.
    #[inline]
    pub fn new(a: &SMatrix<f64, N, N>) -> Option<Self> {
        let mut l = SMatrix::<f64, N, N>::zeros();
        for j in 0..N {
            let mut d = a[(j, j)];
            for k in 0..j {
                d -= l[(j, k)] * l[(j, k)];
            }
            if !(d > 0.0 && d.is_finite()) {
                return None;
            }
            let djj = d.sqrt();
            l[(j, j)] = djj;
            let inv = 1.0 / djj;
            for i in (j + 1)..N {
                let mut s = a[(i, j)];
                for k in 0..j {
                    s -= l[(i, k)] * l[(j, k)];
                }
                l[(i, j)] = s * inv;
            }
        }
        Some(Self { l })
    }

    /// Solves `A x = b` in place for every column of `b`.
    #[inline]
    pub fn solve_in_place<const C: usize>(&self, b: &mut SMatrix<f64, N, C>) {
        for c in 0..C {
            // L y = b
            for i in 0..N {
                let mut s = b[(i, c)];
                for k in 0..i {
                    s -= self.l[(i, k)] * b[(k, c)];
                }
                b[(i, c)] = s / self.l[(i, i)];
            }
            // Lᵀ x = y
            for i in (0..N).rev() {
                let mut s = b[(i, c)];
                for k in (i + 1)..N {
                    s -= self.l[(k, i)] * b[(k, c)];
                }
                b[(i, c)] = s / self.l[(i, i)];
            }
        }
    }

    /// `A⁻¹ b` for one vector.
    #[inline]
    pub fn solve_vec(&self, b: &SVector<f64, N>) -> SVector<f64, N> {
        let mut x = *b;
        self.solve_in_place(&mut x);
        x
    }

    /// `A⁻¹`, symmetrised.
    pub fn inverse(&self) -> SMatrix<f64, N, N> {
        let mut x = SMatrix::<f64, N, N>::identity();
        self.solve_in_place(&mut x);
        (x + x.transpose()) * 0.5
    }
}

/// Eigen-decomposition `A = V diag(λ) Vᵀ` of a symmetric matrix, kept from
/// call to call. Each [`WarmEigen::update`] starts from the previous `V`
/// (rotating `A` into that basis) and runs cyclic Jacobi sweeps until the
/// off-diagonal part is negligible, so when `A` changes slowly one sweep is
/// typically enough. Column `k` of `V` follows the same eigenvector through
/// time (Jacobi rotations from a nearly diagonal start are small), which keeps
/// anything attached to a mode continuous. Eigenvalues are not sorted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WarmEigen<const N: usize> {
    /// Orthonormal eigenvectors, one per column.
    pub vectors: SMatrix<f64, N, N>,
    /// Eigenvalues, in the order of the columns of `vectors`.
    pub values: SVector<f64, N>,
    /// Sweeps used by the last update (for diagnostics and benchmarks).
    pub sweeps: usize,
}

impl<const N: usize> Default for WarmEigen<N> {
    fn default() -> Self {
        Self {
            vectors: SMatrix::identity(),
            values: SVector::zeros(),
            sweeps: 0,
        }
    }
}

/// Upper bound on Jacobi sweeps per update (convergence is quadratic; a cold
/// start of a 6×6 needs about 6).
pub const MAX_SWEEPS: usize = 20;

impl<const N: usize> WarmEigen<N> {
    /// Forgets the previous basis (the next update starts cold).
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// Decomposes the symmetric `a`, warm-started from the previous basis.
    /// Returns `false` if `a` has a non-finite entry (the state is then
    /// left unchanged).
    pub fn update(&mut self, a: &SMatrix<f64, N, N>) -> bool {
        if a.iter().any(|x| !x.is_finite()) {
            return false;
        }
        let v0 = self.vectors;
        let mut d = v0.transpose() * a * v0;
        let mut v = v0;
        let scale = a
            .iter()
            .fold(0.0_f64, |m, x| m.max(x.abs()))
            .max(f64::MIN_POSITIVE);
        let tol = 1e-15 * scale;
        let mut sweeps = 0;
        for _ in 0..MAX_SWEEPS {
            let mut off = 0.0_f64;
            for p in 0..N {
                for q in (p + 1)..N {
                    off = off.max(d[(p, q)].abs());
                }
            }
            if off <= tol {
                break;
            }
            sweeps += 1;
            for p in 0..N {
                for q in (p + 1)..N {
                    let apq = d[(p, q)];
                    if apq.abs() <= tol * 1e-3 {
                        continue;
                    }
                    let app = d[(p, p)];
                    let aqq = d[(q, q)];
                    let theta = (aqq - app) / (2.0 * apq);
                    let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                    let c = 1.0 / (t * t + 1.0).sqrt();
                    let s = t * c;
                    // D ← Jᵀ D J with the rotation J in the (p, q) plane.
                    for k in 0..N {
                        let dkp = d[(k, p)];
                        let dkq = d[(k, q)];
                        d[(k, p)] = c * dkp - s * dkq;
                        d[(k, q)] = s * dkp + c * dkq;
                    }
                    for k in 0..N {
                        let dpk = d[(p, k)];
                        let dqk = d[(q, k)];
                        d[(p, k)] = c * dpk - s * dqk;
                        d[(q, k)] = s * dpk + c * dqk;
                    }
                    d[(p, q)] = 0.0;
                    d[(q, p)] = 0.0;
                    for k in 0..N {
                        let vkp = v[(k, p)];
                        let vkq = v[(k, q)];
                        v[(k, p)] = c * vkp - s * vkq;
                        v[(k, q)] = s * vkp + c * vkq;
                    }
                }
            }
        }
        // Re-orthonormalise against drift (modified Gram-Schmidt).
        for j in 0..N {
            for k in 0..j {
                let r = v.column(k).dot(&v.column(j));
                let ck = v.column(k).into_owned();
                let mut cj = v.column_mut(j);
                cj -= ck * r;
            }
            let n = v.column(j).norm();
            v.column_mut(j).unscale_mut(n);
        }
        self.vectors = v;
        self.values = d.diagonal();
        self.sweeps = sweeps;
        true
    }

    /// `V diag(f(λ)) Vᵀ`.
    pub fn map(&self, f: impl Fn(f64) -> f64) -> SMatrix<f64, N, N> {
        let mut out = SMatrix::<f64, N, N>::zeros();
        for k in 0..N {
            let fk = f(self.values[k]);
            let vk = self.vectors.column(k);
            out += vk * vk.transpose() * fk;
        }
        (out + out.transpose()) * 0.5
    }

    /// Smallest and largest eigenvalue.
    pub fn extremes(&self) -> (f64, f64) {
        self.values
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(*v), hi.max(*v))
            })
    }
}

/// Singular value decomposition of a 6×N Jacobian `J = U Σ Vᵀ` kept from
/// call to call: one-sided Jacobi (Hestenes) on the columns of `Jᵀ R`, where
/// the 6×6 rotation `R` is the previous call's, so a slowly moving `J` needs
/// about one sweep. Gives the right singular vectors (unit columns of `u`,
/// N×6; zero columns for zero singular values) and the singular values in
/// the same order (not sorted).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WarmSvd<const N: usize> {
    /// Accumulated rotation.
    pub rotation: SMatrix<f64, 6, 6>,
    /// Right singular vectors of `J` (N×6), one per column.
    pub u: SMatrix<f64, N, 6>,
    /// Singular values, in the order of the columns of `u`.
    pub sigma: SVector<f64, 6>,
    /// Sweeps of the last update.
    pub sweeps: usize,
}

impl<const N: usize> Default for WarmSvd<N> {
    fn default() -> Self {
        Self {
            rotation: SMatrix::identity(),
            u: SMatrix::zeros(),
            sigma: SVector::zeros(),
            sweeps: 0,
        }
    }
}

impl<const N: usize> WarmSvd<N> {
    /// Decomposes `j`, warm-started. Returns `false` (state unchanged) for a
    /// non-finite `j`.
    pub fn update(&mut self, j: &SMatrix<f64, 6, N>) -> bool {
        if j.iter().any(|x| !x.is_finite()) {
            return false;
        }
        let mut a = j.transpose() * self.rotation;
        let mut r = self.rotation;
        let mut sweeps = 0;
        for _ in 0..MAX_SWEEPS {
            let mut rotated = false;
            for p in 0..6 {
                for q in (p + 1)..6 {
                    let (mut alpha, mut beta, mut gamma) = (0.0, 0.0, 0.0);
                    for k in 0..N {
                        let (x, y) = (a[(k, p)], a[(k, q)]);
                        alpha += x * x;
                        beta += y * y;
                        gamma += x * y;
                    }
                    if gamma == 0.0 || gamma.abs() <= 1e-15 * (alpha * beta).sqrt() {
                        continue;
                    }
                    rotated = true;
                    let zeta = (beta - alpha) / (2.0 * gamma);
                    let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                    let c = 1.0 / (1.0 + t * t).sqrt();
                    let s = c * t;
                    for k in 0..N {
                        let (x, y) = (a[(k, p)], a[(k, q)]);
                        a[(k, p)] = c * x - s * y;
                        a[(k, q)] = s * x + c * y;
                    }
                    for k in 0..6 {
                        let (x, y) = (r[(k, p)], r[(k, q)]);
                        r[(k, p)] = c * x - s * y;
                        r[(k, q)] = s * x + c * y;
                    }
                }
            }
            if !rotated {
                break;
            }
            sweeps += 1;
        }
        // Keep the rotation orthonormal.
        for jj in 0..6 {
            for k in 0..jj {
                let d = r.column(k).dot(&r.column(jj));
                let ck = r.column(k).into_owned();
                let mut cj = r.column_mut(jj);
                cj -= ck * d;
            }
            let n = r.column(jj).norm();
            r.column_mut(jj).unscale_mut(n);
        }
        self.rotation = r;
        for k in 0..6 {
            let n = a.column(k).norm();
            self.sigma[k] = n;
            if n > 0.0 {
                self.u.set_column(k, &(a.column(k) / n));
            } else {
                self.u.set_column(k, &SVector::<f64, N>::zeros());
            }
        }
        self.sweeps = sweeps;
        true
    }

    /// Largest singular value.
    pub fn sigma_max(&self) -> f64 {
        self.sigma.max()
    }

    /// Smallest of the six singular values.
    pub fn sigma_min(&self) -> f64 {
        self.sigma.min()
    }

    /// `N1 x = x − Σ_{σ_k > tol} u_k u_kᵀ x` with `tol = rank_tol · σ_max`.
    #[inline]
    pub fn project_n1(&self, x: &SVector<f64, N>, rank_tol: f64) -> SVector<f64, N> {
        let tol = rank_tol * self.sigma_max();
        let mut out = *x;
        for k in 0..6 {
            if self.sigma[k] > tol {
                let uk = self.u.column(k);
                out -= uk * uk.dot(x);
            }
        }
        out
    }

    /// `N1 = I − Σ_{σ_k > tol} u_k u_kᵀ` as a matrix.
    pub fn n1(&self, rank_tol: f64) -> SMatrix<f64, N, N> {
        let tol = rank_tol * self.sigma_max();
        let mut out = SMatrix::<f64, N, N>::identity();
        for k in 0..6 {
            if self.sigma[k] > tol {
                let uk = self.u.column(k);
                out -= uk * uk.transpose();
            }
        }
        (out + out.transpose()) * 0.5
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix6;

    fn spd(seed: u64) -> Matrix6<f64> {
        let mut s = seed;
        let mut r = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let a = Matrix6::from_fn(|_, _| r());
        a * a.transpose() + Matrix6::identity() * 0.1
    }

    #[test]
    fn cholesky_solves_and_inverts() {
        let a = spd(3);
        let ch = Cholesky::new(&a).expect("spd");
        let b = SVector::<f64, 6>::from_fn(|i, _| i as f64 - 2.0);
        let x = ch.solve_vec(&b);
        assert!((a * x - b).norm() < 1e-12);
        assert!((a * ch.inverse() - Matrix6::identity()).norm() < 1e-11);
        let mut bad = a;
        bad[(2, 2)] = -1.0;
        assert!(Cholesky::new(&bad).is_none());
    }

    #[test]
    fn warm_eigen_reconstructs_and_tracks() {
        let mut e = WarmEigen::<6>::default();
        let a = spd(11);
        assert!(e.update(&a));
        let rec = e.map(|l| l);
        assert!((rec - a).norm() < 1e-12 * a.norm());
        assert!((e.vectors.transpose() * e.vectors - Matrix6::identity()).norm() < 1e-13);
        let cold = e.sweeps;
        // A small change needs fewer sweeps and keeps the column order.
        let prev = e.vectors;
        let a2 = a + spd(12) * 1e-4;
        assert!(e.update(&a2));
        assert!(e.sweeps < cold, "warm {} vs cold {}", e.sweeps, cold);
        assert!((e.map(|l| l) - a2).norm() < 1e-12 * a2.norm());
        for k in 0..6 {
            assert!(prev.column(k).dot(&e.vectors.column(k)).abs() > 0.99);
        }
        // Non-finite input is refused.
        let mut nan = a;
        nan[(0, 1)] = f64::NAN;
        assert!(!e.update(&nan));
    }
}
