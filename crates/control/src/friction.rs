//! Motor friction compensation inside the joint torque loop (3): a
//! model-based feed-forward, and a friction observer that uses the measured
//! joint torque (the disturbance-observer form for flexible-joint robots with
//! joint torque sensing of Le Tien, Albu-Schäffer, De Luca and Hirzinger,
//! ICRA 2008), derived here from the motor equation.
//!
//! # The motor side
//!
//! Per joint, link-side units (after the gear), the motor equation (2) with
//! friction is
//!
//! `B θ̈ + τ = τ_m − τ_f(θ̇)`, `τ_f(v) = F_v v + F_c tanh(v/ε)`,
//!
//! with `τ = K(θ − q)` the measured joint torque (N·m), `τ_m` the motor
//! torque actually applied (N·m), `B` the motor inertia (kg·m²) and
//! `F_v` (N·m·s/rad), `F_c` (N·m), `ε` (rad/s) the robot file's friction. The
//! torque loop (3) computes `u = τ_d − K_T(τ − τ_d) − K_S τ̇`; the
//! compensation adds `τ̂` to it: `τ_m = u + τ̂`.
//!
//! # Feed-forward
//!
//! `τ̂ = F_v θ̇ + F_c tanh(θ̇/ε_ff)` from the measured motor velocity, with the
//! robot file's `F_v`, `F_c` and a smoothing `ε_ff` (rad/s) of its own. The
//! power that friction and compensation together deliver to the motor is
//! `θ̇ (τ̂ − τ_f(θ̇)) = F_c θ̇ (tanh(θ̇/ε_ff) − tanh(θ̇/ε)) ≤ 0` whenever the model
//! is exact and `ε_ff ≥ ε`: the compensation then never adds energy (it
//! under-compensates near zero velocity). A model that overestimates the
//! plant's friction injects energy.
//!
//! # Observer
//!
//! A nominal, frictionless motor of inertia `B_n` is driven by the torque the
//! loop applied without the compensation and by the measured joint torque,
//!
//! `B_n θ̈_n + τ = τ_m − τ̂`,
//!
//! and the estimate is the first-order observer output
//!
//! `τ̂ = L B_n (θ̇_n − θ̇)`, `L` the observer gain (1/s).
//!
//! Differentiating, `τ̂' = L [(τ_m − τ̂ − τ) − B_n θ̈]`, and the real motor gives
//! `τ_m − τ = B θ̈ + τ_f`, so `τ̂' = L [τ_f − τ̂ − (B_n − B) θ̈]`. With the
//! matched inertia `B_n = B` this is `τ̂' = L (τ_f − τ̂)`: the estimate is the
//! friction low-passed at `L`, and the motor feels only `s/(s + L) τ_f`. In
//! general, `r = τ̂ + L (B_n − B) θ̇` obeys
//!
//! `ṙ = L (f̃(θ̇) − r)`, `f̃(v) = τ_f(v) + L (B_n − B) v`,
//!
//! and the power that friction and observer deliver to the motor is
//! `P = θ̇ (τ̂ − τ_f(θ̇)) = −θ̇ (f̃(θ̇) − r)`.
//!
//! **Passivity.** If `f̃` is non-decreasing, the storage
//! `W(r) = (1/L) ∫₀^r f̃⁻¹(s) ds ≥ 0` (zero at `r = 0`) has
//! `Ẇ = f̃⁻¹(r) (f̃(θ̇) − r)`, and with `a = f̃(θ̇)`, `b = r`:
//! `P + Ẇ = −(a − b)(f̃⁻¹(a) − f̃⁻¹(b)) ≤ 0`. The energy friction and observer
//! supply to the motor, `∫₀ᵗ P dt`, therefore never exceeds the initial
//! storage `W(r(0))`, which is zero for an observer started at rest with
//! `τ̂ = 0`. The condition `f̃' ≥ 0` for all velocities, with
//! `inf τ_f' = F_v` (reached at large `|θ̇|`, where the smoothed sign is
//! flat), is
//!
//! `L (B − B_n) ≤ F_v`,
//!
//! satisfied for any friction and any gain by `B_n ≥ B`. A nominal inertia
//! below `B − F_v/L` makes `f̃` decreasing at speed: the observer then adds
//! a negative Maxwell element (damping `L(B − B_n) − F_v`) and can pump
//! energy into fast motions. The torque loop then acts on a motor whose
//! friction is replaced by this passive element; at rest `τ̂ → τ_f`, which
//! removes the Coulomb friction's steady-state error.
//!
//! **Discrete time.** At each torque-loop tick (period `h`) the nominal
//! velocity advances by `h (τ_m,applied − τ̂_prev − τ̄)/B_n`, with the
//! applied motor torque of the last period (after saturation, so that a
//! clamped command does not wind the observer up) and `τ̄` the mean of the
//! last two joint-torque samples; then `τ̂ = L B_n (θ̇_n − θ̇)`. The first
//! call starts the observer at `θ̇_n = θ̇`, `τ̂ = 0`. Stable for `L h < 2`; the
//! robot file and the scenarios require `L h < 1`.

use nalgebra::SVector;
use serde::{Deserialize, Serialize};

/// Which friction compensation the torque loop applies
/// (`[torque_loop] friction_compensation`, `[plant] friction_compensation`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FrictionCompensation {
    /// None: `τ_m = u`, the torque loop (3) alone.
    #[default]
    None,
    /// Model-based feed-forward from the measured motor velocity.
    Feedforward,
    /// The friction observer driven by the measured joint torque.
    Observer,
}

impl FrictionCompensation {
    /// Every mode, in the order of the robot-file documentation.
    pub const ALL: [FrictionCompensation; 3] = [
        FrictionCompensation::None,
        FrictionCompensation::Feedforward,
        FrictionCompensation::Observer,
    ];

