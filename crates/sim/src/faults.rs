//! Injected faults and their bookkeeping.
//!
//! - `torque_dropout`: the torque sensors of the chosen joints read the last
//!   value before the window (`mode = "freeze"`) or zero (`"zero"`) over
//!   `[start, end)`, and their rate reads zero.
//! - `torque_spike`: `magnitude` (N·m) is added to the torque reading of the
//!   chosen joints for `samples` torque samples from `start` on.
//! - `stuck_position`: the position reading of the chosen joints keeps the
//!   value it had at `start`, and the velocity reading is zero, over
//!   `[start, end)`.
//! - `lost_cycle`: the Cartesian controller is not called over `[start, end)`
//!   (or for `cycles` cycles from `start`, default one); the previous `τ_d`
//!   is held.
//! - `torque_limit`: `τ_max` of the chosen joints is multiplied by `scale`
//!   over `[start, end)`, so the saturation of `τ_m` binds.
//!
//! Saturation of `τ_m` at `±τ_max` is always counted (per joint: torque
//! ticks saturated, first and last time), whether or not a fault caused it.

use serde::Serialize;

use crate::scenario::{DropoutMode, FaultKindSpec, FaultSpec};

/// One fault of the scenario, with what it did.
#[derive(Clone, Debug, PartialEq)]
pub struct Fault {
    /// Which fault.
    pub kind: FaultKindSpec,
    /// Joint mask (bit `i` = joint `i`, 0-based).
    pub joints: u64,
    /// Start, s.
    pub start: f64,
    /// End, s (`inf`: never).
    pub end: f64,
    /// Dropout reading.
    pub mode: DropoutMode,
    /// Spike height, N·m.
    pub magnitude: f64,
    /// Spike samples or lost cycles (when no end is given).
    pub count_limit: u64,
    /// Torque-limit factor.
    pub scale: f64,
    /// Samples or cycles affected so far.
    pub count: u64,
    /// First time it acted, s.
    pub first: Option<f64>,
    /// Last time it acted, s.
    pub last: Option<f64>,
}

impl Fault {
    /// From the scenario entry, for `n` joints.
    pub fn from_spec(s: &FaultSpec, n: usize) -> Self {
        let all = if n >= 64 { u64::MAX } else { (1u64 << n) - 1 };
        let joints = match &s.joints {
            None => all,
            Some(js) => js.iter().fold(0, |m, j| m | (1u64 << (j - 1))),
        };
        let count_limit = match s.kind {
            FaultKindSpec::TorqueSpike => s.samples.unwrap_or(1),
            FaultKindSpec::LostCycle if s.end.is_none() => s.cycles.unwrap_or(1),
            _ => u64::MAX,
        };
        let end = match s.kind {
            FaultKindSpec::TorqueSpike => f64::INFINITY,
            FaultKindSpec::LostCycle if s.end.is_none() => f64::INFINITY,
            _ => s.end.unwrap_or(f64::INFINITY),
        };
        Self {
            kind: s.kind,
            joints,
            start: s.start,
            end,
            mode: s.mode.unwrap_or(DropoutMode::Freeze),
            magnitude: s.magnitude.unwrap_or(0.0),
            count_limit,
            scale: s.scale.unwrap_or(1.0),
            count: 0,
            first: None,
            last: None,
        }
    }

    /// Whether it acts at `t` (before counting this sample).
    #[inline]
    pub fn active(&self, t: f64) -> bool {
        t >= self.start && t < self.end && self.count < self.count_limit
    }

    /// Records that it acted at `t`.
    #[inline]
    pub fn hit(&mut self, t: f64) {
        self.count += 1;
        if self.first.is_none() {
            self.first = Some(t);
        }
        self.last = Some(t);
    }

    /// Whether joint `i` is affected.
    #[inline]
    pub fn has_joint(&self, i: usize) -> bool {
        self.joints & (1u64 << i) != 0
    }

    /// Report for the summary.
    pub fn report(&self, n: usize) -> FaultReport {
        FaultReport {
            kind: match self.kind {
                FaultKindSpec::TorqueDropout => "torque_dropout",
                FaultKindSpec::TorqueSpike => "torque_spike",
                FaultKindSpec::StuckPosition => "stuck_position",
                FaultKindSpec::LostCycle => "lost_cycle",
                FaultKindSpec::TorqueLimit => "torque_limit",
            }
            .to_string(),
            joints: (0..n)
                .filter(|&i| self.has_joint(i))
                .map(|i| i + 1)
                .collect(),
            start: self.start,
            end: self.end.is_finite().then_some(self.end),
            count: self.count,
            first: self.first,
            last: self.last,
        }
    }
}

/// What one fault did, for `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FaultReport {
    /// Fault type.
    pub kind: String,
    /// Affected joints, 1-based.
    pub joints: Vec<usize>,
    /// Window start, s.
    pub start: f64,
    /// Window end, s.
    pub end: Option<f64>,
    /// Samples (sensor faults, torque ticks for `torque_limit`) or cycles
    /// (`lost_cycle`) affected.
    pub count: u64,
    /// First time it acted, s.
    pub first: Option<f64>,
    /// Last time it acted, s.
    pub last: Option<f64>,
}

/// Saturation of `τ_m` on one joint, for `summary.json`.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct SaturationReport {
    /// Joint, 1-based.
    pub joint: usize,
    /// Torque ticks at which `τ_m` was clamped.
    pub count: u64,
    /// First time, s.
    pub first: Option<f64>,
    /// Last time, s.
    pub last: Option<f64>,
}
