//! The numeric tolerances of the controllers, in one place, each with the
//! decision it makes.

/// Rank threshold of `J` (relative to `σ_max`) for the projector N1 (15):
/// the one of the dense operational-space quantities of the dynamics crate.
pub const RANK_TOL: f64 = impedance_rbd::RANK_TOL;

/// Tolerance of the warm-started eigensolvers in the cycle (`Λ^½`, the
/// modes of the double diagonalization, `K_d^½`): the tracked eigenvectors
/// are within about 1e-4 rad of the exact ones in every plane (usually after
/// one first-order step per cycle at 1 kHz, else after Jacobi sweeps), so
/// the damping differs from the exact design by about 1e-4 relative, far
/// below anything the closed loop feels. A cold start converges to
/// round-off.
pub const RT_EIGEN_TOL: f64 = 1e-4;

/// A smoothed gain is at its target once within this relative distance
/// (relative to `max(|target|, GAIN_FLOOR)`).
pub const GAIN_SETTLED: f64 = 1e-12;

/// Absolute floor of the scale in [`GAIN_SETTLED`].
pub const GAIN_FLOOR: f64 = 1e-9;

/// The tracked null-space direction is restarted from the largest column of
/// N1 when its projection is shorter than this (it left the null space, or
/// the first cycle).
pub const NULL_DIRECTION_MIN: f64 = 1e-6;

/// A stiffness matrix is symmetric if `max|K − Kᵀ| ≤ SYMMETRY · max(max|K|, 1)`.
pub const SYMMETRY: f64 = 1e-9;

/// A damping matrix `D` counts as positive semidefinite if `D + PSD_SHIFT ·
/// max|D| · I` has a Cholesky factor.
pub const PSD_SHIFT: f64 = 1e-12;

/// Roll-pitch-yaw errors: `|cos(pitch)|` is floored at this value near the
/// representation's singularity at pitch ±π/2 (flagged as near singular).
pub const RPY_COS_PITCH_MIN: f64 = 1e-3;

/// A setpoint rotation `R` is accepted if every entry of `RᵀR − I` is
/// within this value (and `det R > 0`): a float32 rotation (about 1e-7)
/// passes, a matrix off by a visible scale or shear does not.
pub const ROTATION_TOL: f64 = 1e-6;

/// Floor of the singularity ridge, relative to the largest diagonal entry
/// of `Λ⁻¹` in the same block (translational or rotational); see
/// [`crate::impedance::inertia::singularity_ridge`].
pub const RIDGE_FLOOR: f64 = 1e-2;
