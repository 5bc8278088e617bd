//! Controllers from TOML: the `[controller]` table of a scenario (or any
//! TOML table with a `type` key) and its online changes (`[[events]]`).
//!
//! - `type = "impedance"`: the rest of the table is a
//!   [`ControllerConfig`]. `B` and `K_T` of `M̄`
//!   come from the robot file unless `[reduced_inertia]` gives them (each key
//!   overrides its own); with motors rigidly coupled to the links
//!   ([`BuildContext::torque_loop`] false) `K_T = 0`, i.e. `M + B`. `period`
//!   defaults to the caller's controller period. Events: any of
//!   `projection = "n1" | "n2" | "n3" | "none"`,
//!   `damping = "constant" | "factorization" | "double_diagonalization"`,
//!   `law = "passive" | "inertia_shaping" | "basic"`, `xi = [six values]`,
//!   `stiffness = { translational = [..], rotational = [..] }`, applied in
//!   that order.
//! - `type = "gravity_pd"`: [`GravityPd`]; keys (all optional) `k_trans`,
//!   `k_rot`, `d_trans`, `d_rot` (3 values each; defaults 1000 N/m,
//!   100 N·m/rad, 80 N·s/m, 5 N·m·s/rad), `d_joint` (a number or one per
//!   joint, default 0.5 N·m·s/rad), `gravity` (default true). Events:
//!   `type = "gains"` with any of the four gain keys, or `type = "gravity"`
//!   with `on = true|false`.
//!
//! Every error is a [`ConfigError`] naming the key.

use impedance_rbd::Model;
use nalgebra::{Matrix6, SVector, Vector3, Vector6};
use serde::Deserialize;

use crate::config::{CartesianLaw, ConfigError, ControllerConfig, Projection, ScalarOrVector};
use crate::controller::{Controller, Input, Output};
use crate::damping::DampingDesign;
use crate::impedance::{ImpedanceCommand, ImpedanceController};
use crate::pd::{GravityPd, PdCommand, PdGains};
use crate::robot::RobotParams;

/// What a factory may use to build a controller.
#[derive(Clone, Copy, Debug)]
pub struct BuildContext<'a, const N: usize> {
    /// Rigid-body model of the links (the controller makes its own `Data`).
    pub model: &'a Model<N>,
    /// Joint and drive parameters of the robot (`B`, `K_T`, …).
    pub robot: &'a RobotParams<N>,
    /// Whether the joint torque loop (3) sits between the motors and the
    /// links, so that the links feel `M̄ = M + (I + K_T)⁻¹ B` (4); `false`
    /// for motors rigidly coupled to the links (`M + B`).
    pub torque_loop: bool,
    /// Controller period, s (the default of the configuration's `period`).
    pub period: f64,
}

/// Builds a controller from a TOML table and parses its online changes.
pub trait ControllerFactory<const N: usize>: Sized {
    /// The controller it builds.
    type Controller: Controller<N>;

    /// Builds the controller. `config` is the whole table, including its
    /// `type` key.
    ///
    /// # Errors
    /// The first problem found, naming the key.
    fn build(
        ctx: &BuildContext<'_, N>,
        config: &toml::Value,
    ) -> Result<Self::Controller, ConfigError>;

    /// Parses one `[[events]]` table (without its `t` key) into the commands
    /// it stands for, in the order they are applied.
    ///
    /// # Errors
    /// The first problem found, naming the key.
    fn parse_event(
        value: &toml::Value,
    ) -> Result<Vec<<Self::Controller as Controller<N>>::Command>, ConfigError>;
}

fn toml_error(source_name: &str) -> impl Fn(toml::de::Error) -> ConfigError + '_ {
    move |e| ConfigError::Toml {
        source_name: source_name.to_string(),
        message: e.to_string().trim_end().to_string(),
    }
}

fn without_type(config: &toml::Value) -> toml::Value {
    let mut table = config.as_table().cloned().unwrap_or_default();
    table.remove("type");
    toml::Value::Table(table)
}

impl ControllerConfig {
    /// Takes `B` and `K_T` of `M̄` from the robot where `[reduced_inertia]`
    /// does not give them (each key overrides its own): `K_T` of the torque
    /// loop when `torque_loop`, else `K_T = 0` (motors rigidly coupled to
    /// the links: `M + B`).
    pub fn with_robot_defaults<const N: usize>(
        &mut self,
        robot: &RobotParams<N>,
        torque_loop: bool,
    ) {
        let ri = &mut self.reduced_inertia;
        if ri.motor_inertia.is_none() {
            ri.motor_inertia = Some(ScalarOrVector::Vector(robot.b.iter().copied().collect()));
        }
        if ri.torque_gain.is_none() {
            ri.torque_gain = Some(if torque_loop {
                ScalarOrVector::Vector(robot.k_t.iter().copied().collect())
            } else {
                ScalarOrVector::Scalar(0.0)
            });
        }
    }
}

