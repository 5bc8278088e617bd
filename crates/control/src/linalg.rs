//! Small dense linear algebra at static sizes, without allocation: the
//! Cholesky factorisation (from `impedance-rbd`, re-exported), the smallest
//! eigenvalue by warm inverse iteration, and warm-started eigen and singular
//! value decompositions for matrices that change slowly from call to call.

use nalgebra::{SMatrix, SVector};

pub use impedance_rbd::linalg::{gram, Cholesky};

/// The smallest eigenvalue of a symmetric positive definite matrix and its
/// eigenvector, by inverse iteration warm-started from the previous vector:
/// two iterations per update track a slowly changing matrix (30 on the first
/// update). The Rayleigh quotient is never below the true smallest
/// eigenvalue, and converges fastest exactly where it matters, when that
/// eigenvalue is small compared with the next one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmallestEigen<const N: usize> {
    /// Unit eigenvector estimate.
    pub vector: SVector<f64, N>,
    /// Eigenvalue estimate (Rayleigh quotient).
    pub value: f64,
    warm: bool,
}

impl<const N: usize> Default for SmallestEigen<N> {
    fn default() -> Self {
        Self {
            vector: SVector::<f64, N>::from_fn(|i, _| 1.0 / ((i + 1) as f64)).normalize(),
            value: 0.0,
            warm: false,
        }
    }
}

impl<const N: usize> SmallestEigen<N> {
    /// Updates the estimate for `a`, given its Cholesky factor.
    pub fn update(&mut self, a: &SMatrix<f64, N, N>, chol: &Cholesky<N>) {
        let iterations = if self.warm { 1 } else { 30 };
        let mut v = self.vector;
        for _ in 0..iterations {
            let w = chol.solve_vec(&v);
            let n = w.norm();
            if !(n.is_finite() && n > 0.0) {
                break;
            }
            v = w / n;
        }
        self.vector = v;
        self.value = v.dot(&(a * v));
        self.warm = true;
    }
}

/// Eigen-decomposition `A = V diag(λ) Vᵀ` of a symmetric matrix, kept from
/// call to call. Each [`WarmEigen::update`] starts from the previous `V`
/// (rotating `A` into that basis). When every remaining rotation is small
/// it takes one first-order step (one small Jacobi rotation per plane, no
/// sweep); otherwise it runs round-robin Jacobi sweeps until every rotation
/// is below the tolerance. When `A` changes slowly the first-order step is
/// the rule. Column `k` of `V` follows the same eigenvector through
/// time (Jacobi rotations from a nearly diagonal start are small), which keeps
/// anything attached to a mode continuous. Eigenvalues are not sorted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WarmEigen<const N: usize> {
    /// Orthonormal eigenvectors, one per column.
    pub vectors: SMatrix<f64, N, N>,
    /// Eigenvalues, in the order of the columns of `vectors`.
    pub values: SVector<f64, N>,
    /// Sweeps used by the last update (for diagnostics and benchmarks); a
    /// first-order step counts as one.
    pub sweeps: usize,
    /// Whether the last update was a first-order step (no sweep).
    pub first_order: bool,
    /// Stop when every off-diagonal entry `a_pq` of `Vᵀ A V` is below
    /// `tolerance · |a_qq − a_pp|`, i.e. when no eigenvector is off by more
    /// than about `tolerance` rad in any plane (or below `1e-15 · max|A|`,
    /// which covers exact zeros and equal eigenvalues).
    pub tolerance: f64,
    updates: u32,
}

impl<const N: usize> Default for WarmEigen<N> {
    fn default() -> Self {
        Self {
            vectors: SMatrix::identity(),
            values: SVector::zeros(),
            sweeps: 0,
            first_order: false,
            tolerance: 1e-15,
            updates: 0,
        }
    }
}

/// The Jacobi rotation `(t, c)` (`t = tan φ`, `c = cos φ`) of a 2×2 block
/// whose off-diagonal is small against its gap, from `r = a_pq / (a_qq −
/// a_pp)`: the series `t = r − r³ + 2r⁵ − 5r⁷` and `c = 1 − t²/2 + 3t⁴/8 −
/// 5t⁶/16`, exact to round-off for `|r| ≤ 1e-2` and free of square roots.
#[inline]
fn small_rotation(r: f64) -> (f64, f64) {
    let r2 = r * r;
    let t = r * (1.0 - r2 * (1.0 - r2 * (2.0 - 5.0 * r2)));
    let t2 = t * t;
    (t, 1.0 - t2 * (0.5 - t2 * (0.375 - 0.3125 * t2)))
}

/// The Jacobi rotation `(t, c)` (`t = tan φ`, `c = cos φ`, `|φ| ≤ π/4`) that
/// zeroes `a_pq` of a symmetric 2×2 block; by [`small_rotation`] when `a_pq`
/// is small compared with `a_qq − a_pp` (the warm-started case).
#[inline]
fn jacobi_rotation(app: f64, aqq: f64, apq: f64) -> (f64, f64) {
    let gap = aqq - app;
    if gap.abs() > 1e3 * apq.abs() {
        small_rotation(apq / gap)
    } else {
        let theta = gap / (2.0 * apq);
        let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
        (t, 1.0 / (t * t + 1.0).sqrt())
    }
}

