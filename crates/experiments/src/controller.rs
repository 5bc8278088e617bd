//! The impedance controller as a simulator plug-in, and a factory that
//! builds either it (`type = "impedance"`) or the simulator's gravity PD
//! (`type = "gravity_pd"`) from a scenario's `[controller]` table.
//!
//! The `[controller]` table of an impedance scenario is an
//! [`impedance_control::ControllerConfig`] plus `type = "impedance"`. Where
//! it gives no `[reduced_inertia]`, the robot's `B` and `K_T` are used
//! (flexible and reduced plants: `M̄ = M + (I + K_T)⁻¹ B`; rigid plant:
//! `M + B`), and `period` defaults to the scenario's controller period.
//!
//! Events (`[[events]]` with `t` and one or more of):
//! `projection = "n1" | "n2" | "n3" | "none"`,
//! `damping = "constant" | "factorization" | "double_diagonalization"`,
//! `law = "passive" | "inertia_shaping" | "basic"`,
//! `xi = [six values]`, `stiffness = { translational = [..], rotational = [..] }`.

use impedance_control::{
    config::ScalarOrVector, CartesianLaw, ControllerConfig, DampingDesign, ImpedanceController,
    Input, Output, Projection,
};
use impedance_sim::{
    BuildContext, CartesianController, ControllerFactory, ControllerInput, GravityPd,
    GravityPdEvent, GravityPdFactory, PlantMode,
};
use nalgebra::{Matrix6, SVector, Vector6};
use serde::Deserialize;