/// Builds [`ImpedanceController`] from `type = "impedance"`.
#[derive(Clone, Copy, Debug, Default)]
pub struct ImpedanceFactory;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EventStiffness {
    translational: [f64; 3],
    rotational: [f64; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ImpedanceEventSpec {
    projection: Option<Projection>,
    damping: Option<DampingDesign>,
    law: Option<CartesianLaw>,
    xi: Option<Vec<f64>>,
    stiffness: Option<EventStiffness>,
}

impl<const N: usize> ControllerFactory<N> for ImpedanceFactory {
    type Controller = ImpedanceController<N>;

    fn build(
        ctx: &BuildContext<'_, N>,
        config: &toml::Value,
    ) -> Result<ImpedanceController<N>, ConfigError> {
        let mut cfg = ControllerConfig::from_toml_value(&without_type(config), "[controller]")?;
        cfg.with_robot_defaults(ctx.robot, ctx.torque_loop);
        if cfg.period.is_none() {
            cfg.period = Some(ctx.period);
        }
        ImpedanceController::new(ctx.model, &cfg)
    }

    fn parse_event(value: &toml::Value) -> Result<Vec<ImpedanceCommand>, ConfigError> {
        let spec: ImpedanceEventSpec =
            value.clone().try_into().map_err(toml_error("[[events]]"))?;
        let mut commands = Vec::new();
        if let Some(p) = spec.projection {
            commands.push(ImpedanceCommand::Projection(p));
        }
        if let Some(d) = spec.damping {
            commands.push(ImpedanceCommand::Damping(d));
        }
        if let Some(l) = spec.law {
            commands.push(ImpedanceCommand::Law(l));
        }
        if let Some(xi) = spec.xi {
            if xi.len() != 6 {
                return Err(ConfigError::Length {
                    key: "xi",
                    expected: 6,
                    found: xi.len(),
                });
            }
            commands.push(ImpedanceCommand::DampingRatios(Vector6::from_column_slice(
                &xi,
            )));
        }
        if let Some(s) = spec.stiffness {
            let (t, r) = (s.translational, s.rotational);
            commands.push(ImpedanceCommand::Stiffness(Box::new(
                Matrix6::from_diagonal(&Vector6::new(t[0], t[1], t[2], r[0], r[1], r[2])),
            )));
        }
        if commands.is_empty() {
            return Err(ConfigError::Invalid {
                key: "[[events]]",
                reason: "an event needs one of projection, damping, law, xi, stiffness".into(),
            });
        }
        Ok(commands)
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
    d_joint: Option<ScalarOrVector>,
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

fn gain3(key: &'static str, v: Option<[f64; 3]>) -> Result<Option<Vector3<f64>>, ConfigError> {
    match v {
        None => Ok(None),
        Some(a) => {
            if let Some(i) = a.iter().position(|x| !x.is_finite() || *x < 0.0) {
                return Err(ConfigError::Invalid {
                    key,
                    reason: format!("[{i}] = {}: must be finite and non-negative", a[i]),
                });
            }
            Ok(Some(Vector3::from(a)))
        }
    }
}

/// Builds [`GravityPd`] from `type = "gravity_pd"`.
#[derive(Clone, Copy, Debug, Default)]
pub struct GravityPdFactory;

impl<const N: usize> ControllerFactory<N> for GravityPdFactory {
    type Controller = GravityPd<N>;

    fn build(ctx: &BuildContext<'_, N>, config: &toml::Value) -> Result<GravityPd<N>, ConfigError> {
        let c: PdConfig = config
            .clone()
            .try_into()
            .map_err(toml_error("[controller]"))?;
        if c.kind != "gravity_pd" {
            return Err(ConfigError::Invalid {
                key: "type",
                reason: format!(
                    "\"{}\": this build knows the controller type \"gravity_pd\"",
                    c.kind
                ),
            });
        }
        let d_joint: SVector<f64, N> = match &c.d_joint {
            None => SVector::repeat(0.5),
            Some(v) => v.resolve::<N>("d_joint")?,
        };
        if d_joint.iter().any(|x| *x < 0.0) {
            return Err(ConfigError::Invalid {
                key: "d_joint",
                reason: "must be finite and non-negative".into(),
            });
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

    fn parse_event(value: &toml::Value) -> Result<Vec<PdCommand>, ConfigError> {
        let e: PdEventConfig = value.clone().try_into().map_err(toml_error("[[events]]"))?;
        let command = match e.kind.as_str() {
            "gains" => {
                if e.on.is_some() {
                    return Err(ConfigError::Invalid {
                        key: "on",
                        reason: "belongs to events of type \"gravity\"".into(),
                    });
                }
                PdCommand::Gains {
                    k_trans: gain3("k_trans", e.k_trans)?,
                    k_rot: gain3("k_rot", e.k_rot)?,
                    d_trans: gain3("d_trans", e.d_trans)?,
                    d_rot: gain3("d_rot", e.d_rot)?,
                }
            }
            "gravity" => PdCommand::Gravity(e.on.ok_or_else(|| ConfigError::Invalid {
                key: "on",
                reason: "events of type \"gravity\" need `on = true|false`".into(),
            })?),
            other => {
                return Err(ConfigError::Invalid {
                    key: "type",
                    reason: format!("\"{other}\": gravity_pd events are \"gains\" and \"gravity\""),
                })
            }
        };
        Ok(vec![command])
    }
}

/// Either controller, chosen by the `type` key of the table.
#[derive(Clone, Debug)]
pub enum AnyController<const N: usize> {
    /// `type = "impedance"`.
    Impedance(Box<ImpedanceController<N>>),
    /// `type = "gravity_pd"`.
    GravityPd(Box<GravityPd<N>>),
}

/// A command of [`AnyController`]; one for the other controller is refused
/// by [`Controller::apply`].
#[derive(Clone, Debug, PartialEq)]
pub enum AnyCommand {
    /// For the impedance controller.
    Impedance(ImpedanceCommand),
    /// For the gravity PD.
    GravityPd(PdCommand),
}

impl<const N: usize> AnyController<N> {
    /// The `type` name of the controller.
    pub fn type_name(&self) -> &'static str {
        match self {
            AnyController::Impedance(_) => "impedance",
            AnyController::GravityPd(_) => "gravity_pd",
        }
    }
}

impl<const N: usize> Controller<N> for AnyController<N> {
    type Command = AnyCommand;

    fn reset(&mut self, q: &SVector<f64, N>, qd: &SVector<f64, N>) {
        match self {
            AnyController::Impedance(c) => Controller::reset(c.as_mut(), q, qd),
            AnyController::GravityPd(c) => c.reset(q, qd),
        }
    }

    #[inline]
    fn update(&mut self, input: &Input<N>, output: &mut Output<N>) {
        match self {
            AnyController::Impedance(c) => c.update(input, output),
            AnyController::GravityPd(c) => c.update(input, output),
        }
    }

    fn apply(&mut self, command: &AnyCommand) -> Result<(), ConfigError> {
        match (self, command) {
            (AnyController::Impedance(c), AnyCommand::Impedance(e)) => c.apply(e),
            (AnyController::GravityPd(c), AnyCommand::GravityPd(e)) => c.apply(e),
            (c, AnyCommand::Impedance(_)) => Err(ConfigError::Invalid {
                key: "[[events]]",
                reason: format!(
                    "an event of the impedance controller (projection, damping, law, xi, stiffness), but the controller is {}",
                    c.type_name()
                ),
            }),
            (c, AnyCommand::GravityPd(_)) => Err(ConfigError::Invalid {
                key: "type",
                reason: format!(
                    "an event of the gravity_pd controller (type = \"gains\" or \"gravity\"), but the controller is {}",
                    c.type_name()
                ),
            }),
        }
    }

    fn diagnostic_names(&self) -> Vec<String> {
        match self {
            AnyController::Impedance(c) => c.diagnostic_names(),
            AnyController::GravityPd(c) => c.diagnostic_names(),
        }
    }

    fn diagnostics(&self, out: &mut [f64]) {
        match self {
            AnyController::Impedance(c) => c.diagnostics(out),
            AnyController::GravityPd(c) => c.diagnostics(out),
        }
    }
}

/// Builds an [`AnyController`] by `type`.
#[derive(Clone, Copy, Debug, Default)]
pub struct AnyFactory;

impl<const N: usize> ControllerFactory<N> for AnyFactory {
    type Controller = AnyController<N>;

    fn build(
        ctx: &BuildContext<'_, N>,
        config: &toml::Value,
    ) -> Result<AnyController<N>, ConfigError> {
        match config.get("type").and_then(|t| t.as_str()) {
            Some("impedance") => Ok(AnyController::Impedance(Box::new(
                <ImpedanceFactory as ControllerFactory<N>>::build(ctx, config)?,
            ))),
            Some("gravity_pd") => Ok(AnyController::GravityPd(Box::new(
                <GravityPdFactory as ControllerFactory<N>>::build(ctx, config)?,
            ))),
            Some(other) => Err(ConfigError::Invalid {
                key: "type",
                reason: format!("\"{other}\": expected \"impedance\" or \"gravity_pd\""),
            }),
            None => Err(ConfigError::Invalid {
                key: "type",
                reason: "missing: \"impedance\" or \"gravity_pd\"".into(),
            }),
        }
    }

    fn parse_event(value: &toml::Value) -> Result<Vec<AnyCommand>, ConfigError> {
        // The two controllers' events have different keys: an event is the
        // impedance controller's if it parses as one, else the PD's.
        match <ImpedanceFactory as ControllerFactory<N>>::parse_event(value) {
            Ok(c) => Ok(c.into_iter().map(AnyCommand::Impedance).collect()),
            Err(ei) => <GravityPdFactory as ControllerFactory<N>>::parse_event(value)
                .map(|c| c.into_iter().map(AnyCommand::GravityPd).collect())
                .map_err(|ep| ConfigError::Invalid {
                    key: "[[events]]",
                    reason: format!("{ei} (nor a gravity_pd event: {ep})"),
                }),
        }
    }
}
