//! Dense linear algebra at static sizes, without allocation: a Cholesky
//! factorisation whose solves also run on the columns of a transposed
//! right-hand side (contiguous in nalgebra's column-major storage), and the
//! Gram product `A Aᵀ`.

use nalgebra::{SMatrix, SVector};

/// Lower-triangular Cholesky factor `L` of a symmetric positive definite
/// `A = L Lᵀ` (only the lower triangle of `A` is read).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cholesky<const N: usize> {
    /// The factor; the strict upper triangle is zero.
    pub l: SMatrix<f64, N, N>,
    /// `1 / L_ii`.
    pub inv_diag: SVector<f64, N>,
}

impl<const N: usize> Cholesky<N> {
    /// Factorises `a`; `None` if a pivot is not positive and finite.
    #[inline]
    pub fn new(a: &SMatrix<f64, N, N>) -> Option<Self> {
        // A = U D Uᵀ first (U unit lower, `c` = U D below the diagonal): its
        // chain from pivot to pivot holds one division and no square root.
        // The roots L = U D^½ are then independent of one another.
        let mut u = SMatrix::<f64, N, N>::zeros();
        let mut c = SMatrix::<f64, N, N>::zeros();
        let mut d = SVector::<f64, N>::zeros();
        for j in 0..N {
            let mut dj = a[(j, j)];
            for k in 0..j {
                dj -= c[(j, k)] * u[(j, k)];
            }
            if !(dj > 0.0 && dj.is_finite()) {
                return None;
            }
            d[j] = dj;
            let inv = 1.0 / dj;
            for i in (j + 1)..N {
                let mut s = a[(i, j)];
                for k in 0..j {
                    s -= c[(i, k)] * u[(j, k)];
                }
                c[(i, j)] = s;
                u[(i, j)] = s * inv;
            }
        }
        let mut l = SMatrix::<f64, N, N>::zeros();
        let mut inv_diag = SVector::<f64, N>::zeros();
        for j in 0..N {
            let r = d[j].sqrt();
            l[(j, j)] = r;
            inv_diag[j] = 1.0 / r;
            for i in (j + 1)..N {
                l[(i, j)] = u[(i, j)] * r;
            }
        }
        Some(Self { l, inv_diag })
    }

    /// Solves `A x = b` in place for every column of `b`. The columns are
    /// processed together, row by row, so their independent recurrences
    /// overlap.
    #[inline]
    pub fn solve_in_place<const C: usize>(&self, b: &mut SMatrix<f64, N, C>) {
        // L y = b
        for i in 0..N {
            for k in 0..i {
                let lik = self.l[(i, k)];
                for c in 0..C {
                    b[(i, c)] -= lik * b[(k, c)];
                }
            }
            let inv = self.inv_diag[i];
            for c in 0..C {
                b[(i, c)] *= inv;
            }
        }
        // Lᵀ x = y
        for i in (0..N).rev() {
            for k in (i + 1)..N {
                let lki = self.l[(k, i)];
                for c in 0..C {
                    b[(i, c)] -= lki * b[(k, c)];
                }
            }
            let inv = self.inv_diag[i];
            for c in 0..C {
                b[(i, c)] *= inv;
            }
        }
    }

    /// `Z ← Z L⁻ᵀ` for a `C×N` matrix `Z` (the first half of `Z A⁻¹`). The
    /// work is done on whole columns of `Z`, which are contiguous, so it
    /// vectorises across the `C` rows.
    #[inline]
    pub fn forward_rows<const C: usize>(&self, z: &mut SMatrix<f64, C, N>) {
        for i in 0..N {
            let mut acc = z.fixed_view::<C, 1>(0, i).into_owned();
            for k in 0..i {
                let lik = self.l[(i, k)];
                acc -= z.fixed_view::<C, 1>(0, k) * lik;
            }
            z.set_column(i, &(acc * self.inv_diag[i]));
        }
    }

    /// `Z ← Z L⁻¹` for a `C×N` matrix `Z` (the second half of `Z A⁻¹`),
    /// column-wise like [`Cholesky::forward_rows`].
    #[inline]
    pub fn backward_rows<const C: usize>(&self, z: &mut SMatrix<f64, C, N>) {
        for i in (0..N).rev() {
            let mut acc = z.fixed_view::<C, 1>(0, i).into_owned();
            for k in (i + 1)..N {
                let lki = self.l[(k, i)];
                acc -= z.fixed_view::<C, 1>(0, k) * lki;
            }
            z.set_column(i, &(acc * self.inv_diag[i]));
        }
    }