/// One online change of the impedance controller.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ImpedanceEvent {
    /// New projection.
    pub projection: Option<Projection>,
    /// New damping design.
    pub damping: Option<DampingDesign>,
    /// New law.
    pub law: Option<CartesianLaw>,
    /// New damping ratios.
    pub xi: Option<Vector6<f64>>,
    /// New stiffness.
    pub stiffness: Option<Matrix6<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EventStiffness {
    translational: [f64; 3],
    rotational: [f64; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EventSpec {
    projection: Option<Projection>,
    damping: Option<DampingDesign>,
    law: Option<CartesianLaw>,
    xi: Option<Vec<f64>>,
    stiffness: Option<EventStiffness>,
}

/// The impedance controller behind the simulator's interface.
pub struct ImpedancePlugin<const N: usize> {
    ctrl: ImpedanceController<N>,
    out: Output<N>,
    /// Errors of events that could not be applied (e.g. ξ out of range for
    /// a design), with the time they were handled.
    pub event_errors: Vec<String>,
}

impl<const N: usize> ImpedancePlugin<N> {
    /// The wrapped controller.
    pub fn controller(&self) -> &ImpedanceController<N> {
        &self.ctrl
    }
}

/// Names of the diagnostic channels of [`ImpedancePlugin`].
pub const IMPEDANCE_DIAGNOSTICS: [&str; 14] = [
    "projection[1=N1,2=N2,3=N3]",
    "design[0=const,1=fact,2=dd]",
    "law[0=passive,1=shaping,2=basic]",
    "sigma_min_J[-]",
    "cond_Lambda[-]",
    "storage[J]",
    "pos_error[m]",
    "rot_error[rad]",
    "null_error[rad]",
    "null_coord[rad]",
    "null_energy[J]",
    "null_damping_scale[-]",
    "saturated[joints]",
    "fallback[0/1]",
];

impl<const N: usize> CartesianController<N> for ImpedancePlugin<N> {
    type Event = ImpedanceEvent;

    fn update(&mut self, input: &ControllerInput<N>, tau_d: &mut SVector<f64, N>) {
        let inp = Input {
            q: input.q,
            qd: input.qd,
            x_d: input.x_d,
            v_d: input.v_d,
            a_d: input.a_d,
            f_ext: input.f_ext,
            f_cmd: Vector6::zeros(),
        };
        self.ctrl.update(&inp, &mut self.out);
        *tau_d = self.out.tau_d;
    }

    fn handle(&mut self, event: &ImpedanceEvent) {
        if let Some(p) = event.projection {
            self.ctrl.set_projection(p);
        }
        if let Some(d) = event.damping {
            if let Err(e) = self.ctrl.set_damping_design(d) {
                self.event_errors.push(e.to_string());
            }
        }
        if let Some(l) = event.law {
            if let Err(e) = self.ctrl.set_law(l) {
                self.event_errors.push(e.to_string());
            }
        }
        if let Some(xi) = &event.xi {
            if let Err(e) = self.ctrl.set_damping_ratios(xi) {
                self.event_errors.push(e.to_string());
            }
        }
        if let Some(k) = &event.stiffness {
            if let Err(e) = self.ctrl.set_stiffness(k) {
                self.event_errors.push(e.to_string());
            }
        }
    }

    fn diagnostic_names(&self) -> Vec<String> {
        IMPEDANCE_DIAGNOSTICS
            .iter()
            .map(|s| s.to_string())
            .collect()
    }

    fn diagnostics(&self, out: &mut [f64]) {
        let d = &self.out.diagnostics;
        let values = [
            match d.projection {
                Projection::None => 0.0,
                Projection::N1 => 1.0,
                Projection::N2 => 2.0,
                Projection::N3 => 3.0,
            },
            match d.design {
                DampingDesign::Constant => 0.0,
                DampingDesign::Factorization => 1.0,
                DampingDesign::DoubleDiagonalization => 2.0,
            },
            match d.law {
                CartesianLaw::Passive => 0.0,
                CartesianLaw::InertiaShaping => 1.0,
                CartesianLaw::Basic => 2.0,
            },
            d.sigma_min_j,
            d.cond_lambda,
            d.storage,
            d.position_error,
            d.orientation_error,
            d.nullspace_error,
            d.nullspace_coordinate,
            d.nullspace_energy,
            d.nullspace_damping_scale,
            f64::from(d.saturated_joints),
            if d.fallback { 1.0 } else { 0.0 },
        ];
        for (o, v) in out.iter_mut().zip(values) {
            *o = v;
        }
    }
}

/// Builds the impedance plug-in from a `[controller]` table.
pub struct ImpedanceFactory;

fn without_type(config: &toml::Value) -> toml::Value {
    let mut table = config.as_table().cloned().unwrap_or_default();
    table.remove("type");
    toml::Value::Table(table)
}

impl<const N: usize> ControllerFactory<N> for ImpedanceFactory {
    type Controller = ImpedancePlugin<N>;

    fn build(
        ctx: &BuildContext<'_, N>,
        config: &toml::Value,
    ) -> Result<ImpedancePlugin<N>, String> {
        let mut cfg = ControllerConfig::from_toml_value(&without_type(config), "[controller]")
            .map_err(|e| e.to_string())?;
        if cfg.period.is_none() {
            cfg.period = Some(ctx.dt);
        }
        let ri = &mut cfg.reduced_inertia;
        if ri.motor_inertia.is_none() && ri.torque_gain.is_none() {
            ri.motor_inertia = Some(ScalarOrVector::Vector(
                ctx.robot.b.iter().copied().collect(),
            ));
            ri.torque_gain = Some(match ctx.mode {
                PlantMode::Rigid => ScalarOrVector::Scalar(0.0),
                PlantMode::Flexible | PlantMode::Reduced => {
                    ScalarOrVector::Vector(ctx.robot.k_t.iter().copied().collect())
                }
            });
        }
        let ctrl =
            ImpedanceController::new(ctx.model, &cfg).map_err(|e| format!("[controller] {e}"))?;
        Ok(ImpedancePlugin {
            ctrl,
            out: Output::default(),
            event_errors: Vec::new(),
        })
    }

    fn parse_event(value: &toml::Value) -> Result<ImpedanceEvent, String> {
        let spec: EventSpec = value
            .clone()
            .try_into()
            .map_err(|e: toml::de::Error| format!("[[events]]: {e}"))?;
        let xi = match spec.xi {
            None => None,
            Some(v) if v.len() == 6 => Some(Vector6::from_column_slice(&v)),
            Some(v) => return Err(format!("[[events]] `xi`: {} values, 6 expected", v.len())),
        };
        let stiffness = spec.stiffness.map(|s| {
            Matrix6::from_diagonal(&Vector6::new(
                s.translational[0],
                s.translational[1],
                s.translational[2],
                s.rotational[0],
                s.rotational[1],
                s.rotational[2],
            ))
        });
        let ev = ImpedanceEvent {
            projection: spec.projection,
            damping: spec.damping,
            law: spec.law,
            xi,
            stiffness,
        };
        if ev == ImpedanceEvent::default() {
            return Err(
                "[[events]]: an event needs one of projection, damping, law, xi, stiffness".into(),
            );
        }
        Ok(ev)
    }
}

/// Either controller, chosen by the `type` key of `[controller]`.
pub enum AnyController<const N: usize> {
    /// `type = "impedance"`.
    Impedance(Box<ImpedancePlugin<N>>),
    /// `type = "gravity_pd"`.
    GravityPd(Box<GravityPd<N>>),
}

/// An event of [`AnyController`].
#[derive(Clone, Debug)]
pub enum AnyEvent {
    /// For the impedance controller.
    Impedance(Box<ImpedanceEvent>),
    /// For the gravity PD.
    GravityPd(GravityPdEvent),
}

impl<const N: usize> CartesianController<N> for AnyController<N> {
    type Event = AnyEvent;

    fn update(&mut self, input: &ControllerInput<N>, tau_d: &mut SVector<f64, N>) {
        match self {
            AnyController::Impedance(c) => c.update(input, tau_d),
            AnyController::GravityPd(c) => c.update(input, tau_d),
        }
    }

    fn handle(&mut self, event: &AnyEvent) {
        match (self, event) {
            (AnyController::Impedance(c), AnyEvent::Impedance(e)) => c.handle(e.as_ref()),
            (AnyController::GravityPd(c), AnyEvent::GravityPd(e)) => c.handle(e),
            _ => {}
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
pub struct AnyFactory;

fn controller_type(config: &toml::Value) -> Result<&str, String> {
    config
        .get("type")
        .and_then(|t| t.as_str())
        .ok_or_else(|| "[controller]: missing `type` (\"impedance\" or \"gravity_pd\")".to_string())
}

impl<const N: usize> ControllerFactory<N> for AnyFactory {
    type Controller = AnyController<N>;

    fn build(ctx: &BuildContext<'_, N>, config: &toml::Value) -> Result<AnyController<N>, String> {
        match controller_type(config)? {
            "impedance" => Ok(AnyController::Impedance(Box::new(
                <ImpedanceFactory as ControllerFactory<N>>::build(ctx, config)?,
            ))),
            "gravity_pd" => Ok(AnyController::GravityPd(Box::new(
                <GravityPdFactory as ControllerFactory<N>>::build(ctx, config)?,
            ))),
            other => Err(format!(
                "[controller] type = \"{other}\": expected \"impedance\" or \"gravity_pd\""
            )),
        }
    }

    fn parse_event(value: &toml::Value) -> Result<AnyEvent, String> {
        // The two controllers' events have different keys: an event is the
        // impedance controller's if it parses as one, else the PD's. An
        // event of the other controller is ignored by `handle`.
        match <ImpedanceFactory as ControllerFactory<N>>::parse_event(value) {
            Ok(e) => Ok(AnyEvent::Impedance(Box::new(e))),
            Err(ei) => <GravityPdFactory as ControllerFactory<N>>::parse_event(value)
                .map(AnyEvent::GravityPd)
                .map_err(|ep| format!("{ei} (nor a gravity_pd event: {ep})")),
        }
    }
}