    /// Name as in robot and scenario files.
    pub fn name(self) -> &'static str {
        match self {
            FrictionCompensation::None => "none",
            FrictionCompensation::Feedforward => "feedforward",
            FrictionCompensation::Observer => "observer",
        }
    }
}

/// Parameters of the friction compensation, per joint, link-side units.
#[derive(Clone, Debug, PartialEq)]
pub struct FrictionCompensationParams<const N: usize> {
    /// The mode.
    pub mode: FrictionCompensation,
    /// Coulomb level of the feed-forward model `F_c`, N·m.
    pub coulomb: SVector<f64, N>,
    /// Viscous coefficient of the feed-forward model `F_v`, N·m·s/rad.
    pub viscous: SVector<f64, N>,
    /// Velocity scale `ε_ff` of the feed-forward's smoothed sign, rad/s (> 0).
    pub smoothing: f64,
    /// Observer gain `L`, 1/s (≥ 0).
    pub observer_gain: f64,
    /// Nominal motor inertia `B_n` of the observer, kg·m² (> 0).
    pub nominal_inertia: SVector<f64, N>,
}

impl<const N: usize> FrictionCompensationParams<N> {
    /// No compensation (zero model, unit nominal inertia).
    pub fn none() -> Self {
        Self {
            mode: FrictionCompensation::None,
            coulomb: SVector::zeros(),
            viscous: SVector::zeros(),
            smoothing: 1.0,
            observer_gain: 0.0,
            nominal_inertia: SVector::repeat(1.0),
        }
    }

    /// The feed-forward torque `F_v θ̇ + F_c tanh(θ̇/ε_ff)` of joint `i` at
    /// the motor velocity `theta_dot` (rad/s), N·m.
    #[inline]
    pub fn feedforward(&self, i: usize, theta_dot: f64) -> f64 {
        self.viscous[i] * theta_dot + self.coulomb[i] * (theta_dot / self.smoothing).tanh()
    }

    /// Passivity margin of the observer per joint against a motor of
    /// inertia `b` (kg·m²) with viscous friction `viscous` (N·m·s/rad):
    /// `F_v − L (B − B_n)` in N·m·s/rad; non-negative where the observer is
    /// passive (see the module documentation).
    pub fn observer_passivity_margin(
        &self,
        b: &SVector<f64, N>,
        viscous: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        SVector::from_fn(|i, _| viscous[i] - self.observer_gain * (b[i] - self.nominal_inertia[i]))
    }
}

/// What the torque loop reads in one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorqueLoopInput<const N: usize> {
    /// Desired joint torque `τ_d`, N·m.
    pub tau_d: SVector<f64, N>,
    /// Measured joint torque `τ = K(θ − q)`, N·m.
    pub tau: SVector<f64, N>,
    /// Its rate `τ̇`, N·m/s.
    pub tau_dot: SVector<f64, N>,
    /// Measured motor velocity `θ̇` (after the gear), rad/s.
    pub theta_dot: SVector<f64, N>,
    /// Motor torque applied over the last period (after any saturation), N·m.
    pub tau_m_applied: SVector<f64, N>,
    /// Time since the last tick, s (> 0).
    pub dt: f64,
}

/// The observer's memory.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ObserverState<const N: usize> {
    /// Nominal motor velocity `θ̇_n`, rad/s.
    pub(crate) nominal_velocity: SVector<f64, N>,
    /// Joint torque of the last tick, N·m.
    pub(crate) last_tau: SVector<f64, N>,
    /// Whether the observer has been started.
    pub(crate) started: bool,
}

impl<const N: usize> ObserverState<N> {
    pub(crate) fn new() -> Self {
        Self {
            nominal_velocity: SVector::zeros(),
            last_tau: SVector::zeros(),
            started: false,
        }
    }
}

/// The compensation torque `τ̂` of one tick (N·m) for `params`, updating the
/// observer state; `previous` is the `τ̂` of the last tick. A non-finite
/// reading gives zero (and restarts the observer), a period `dt ≤ 0` holds
/// the last estimate. O(N), no allocation.
pub(crate) fn compensation_torque<const N: usize>(
    params: &FrictionCompensationParams<N>,
    state: &mut ObserverState<N>,
    input: &TorqueLoopInput<N>,
    previous: &SVector<f64, N>,
) -> SVector<f64, N> {
    let finite = (input.theta_dot.sum() + input.tau.sum() + input.tau_m_applied.sum()).is_finite();
    match params.mode {
        FrictionCompensation::None => SVector::zeros(),
        FrictionCompensation::Feedforward if finite => {
            SVector::from_fn(|i, _| params.feedforward(i, input.theta_dot[i]))
        }
        FrictionCompensation::Feedforward => SVector::zeros(),
        FrictionCompensation::Observer => {
            if !finite {
                // A non-finite reading restarts the observer at the next
                // finite one; no compensation meanwhile.
                state.started = false;
                return SVector::zeros();
            }
            if !state.started {
                state.nominal_velocity = input.theta_dot;
                state.last_tau = input.tau;
                state.started = true;
                return SVector::zeros();
            }
            if !(input.dt > 0.0 && input.dt.is_finite()) {
                return *previous;
            }
            let h = input.dt;
            let l = params.observer_gain;
            SVector::from_fn(|i, _| {
                let b_n = params.nominal_inertia[i];
                let tau_mean = 0.5 * (state.last_tau[i] + input.tau[i]);
                state.nominal_velocity[i] +=
                    h * (input.tau_m_applied[i] - previous[i] - tau_mean) / b_n;
                state.last_tau[i] = input.tau[i];
                l * b_n * (state.nominal_velocity[i] - input.theta_dot[i])
            })
        }
    }
}
