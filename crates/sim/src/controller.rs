//! The plug-in boundary between the simulator and a Cartesian controller,
//! and a gravity-compensated Cartesian PD controller ([`GravityPd`]) to test
//! the simulator with.
//!
//! The simulator calls [`CartesianController::update`] at the Cartesian
//! rate with the measured signals; the desired joint torque `τ_d` it writes
//! goes through the joint torque loop (3) inside the simulator (flexible
//! mode) or straight to the motors (rigid and reduced mode). The scenario's
//! `[controller]` table and its controller `[[events]]` are opaque to the
//! simulator: a [`ControllerFactory`] builds the controller from the first
//! and parses the second.

use impedance_rbd::{all_terms, Data, Model, Placement};
use nalgebra::{SVector, Vector3, Vector6};
use serde::Deserialize;

use crate::plant::PlantMode;
use crate::robot::RobotParams;
use crate::trajectory::pose_error;

/// What the controller reads at one Cartesian cycle. All signals are as
/// measured (noise, one-sample delays and sensor faults applied), each held
/// since its last sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerInput<const N: usize> {
    /// Time of this cycle, s.
    pub t: f64,
    /// Controller period, s.
    pub dt: f64,
    /// Cycle index (0 at `t = 0`).
    pub cycle: u64,
    /// Link positions `q`, rad.
    pub q: SVector<f64, N>,
    /// Link velocities `q̇`, rad/s.
    pub qd: SVector<f64, N>,
    /// Joint torques `τ = K (θ − q)` from the torque sensors, N·m.
    pub tau: SVector<f64, N>,
    /// External wrench on the end effector from the force/torque sensor
    /// (held over its period), `[force; moment]`, world axes at the ee origin.
    pub f_ext: Vector6<f64>,
    /// Setpoint pose `x_d(t)`.
    pub x_d: Placement,
    /// Setpoint twist `[ṗ_d; ω_d]`, world axes.
    pub v_d: Vector6<f64>,
    /// Setpoint acceleration `[p̈_d; ω̇_d]`, world axes.
    pub a_d: Vector6<f64>,
}

impl<const N: usize> ControllerInput<N> {
    /// All-zero input at the identity setpoint.
    pub fn zero() -> Self {
        Self {
            t: 0.0,
            dt: 0.0,
            cycle: 0,
            q: SVector::zeros(),
            qd: SVector::zeros(),
            tau: SVector::zeros(),
            f_ext: Vector6::zeros(),
            x_d: Placement::identity(),
            v_d: Vector6::zeros(),
            a_d: Vector6::zeros(),
        }
    }
}

/// The plant state at `t = 0` and the initial end-effector pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InitialState<const N: usize> {
    /// Link positions, rad.
    pub q: SVector<f64, N>,
    /// Link velocities, rad/s.
    pub qd: SVector<f64, N>,
    /// Motor positions, rad.
    pub theta: SVector<f64, N>,
    /// Motor velocities, rad/s.
    pub theta_dot: SVector<f64, N>,
    /// End-effector pose at `q`.
    pub x0: Placement,
}

/// What a factory may use to build a controller.
#[derive(Clone, Copy, Debug)]
pub struct BuildContext<'a, const N: usize> {
    /// Rigid-body model of the links (the controller makes its own `Data`).
    pub model: &'a Model<N>,
    /// Joint parameters of the plant (`B`, `K`, `K_T`, …).
    pub robot: &'a RobotParams<N>,
    /// The plant's equations: with `Flexible` and `Reduced` the link side
    /// behaves like `M̄ = M + (I + K_T)⁻¹ B` (4); with `Rigid` like `M + B`.
    pub mode: PlantMode,
    /// Controller period, s.
    pub dt: f64,
    /// Initial state.
    pub initial: &'a InitialState<N>,
}

/// A Cartesian controller as the simulator drives it.
pub trait CartesianController<const N: usize> {
    /// An online change (gains, projection, damping design …).
    type Event;

    /// One control cycle: compute the desired joint torque `tau_d` (N·m)
    /// from `input`. Must not allocate, block, do I/O or panic; on
    /// non-finite input it should write a safe fallback.
    fn update(&mut self, input: &ControllerInput<N>, tau_d: &mut SVector<f64, N>);

    /// Applies an event, between two cycles.
    fn handle(&mut self, event: &Self::Event);

    /// Names (with units in brackets) of the diagnostic channels, logged as
    /// CSV columns.
    fn diagnostic_names(&self) -> Vec<String>;

    /// The diagnostics of the last cycle, `out.len() == diagnostic_names().len()`.
    fn diagnostics(&self, out: &mut [f64]);
}

/// Builds a controller from the scenario's `[controller]` table and parses
/// its `[[events]]`.
pub trait ControllerFactory<const N: usize>: Sized {
    /// The controller it builds.
    type Controller: CartesianController<N>;