/// Columns `p < q` of `v` (stored as `v[column][row]`) rotated in their
/// plane: `(v_p, v_q) ← (c v_p − s v_q, s v_p + c v_q)`.
#[inline]
fn rotate_columns<const N: usize>(v: &mut [[f64; N]; N], p: usize, q: usize, c: f64, s: f64) {
    let (lo, hi) = v.split_at_mut(q);
    for (x, y) in lo[p].iter_mut().zip(hi[0].iter_mut()) {
        let (xp, xq) = (*x, *y);
        *x = c * xp - s * xq;
        *y = s * xp + c * xq;
    }
}

/// Pair `slot` of round `round` of the round-robin (circle) schedule on `n`
/// indices: every pair appears once in the `n − 1` rounds (`n` even; for odd
/// `n` a dummy index sits out), and the pairs of one round are disjoint.
/// Returned with the smaller index first; `None` for the dummy's pair.
#[inline]
fn round_robin_pair(n: usize, round: usize, slot: usize) -> Option<(usize, usize)> {
    let m = n + (n % 2); // even
    let pos = |i: usize| -> usize {
        // Index 0 stays; the others rotate.
        if i == 0 {
            0
        } else {
            1 + (i - 1 + round) % (m - 1)
        }
    };
    let a = pos(slot);
    let b = pos(m - 1 - slot);
    if a >= n || b >= n || a == b {
        return None;
    }
    Some((a.min(b), a.max(b)))
}

/// Upper bound on Jacobi sweeps per update (convergence is quadratic; a cold
/// start of a 6×6 needs about 6).
pub const MAX_SWEEPS: usize = 20;

impl<const N: usize> WarmEigen<N> {
    /// Forgets the previous basis (the next update starts cold).
    pub fn reset(&mut self) {
        *self = Self {
            tolerance: self.tolerance,
            ..Self::default()
        };
    }

    /// A solver that stops at `tolerance` (the largest rotation left, rad).
    pub fn with_tolerance(tolerance: f64) -> Self {
        Self {
            tolerance,
            ..Self::default()
        }
    }