    /// `Z A⁻¹ Zᵀ` for a `C×N` matrix `Z`, exactly symmetric, with `Z`
    /// replaced by `Z A⁻¹`: with `W = Z L⁻ᵀ`, `Z A⁻¹ Zᵀ = W Wᵀ` and
    /// `Z A⁻¹ = W L⁻¹`. For `Z = J` and `A = M` these are `Λ⁻¹` and `J M⁻¹`.
    #[inline]
    pub fn congruence_inverse<const C: usize>(
        &self,
        z: &mut SMatrix<f64, C, N>,
    ) -> SMatrix<f64, C, C> {
        self.forward_rows(z);
        let g = gram(z);
        self.backward_rows(z);
        g
    }

    /// `A⁻¹ b` for one vector.
    #[inline]
    pub fn solve_vec(&self, b: &SVector<f64, N>) -> SVector<f64, N> {
        let mut x = *b;
        self.solve_in_place(&mut x);
        x
    }

    /// `A⁻¹ = L⁻ᵀ L⁻¹`, exactly symmetric.
    pub fn inverse(&self) -> SMatrix<f64, N, N> {
        // Z = L⁻¹ (lower triangular), column by column.
        let mut z = SMatrix::<f64, N, N>::zeros();
        for c in 0..N {
            z[(c, c)] = self.inv_diag[c];
            for i in (c + 1)..N {
                let mut s = 0.0;
                for k in c..i {
                    s -= self.l[(i, k)] * z[(k, c)];
                }
                z[(i, c)] = s * self.inv_diag[i];
            }
        }
        // A⁻¹ = Zᵀ Z, upper triangle then mirrored.
        let mut out = SMatrix::<f64, N, N>::zeros();
        for i in 0..N {
            for j in i..N {
                let mut s = 0.0;
                for k in j..N {
                    s += z[(k, i)] * z[(k, j)];
                }
                out[(i, j)] = s;
                out[(j, i)] = s;
            }
        }
        out
    }
}

/// `A Aᵀ` for an `R×C` matrix, as the sum of the outer products of its
/// columns (contiguous, so each term vectorises); exactly symmetric.
#[inline]
pub fn gram<const R: usize, const C: usize>(a: &SMatrix<f64, R, C>) -> SMatrix<f64, R, R> {
    let mut out = SMatrix::<f64, R, R>::zeros();
    for k in 0..C {
        let col = a.fixed_view::<R, 1>(0, k);
        for j in 0..R {
            let s = col[j];
            for i in 0..R {
                out[(i, j)] += col[i] * s;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix6;

    /// A Hilbert matrix plus `shift · I`: symmetric positive definite and
    /// badly conditioned for small shifts.
    fn spd(shift: f64) -> Matrix6<f64> {
        Matrix6::from_fn(|i, j| 1.0 / (i + j + 1) as f64) + Matrix6::identity() * shift
    }

    #[test]
    fn cholesky_solves_and_inverts() {
        let a = spd(0.1);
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
    fn row_solves_and_gram() {
        let a = spd(1e-3);
        let ch = Cholesky::new(&a).expect("spd");
        let z = SMatrix::<f64, 4, 6>::from_fn(|i, j| (i as f64 + 1.0) * (j as f64 - 2.5));
        // Z L⁻ᵀ, then Z A⁻¹: against the explicit triangular and full inverses.
        let l_inv = ch.l.try_inverse().expect("triangular");
        let mut w = z;
        ch.forward_rows(&mut w);
        assert!((w - z * l_inv.transpose()).norm() < 1e-11 * z.norm());
        // W Wᵀ = Z A⁻¹ Zᵀ, exactly symmetric.
        let g = gram(&w);
        assert_eq!(g, g.transpose());
        let want = z * a.try_inverse().expect("spd") * z.transpose();
        assert!((g - want).norm() < 1e-11 * want.norm());
        ch.backward_rows(&mut w);
        assert!((w * a - z).norm() < 1e-11 * z.norm());
        // Both at once.
        let mut za = z;
        assert_eq!(ch.congruence_inverse(&mut za), g);
        assert_eq!(za, w);
    }
}