    /// Builds the controller. `config` is the whole `[controller]` table,
    /// including its `type` key.
    ///
    /// # Errors
    /// A message naming the offending key.
    fn build(ctx: &BuildContext<'_, N>, config: &toml::Value) -> Result<Self::Controller, String>;

    /// Parses one `[[events]]` table (without its `t` key).
    ///
    /// # Errors
    /// A message naming the offending key.
    fn parse_event(
        value: &toml::Value,
    ) -> Result<<Self::Controller as CartesianController<N>>::Event, String>;
}

/// Gains of [`GravityPd`], diagonal in world axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PdGains<const N: usize> {
    /// Translational stiffness, N/m.
    pub k_trans: Vector3<f64>,
    /// Rotational stiffness, N·m/rad.
    pub k_rot: Vector3<f64>,
    /// Translational damping, N·s/m.
    pub d_trans: Vector3<f64>,
    /// Rotational damping, N·m·s/rad.
    pub d_rot: Vector3<f64>,
    /// Joint damping, N·m·s/rad.
    pub d_joint: SVector<f64, N>,
    /// Whether `g(q)` is compensated.
    pub gravity: bool,
}

/// A gravity-compensated Cartesian PD controller with joint damping:
///
/// `τ_d = Jᵀ (−K e_x − D (J q̇ − ẋ_d)) + g(q) − D_q q̇`,
///
/// `e_x = [p − p_d; log(R R_dᵀ)]`, `K = diag(k_trans, k_rot)`,
/// `D = diag(d_trans, d_rot)`, all in world axes. It uses the measured `q`,
/// `q̇` and nothing else, and stands in for the impedance controllers in the
/// simulator's tests.
#[derive(Clone, Debug)]
pub struct GravityPd<const N: usize> {
    model: Model<N>,
    data: Data<N>,
    /// Gains in force.
    pub gains: PdGains<N>,
    e_x: Vector6<f64>,
    fallbacks: u64,
}

impl<const N: usize> GravityPd<N> {
    /// A controller for `model` with `gains`.
    pub fn new(model: &Model<N>, gains: PdGains<N>) -> Self {
        Self {
            model: model.clone(),
            data: model.make_data(),
            gains,
            e_x: Vector6::zeros(),
            fallbacks: 0,
        }
    }

    /// Cycles whose output was replaced by zero torque because an input or
    /// the result was not finite.
    pub fn fallbacks(&self) -> u64 {
        self.fallbacks
    }
}

/// Events of [`GravityPd`].
#[derive(Clone, Debug, PartialEq)]
pub enum GravityPdEvent {
    /// Replace some gains; `None` keeps the present value.
    Gains {
        /// New translational stiffness, N/m.
        k_trans: Option<Vector3<f64>>,
        /// New rotational stiffness, N·m/rad.
        k_rot: Option<Vector3<f64>>,
        /// New translational damping, N·s/m.
        d_trans: Option<Vector3<f64>>,
        /// New rotational damping, N·m·s/rad.
        d_rot: Option<Vector3<f64>>,
    },
    /// Switch gravity compensation on or off.
    Gravity(bool),
}

impl<const N: usize> CartesianController<N> for GravityPd<N> {
    type Event = GravityPdEvent;

    fn update(&mut self, input: &ControllerInput<N>, tau_d: &mut SVector<f64, N>) {
        let q = input.q;
        let qd = input.qd;
        if !(q.sum() + qd.sum()).is_finite() {
            self.fallbacks += 1;
            tau_d.fill(0.0);
            return;
        }
        all_terms(&self.model, &mut self.data, &q, &qd);
        let g = &self.gains;
        let e = pose_error(&self.data.o_m_ee, &input.x_d);
        let edot = self.data.j * qd - input.v_d;
        let k = Vector6::new(
            g.k_trans.x,
            g.k_trans.y,
            g.k_trans.z,
            g.k_rot.x,
            g.k_rot.y,
            g.k_rot.z,
        );
        let d = Vector6::new(
            g.d_trans.x,
            g.d_trans.y,
            g.d_trans.z,
            g.d_rot.x,
            g.d_rot.y,
            g.d_rot.z,
        );
        let f = -k.component_mul(&e) - d.component_mul(&edot);
        let mut out = self.data.j.transpose() * f - g.d_joint.component_mul(&qd);
        if g.gravity {
            out += self.data.g;
        }
        self.e_x = e;
        if out.sum().is_finite() {
            *tau_d = out;
        } else {
            self.fallbacks += 1;
            tau_d.fill(0.0);
        }
    }

    fn handle(&mut self, event: &GravityPdEvent) {
        match event {
            GravityPdEvent::Gains {
                k_trans,
                k_rot,
                d_trans,
                d_rot,
            } => {
                let g = &mut self.gains;
                for (dst, src) in [
                    (&mut g.k_trans, k_trans),
                    (&mut g.k_rot, k_rot),
                    (&mut g.d_trans, d_trans),
                    (&mut g.d_rot, d_rot),
                ] {
                    if let Some(v) = src {
                        *dst = *v;
                    }
                }
            }
            GravityPdEvent::Gravity(on) => self.gains.gravity = *on,
        }
    }

    fn diagnostic_names(&self) -> Vec<String> {
        vec![
            "pd_e_pos_norm[m]".into(),
            "pd_e_rot_norm[rad]".into(),
            "pd_fallbacks[-]".into(),
        ]
    }