    /// Decomposes the symmetric `a`, warm-started from the previous basis.
    /// Returns `false` if `a` has a non-finite entry (the state is then
    /// left unchanged).
    pub fn update(&mut self, a: &SMatrix<f64, N, N>) -> bool {
        // Branch-free (the common case is all finite).
        if !a.iter().fold(true, |ok, x| ok & x.is_finite()) {
            return false;
        }
        // d = Vᵀ A V (upper triangle from A V, mirrored), as plain arrays for
        // the rotations: d symmetric with both triangles, v[col][row] = V.
        let av = a * self.vectors;
        let mut d = [[0.0_f64; N]; N];
        let mut v = [[0.0_f64; N]; N];
        for p in 0..N {
            let vp = self.vectors.fixed_view::<N, 1>(0, p);
            #[allow(clippy::needless_range_loop)] // both triangles of d at once
            for q in p..N {
                let x = vp.dot(&av.fixed_view::<N, 1>(0, q));
                d[p][q] = x;
                d[q][p] = x;
            }
            for (x, y) in v[p].iter_mut().zip(vp.iter()) {
                *x = *y;
            }
        }
        // Scale: the largest diagonal entry in absolute value (for a positive
        // semidefinite A, its largest entry).
        let scale = (0..N)
            .fold(0.0_f64, |m, i| m.max(d[i][i].abs()))
            .max(f64::MIN_POSITIVE);
        // A cold start always converges fully.
        let tol = if self.updates == 0 {
            1e-15
        } else {
            self.tolerance
        };
        let floor = 1e-15 * scale;
        let converged =
            |app: f64, aqq: f64, apq: f64| apq.abs() <= floor.max(tol * (aqq - app).abs());
        let mut sweeps = 0;
        // Warm case: every off-diagonal entry small against its diagonal
        // gap. Then one pass of small rotations does the work of a sweep:
        // with r_pq = d_pq / (d_qq − d_pp), the rotation of each plane by
        // r_pq (its own Jacobi rotation, [`small_rotation`]) leaves
        // off-diagonal terms of second order, and the diagonal gains the
        // second-order eigenvalue shifts
        // Σ_q d_pq² / (d_pp − d_qq). The rotations keep V orthonormal.
        if self.updates > 0 {
            let r_max = tol.sqrt().min(1e-2);
            let mut first_order = true;
            let mut any = false;
            let mut ratio = [[0.0_f64; N]; N];
            let mut shift = [0.0_f64; N];
            'pairs: for p in 0..N {
                for q in (p + 1)..N {
                    let apq = d[p][q];
                    if converged(d[p][p], d[q][q], apq) {
                        continue;
                    }
                    // The step leaves angles of order r_pq²; it needs
                    // |r_pq| ≤ 1e-2 for [`small_rotation`].
                    let gap = d[q][q] - d[p][p];
                    let small = apq.abs() <= r_max * gap.abs();
                    if !small {
                        first_order = false;
                        break 'pairs;
                    }
                    any = true;
                    let w = apq / gap;
                    ratio[p][q] = w;
                    shift[p] -= apq * w;
                    shift[q] += apq * w;
                }
            }
            if first_order {
                if any {
                    for (p, row) in ratio.iter().enumerate() {
                        for (q, &r) in row.iter().enumerate().skip(p + 1) {
                            if r == 0.0 {
                                continue;
                            }
                            let (t, c) = small_rotation(r);
                            rotate_columns(&mut v, p, q, c, t * c);
                        }
                    }
                    for (p, row) in d.iter_mut().enumerate() {
                        for (q, x) in row.iter_mut().enumerate() {
                            if p != q {
                                *x = 0.0;
                            }
                        }
                        row[p] += shift[p];
                    }
                    sweeps = 1;
                }
                self.first_order = true;
                return self.finish(v, &d, sweeps);
            }
        }
        self.first_order = false;
        for _ in 0..MAX_SWEEPS {
            let done = (0..N).all(|p| ((p + 1)..N).all(|q| converged(d[p][p], d[q][q], d[p][q])));
            if done {
                break;
            }
            sweeps += 1;
            // A round-robin sweep: each round is a set of disjoint pairs,
            // whose rotation parameters are independent of one another.
            for round in 0..N.saturating_sub(1) + (N % 2) {
                let mut params = [(0usize, 0usize, 0.0_f64, 1.0_f64, 0.0_f64); 8];
                let mut n_par = 0;
                for slot in 0..N.div_ceil(2) {
                    let Some((p, q)) = round_robin_pair(N, round, slot) else {
                        continue;
                    };
                    let apq = d[p][q];
                    if converged(d[p][p], d[q][q], apq) || n_par >= params.len() {
                        continue;
                    }
                    let (t, c) = jacobi_rotation(d[p][p], d[q][q], apq);
                    params[n_par] = (p, q, t, c, apq);
                    n_par += 1;
                }
                for &(p, q, t, c, apq) in &params[..n_par] {
                    let s = t * c;
                    // D ← Jᵀ D J in the (p, q) plane, on the symmetric storage.
                    #[allow(clippy::needless_range_loop)] // rows and columns of d at once
                    for k in 0..N {
                        if k == p || k == q {
                            continue;
                        }
                        let dkp = d[k][p];
                        let dkq = d[k][q];
                        let np = c * dkp - s * dkq;
                        let nq = s * dkp + c * dkq;
                        d[k][p] = np;
                        d[p][k] = np;
                        d[k][q] = nq;
                        d[q][k] = nq;
                    }
                    d[p][p] -= t * apq;
                    d[q][q] += t * apq;
                    d[p][q] = 0.0;
                    d[q][p] = 0.0;
                    rotate_columns(&mut v, p, q, c, s);
                }
            }
        }
        self.finish(v, &d, sweeps)
    }

    /// Stores the basis and eigenvalues of an update (re-orthonormalising the
    /// basis every 128 updates) and counts the update.
    fn finish(&mut self, mut v: [[f64; N]; N], d: &[[f64; N]; N], sweeps: usize) -> bool {
        // Re-orthonormalise against drift now and then (modified Gram-Schmidt).
        if self.updates.is_multiple_of(128) {
            for j in 0..N {
                for k in 0..j {
                    let r: f64 = (0..N).map(|i| v[k][i] * v[j][i]).sum();
                    let vk = v[k];
                    for (x, y) in v[j].iter_mut().zip(vk.iter()) {
                        *x -= r * y;
                    }
                }
                let n = v[j].iter().map(|x| x * x).sum::<f64>().sqrt();
                for x in v[j].iter_mut() {
                    *x /= n;
                }
            }
        }
        self.updates = self.updates.wrapping_add(1);
        for (c, col) in v.iter().enumerate() {
            for (r, x) in col.iter().enumerate() {
                self.vectors[(r, c)] = *x;
            }
            self.values[c] = d[c][c];
        }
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
        let sweeps = impedance_rbd::orthogonalize_columns(&mut a, &mut r, 1e-15, MAX_SWEEPS);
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
    fn round_robin_covers_every_pair_once_with_disjoint_rounds() {
        for n in [2usize, 3, 6, 7] {
            let rounds = n.saturating_sub(1) + (n % 2);
            let mut seen = std::collections::HashSet::new();
            for r in 0..rounds {
                let mut used = std::collections::HashSet::new();
                for slot in 0..n.div_ceil(2) {
                    if let Some((p, q)) = round_robin_pair(n, r, slot) {
                        assert!(p < q && q < n);
                        assert!(used.insert(p) && used.insert(q), "round {r} not disjoint");
                        assert!(seen.insert((p, q)), "pair ({p}, {q}) twice");
                    }
                }
            }
            assert_eq!(seen.len(), n * (n - 1) / 2, "n = {n}");
        }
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
