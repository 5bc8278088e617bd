//! The torque limits on `τ_d` and the fallback.

use impedance_rbd::gravity;
use nalgebra::SVector;

use super::ImpedanceController;
use crate::controller::Output;

impl<const N: usize> ImpedanceController<N> {
    /// Applies, in place, the torque-rate limit `|τ_d − τ_d,prev| ≤ ρ dt`
    /// (`ρ` = `limits.torque_rate`, N·m/s, over this cycle's period `dt`, s;
    /// against the previous output) and then the saturation `|τ_d| ≤
    /// τ_max` (`limits.torque`, N·m), joint by joint. Returns the numbers of
    /// joints saturated and rate-limited.
    pub(super) fn limit(&self, tau: &mut SVector<f64, N>) -> (u32, u32) {
        let mut saturated = 0;
        let mut rate_limited = 0;
        for i in 0..N {
            if self.tau_prev_valid {
                let max_step = self.settings.torque_rate_limit[i] * self.dt;
                let dtau = tau[i] - self.tau_prev[i];
                if dtau.abs() > max_step {
                    tau[i] = self.tau_prev[i] + max_step.copysign(dtau);
                    rate_limited += 1;
                }
            }
            let lim = self.settings.torque_limit[i];
            if tau[i].abs() > lim {
                tau[i] = lim.copysign(tau[i]);
                saturated += 1;
            }
        }
        (saturated, rate_limited)
    }

    /// Writes the output `τ_d` (N·m) after the limits and remembers it for
    /// the next rate limit.
    pub(super) fn emit(&mut self, mut tau: SVector<f64, N>, out: &mut Output<N>) {
        let (saturated, rate_limited) = self.limit(&mut tau);
        out.tau_d = tau;
        self.diag.saturated_joints = saturated;
        self.diag.rate_limited_joints = rate_limited;
        self.tau_prev = tau;
        self.tau_prev_valid = true;
    }

    /// Falls back to gravity compensation `τ_d = g(q)` of the last finite
    /// measured `q` (zero torque before there is one, or if `g` is not
    /// finite), within the torque and torque-rate limits, flagged in the
    /// diagnostics.
    pub(super) fn fallback(&mut self, out: &mut Output<N>) {
        let g = if self.has_pose {
            *gravity(&self.model, &mut self.data, &self.q_last_finite)
        } else {
            SVector::zeros()
        };
        let tau = if g.iter().all(|x| x.is_finite()) {
            g
        } else {
            SVector::zeros()
        };
        self.emit(tau, out);
        self.diag.fallback = true;
        out.diagnostics = self.diag;
    }
}
