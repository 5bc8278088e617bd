//! The joint torque loop (3) and the reduced inertia of the singular
//! perturbation model (4).
//!
//! `τ_m = τ_d − K_T (τ − τ_d) − K_S τ̇`, with diagonal `K_T` (dimensionless)
//! and `K_S` (s). On the flexible-joint plant (1)–(2), with `τ = K(θ − q)`,
//! the link side then behaves like a rigid robot whose inertia is
//! `M̄ = M + (I + K_T)⁻¹ B`. [`JointTorqueController::command`] adds the
//! motor friction compensation of [`crate::friction`] to (3).

use nalgebra::SVector;

use crate::friction::{
    compensation_torque, FrictionCompensation, FrictionCompensationParams, ObserverState,
    TorqueLoopInput,
};

/// Diagonal joint torque controller (3) with an optional friction
/// compensation. `update` is (3) alone, O(N), pure; `command` is (3) plus
/// the compensation, O(N), with the observer's state. Neither allocates.
#[derive(Clone, Debug, PartialEq)]
pub struct JointTorqueController<const N: usize> {
    /// Torque gain `K_T` per joint, dimensionless, ≥ 0.
    pub k_t: SVector<f64, N>,
    /// Torque-derivative gain `K_S` per joint, s, ≥ 0.
    pub k_s: SVector<f64, N>,
    /// Friction compensation added by [`JointTorqueController::command`].
    pub compensation: FrictionCompensationParams<N>,
    observer: ObserverState<N>,
    /// The compensation torque of the last `command`, N·m.
    tau_hat: SVector<f64, N>,
}

impl<const N: usize> JointTorqueController<N> {
    /// A controller with gains `k_t`, `k_s` and no friction compensation.
    pub fn new(k_t: SVector<f64, N>, k_s: SVector<f64, N>) -> Self {
        Self::with_compensation(k_t, k_s, FrictionCompensationParams::none())
    }

    /// A controller with gains `k_t`, `k_s` and the friction compensation
    /// `compensation`.
    pub fn with_compensation(
        k_t: SVector<f64, N>,
        k_s: SVector<f64, N>,
        compensation: FrictionCompensationParams<N>,
    ) -> Self {
        Self {
            k_t,
            k_s,
            compensation,
            observer: ObserverState::new(),
            tau_hat: SVector::zeros(),
        }
    }

    /// Motor torque `τ_m = τ_d − K_T (τ − τ_d) − K_S τ̇` from the desired
    /// joint torque `tau_d`, the measured joint torque `tau` and its rate
    /// `tau_dot` (N·m, N·m/s): (3) without friction compensation.
    #[inline]
    pub fn update(
        &self,
        tau_d: &SVector<f64, N>,
        tau: &SVector<f64, N>,
        tau_dot: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        SVector::<f64, N>::from_fn(|i, _| {
            tau_d[i] - self.k_t[i] * (tau[i] - tau_d[i]) - self.k_s[i] * tau_dot[i]
        })
    }

    /// One tick of the torque loop: (3) plus the friction compensation,
    /// `τ_m = u + τ̂` (N·m) with `u` from [`JointTorqueController::update`]
    /// and `τ̂` the feed-forward or the observer estimate of
    /// [`crate::friction`]. With no compensation this is exactly `update`.
    #[inline]
    pub fn command(&mut self, input: &TorqueLoopInput<N>) -> SVector<f64, N> {
        let u = self.update(&input.tau_d, &input.tau, &input.tau_dot);
        if self.compensation.mode == FrictionCompensation::None {
            return u;
        }
        let previous = self.tau_hat;
        self.tau_hat =
            compensation_torque(&self.compensation, &mut self.observer, input, &previous);
        u + self.tau_hat
    }

    /// The compensation torque `τ̂` added by the last
    /// [`JointTorqueController::command`], N·m (zero without compensation).
    #[inline]
    pub fn compensation_torque(&self) -> &SVector<f64, N> {
        &self.tau_hat
    }

    /// Forgets the observer's state; the next `command` starts it afresh.
    pub fn reset(&mut self) {
        self.observer = ObserverState::new();
        self.tau_hat = SVector::zeros();
    }
}
