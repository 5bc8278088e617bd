//! The typed controller (`AnyController<7>` from the factory, driven through
//! the `Controller` trait) on a recorded input sequence: prints `τ_d` of
//! every cycle with `{:?}` (the shortest text that reads back to the same
//! `f64`), one cycle per line. The Python package's tests compare its
//! `Controller.update` with these lines bit for bit.
//!
//! ```sh
//! cargo run -p impedance-control --example controller_trace -- crates/python/tests/data/controller_trace.toml
//! ```
//!
//! The input file (TOML, whose numbers read back exactly): `robot` (a robot
//! file, relative to the input file's folder), `config` (the controller's
//! TOML table as text), `q0` (rad), `[setpoint]` (`position`, m;
//! `rotation`, 3×3 row-major), and `[[cycles]]`, each with `t` (s), `q`
//! (rad), `qd` (rad/s), an optional `wrench` (`[N; N·m]`) and an optional
//! `[cycles.event]`: `stiffness` (the diagonal of `K_d`), `xi`, `design`,
//! `projection` or `[cycles.event.setpoint]`, applied before that cycle's
//! update.

use std::path::Path;

use impedance_control::robot::load_robot;
use impedance_control::{
    AnyCommand, AnyFactory, BuildContext, Controller, ControllerFactory, DampingDesign,
    ImpedanceCommand, Input, Output, Projection,
};
use impedance_rbd::Placement;
use nalgebra::{Matrix3, Matrix6, SVector, Vector3, Vector6};
use toml::Value;

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .map(|a| a.iter().filter_map(Value::as_float).collect())
        .unwrap_or_default()
}

fn placement(v: &Value) -> Placement {
    let p = numbers(&v["position"]);
    let r = numbers(&v["rotation"]);
    Placement::new(Matrix3::from_row_slice(&r), Vector3::from_column_slice(&p))
}

fn command(event: &Value) -> Option<ImpedanceCommand> {
    if let Some(k) = event.get("stiffness") {
        let k = Vector6::from_column_slice(&numbers(k));
        return Some(ImpedanceCommand::Stiffness(Box::new(
            Matrix6::from_diagonal(&k),
        )));
    }
    if let Some(xi) = event.get("xi") {
        return Some(ImpedanceCommand::DampingRatios(Vector6::from_column_slice(
            &numbers(xi),
        )));
    }
    if let Some(d) = event.get("design") {
        let d: DampingDesign = toml::Value::String(d.as_str()?.into()).try_into().ok()?;
        return Some(ImpedanceCommand::Damping(d));
    }
    if let Some(p) = event.get("projection") {
        let p: Projection = toml::Value::String(p.as_str()?.into()).try_into().ok()?;
        return Some(ImpedanceCommand::Projection(p));
    }
    None
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let file = std::env::args()
        .nth(1)
        .ok_or("usage: controller_trace INPUT.toml")?;
    let input: Value = Value::Table(std::fs::read_to_string(&file)?.parse()?);
    let dir = Path::new(&file).parent().unwrap_or(Path::new("."));
    let robot = load_robot::<7>(&dir.join(input["robot"].as_str().ok_or("robot")?))?;
    let mut config: toml::Table = input["config"].as_str().ok_or("config")?.parse()?;
    config.insert("type".into(), "impedance".into());
    let ctx = BuildContext {
        model: &robot.model,
        robot: &robot.params,
        torque_loop: true,
        period: 1e-3,
    };
    let mut controller =
        <AnyFactory as ControllerFactory<7>>::build(&ctx, &toml::Value::Table(config))?;
    let q0 = SVector::<f64, 7>::from_column_slice(&numbers(&input["q0"]));
    let mut inp = Input::hold(q0, SVector::zeros(), placement(&input["setpoint"]));
    controller.reset(&q0, &SVector::zeros());
    let mut out = Output::default();
    let mut last: Option<f64> = None;
    for cycle in input["cycles"].as_array().ok_or("cycles")? {
        if let Some(event) = cycle.get("event") {
            if let Some(sp) = event.get("setpoint") {
                inp.x_d = placement(sp);
            } else {
                let c = command(event).ok_or("unknown event")?;
                controller.apply(&AnyCommand::Impedance(c))?;
            }
        }
        let t = cycle["t"].as_float().ok_or("t")?;
        inp.t = t;
        inp.dt = match last {
            Some(l) if t > l => t - l,
            _ => -1.0,
        };
        last = Some(t);
        inp.q = SVector::from_column_slice(&numbers(&cycle["q"]));
        inp.qd = SVector::from_column_slice(&numbers(&cycle["qd"]));
        inp.f_ext = cycle
            .get("wrench")
            .map(|w| Vector6::from_column_slice(&numbers(w)));
        controller.update(&inp, &mut out);
        println!("{:?}", out.tau_d.as_slice());
    }
    Ok(())
}