    fn diagnostics(&self, out: &mut [f64]) {
        let v = [
            self.e_x.fixed_rows::<3>(0).norm(),
            self.e_x.fixed_rows::<3>(3).norm(),
            self.fallbacks as f64,
        ];
        for (o, x) in out.iter_mut().zip(v) {
            *o = x;
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PdConfig {
    #[serde(rename = "type")]
    kind: String,
    k_trans: Option<[f64; 3]>,
    k_rot: Option<[f64; 3]>,
    d_trans: Option<[f64; 3]>,
    d_rot: Option<[f64; 3]>,
    d_joint: Option<toml::Value>,
    gravity: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PdEventConfig {
    #[serde(rename = "type")]
    kind: String,
    k_trans: Option<[f64; 3]>,
    k_rot: Option<[f64; 3]>,
    d_trans: Option<[f64; 3]>,
    d_rot: Option<[f64; 3]>,
    on: Option<bool>,
}

fn gain3(key: &str, v: Option<[f64; 3]>) -> Result<Option<Vector3<f64>>, String> {
    match v {
        None => Ok(None),
        Some(a) => {
            if let Some(i) = a.iter().position(|x| !x.is_finite() || *x < 0.0) {
                return Err(format!(
                    "`{key}[{i}]` = {}: must be finite and non-negative",
                    a[i]
                ));
            }
            Ok(Some(Vector3::from(a)))
        }
    }
}

/// Builds [`GravityPd`] from `[controller] type = "gravity_pd"`.
///
/// Keys (all optional): `k_trans`, `k_rot`, `d_trans`, `d_rot` (3 values
/// each; defaults 1000 N/m, 100 N·m/rad, 80 N·s/m, 5 N·m·s/rad),
/// `d_joint` (a number or one per joint, default 0.5 N·m·s/rad),
/// `gravity` (default true). Events: `type = "gains"` with any of the four
/// gain keys, or `type = "gravity"` with `on = true|false`.
#[derive(Clone, Copy, Debug, Default)]
pub struct GravityPdFactory;

impl<const N: usize> ControllerFactory<N> for GravityPdFactory {
    type Controller = GravityPd<N>;

    fn build(ctx: &BuildContext<'_, N>, config: &toml::Value) -> Result<GravityPd<N>, String> {
        let c: PdConfig = config.clone().try_into().map_err(|e| e.to_string())?;
        if c.kind != "gravity_pd" {
            return Err(format!(
                "`type` = \"{}\": this build knows the controller type \"gravity_pd\"",
                c.kind
            ));
        }
        let d_joint: SVector<f64, N> = match &c.d_joint {
            None => SVector::repeat(0.5),
            Some(toml::Value::Float(x)) => SVector::repeat(*x),
            Some(toml::Value::Integer(x)) => SVector::repeat(*x as f64),
            Some(toml::Value::Array(a)) => {
                if a.len() != N {
                    return Err(format!(
                        "`d_joint`: expected {N} values (one per joint), found {}",
                        a.len()
                    ));
                }
                let mut v = SVector::zeros();
                for (i, x) in a.iter().enumerate() {
                    v[i] = x
                        .as_float()
                        .or_else(|| x.as_integer().map(|k| k as f64))
                        .ok_or_else(|| format!("`d_joint[{i}]`: not a number"))?;
                }
                v
            }
            Some(_) => return Err("`d_joint`: expected a number or a list".into()),
        };
        if d_joint.iter().any(|x| !x.is_finite() || *x < 0.0) {
            return Err("`d_joint`: must be finite and non-negative".into());
        }
        let gains = PdGains {
            k_trans: gain3("k_trans", c.k_trans)?.unwrap_or(Vector3::repeat(1000.0)),
            k_rot: gain3("k_rot", c.k_rot)?.unwrap_or(Vector3::repeat(100.0)),
            d_trans: gain3("d_trans", c.d_trans)?.unwrap_or(Vector3::repeat(80.0)),
            d_rot: gain3("d_rot", c.d_rot)?.unwrap_or(Vector3::repeat(5.0)),
            d_joint,
            gravity: c.gravity.unwrap_or(true),
        };
        Ok(GravityPd::new(ctx.model, gains))
    }

    fn parse_event(value: &toml::Value) -> Result<GravityPdEvent, String> {
        let e: PdEventConfig = value.clone().try_into().map_err(|e| e.to_string())?;
        match e.kind.as_str() {
            "gains" => {
                if e.on.is_some() {
                    return Err("`on` belongs to events of type \"gravity\"".into());
                }
                Ok(GravityPdEvent::Gains {
                    k_trans: gain3("k_trans", e.k_trans)?,
                    k_rot: gain3("k_rot", e.k_rot)?,
                    d_trans: gain3("d_trans", e.d_trans)?,
                    d_rot: gain3("d_rot", e.d_rot)?,
                })
            }
            "gravity" => Ok(GravityPdEvent::Gravity(
                e.on.ok_or("events of type \"gravity\" need `on = true|false`")?,
            )),
            other => Err(format!(
                "`type` = \"{other}\": gravity_pd events are \"gains\" and \"gravity\""
            )),
        }
    }
}
