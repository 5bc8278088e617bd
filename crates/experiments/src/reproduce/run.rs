//! Running: the simulations of the reproduction, from the paper's scenario
//! files to logs.

use std::time::Instant;

use impedance_control::{ControllerConfig, FrictionCompensation, Projection};
use impedance_sim::{AnyController, AnyFactory, Log, Run, Scenario, ScenarioSpec};
use rayon::prelude::*;

use super::{sim_error, Options, ReproduceError, EXPERIMENTS};

/// How the motor friction is treated in a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Variant {
    /// The robot file's friction, compensated by the torque loop's friction
    /// observer: the paper's robot, the primary result.
    Observer,
    /// The friction, compensated by the model-based feed-forward.
    Feedforward,
    /// The friction, not compensated.
    Uncompensated,
    /// No motor friction.
    Frictionless,
}

impl Variant {
    /// The variants run for every experiment, primary first.
    pub(super) const ALL: [Variant; 3] = [
        Variant::Observer,
        Variant::Uncompensated,
        Variant::Frictionless,
    ];

    /// The suffix of the run's name (the primary run has none).
    pub(super) fn suffix(self) -> &'static str {
        match self {
            Variant::Observer => "",
            Variant::Feedforward => "-feedforward",
            Variant::Uncompensated => "-uncompensated",
            Variant::Frictionless => "-nofriction",
        }
    }

    /// Key in `metrics.json`.
    pub(super) fn key(self) -> &'static str {
        match self {
            Variant::Observer => "observer",
            Variant::Feedforward => "feedforward",
            Variant::Uncompensated => "uncompensated",
            Variant::Frictionless => "nofriction",
        }
    }

    /// How the figures and the report name it.
    pub(super) fn label(self) -> &'static str {
        match self {
            Variant::Observer => "friction compensated by the observer",
            Variant::Feedforward => "friction compensated by the feed-forward",
            Variant::Uncompensated => "friction not compensated",
            Variant::Frictionless => "no friction",
        }
    }

    /// Whether the motor friction is simulated.
    pub(super) fn friction(self) -> bool {
        self != Variant::Frictionless
    }

    /// The torque loop's friction compensation.
    pub(super) fn compensation(self) -> FrictionCompensation {
        match self {
            Variant::Observer => FrictionCompensation::Observer,
            Variant::Feedforward => FrictionCompensation::Feedforward,
            Variant::Uncompensated | Variant::Frictionless => FrictionCompensation::None,
        }
    }
}

/// One simulation of the reproduction.
#[derive(Clone, Debug)]
pub(super) struct RunSpec {
    /// Output name (CSV, figure).
    pub(super) name: String,
    /// The experiment (scenario stem) it belongs to.
    pub(super) experiment: String,
    pub(super) scenario: Scenario,
    /// Friction and its compensation.
    pub(super) variant: Variant,
    /// For a single-projection null-space run.
    pub(super) single: Option<Projection>,
}

/// The result of one run.
pub(super) struct RunResult {
    pub(super) spec: RunSpec,
    pub(super) log: Log,
    /// Wall time of the simulation, s.
    pub(super) wall_s: f64,
    /// Events the controller could not apply.
    pub(super) event_errors: Vec<String>,
}

/// The scenario file `<stem>.toml` of the paper's experiments.
pub(super) fn load(opts: &Options, stem: &str) -> Result<Scenario, ReproduceError> {
    let path = opts.scenarios.join(format!("{stem}.toml"));
    Scenario::load(&path).map_err(|e| sim_error(stem, e))
}

/// `base` renamed to `name`, with the friction and compensation of
/// `variant`, and edited by `edit`.
pub(super) fn variant(
    base: &Scenario,
    name: &str,
    variant: Variant,
    edit: impl FnOnce(&mut ScenarioSpec),
) -> Result<Scenario, ReproduceError> {
    let mut spec = base.spec.clone();
    spec.name = Some(name.to_string());
    if !variant.friction() {
        spec.plant.friction_scale = 0.0;
    }
    spec.plant.friction_compensation = Some(variant.compensation());
    edit(&mut spec);
    Scenario::from_spec(spec, &base.file).map_err(|e| sim_error(name, e))
}

/// The controller configuration of a scenario's `[controller]` table.
pub(super) fn controller_config(sc: &Scenario) -> Result<ControllerConfig, String> {
    let mut table = sc.spec.controller.clone();
    table.remove("type");
    ControllerConfig::from_toml_value(&toml::Value::Table(table), "[controller]")
        .map_err(|e| e.to_string())
}

/// The experiments asked for: all of [`EXPERIMENTS`] when none is named.
fn experiment_names(opts: &Options) -> Result<Vec<String>, ReproduceError> {
    if opts.names.is_empty() {
        return Ok(EXPERIMENTS.iter().map(|s| s.to_string()).collect());
    }
    for n in &opts.names {
        if !EXPERIMENTS.contains(&n.as_str()) {
            return Err(ReproduceError::Unknown(n.clone(), EXPERIMENTS.join(", ")));
        }
    }
    Ok(opts.names.clone())
}

/// Every run of the reproduction: each experiment with the friction
/// compensated by the observer (primary), uncompensated and without
/// friction, the damping experiments also with the feed-forward, and for
/// the null space each projection alone.
pub(super) fn run_specs(opts: &Options) -> Result<Vec<RunSpec>, ReproduceError> {
    let mut specs = Vec::new();
    for stem in &experiment_names(opts)? {
        let base = load(opts, stem)?;
        let null = stem == "nullspace";
        let mut variants = Variant::ALL.to_vec();
        if !null {
            variants.insert(1, Variant::Feedforward);
        }
        for v in variants {
            let name = format!("{stem}{}", v.suffix());
            specs.push(RunSpec {
                name: name.clone(),
                experiment: stem.clone(),
                scenario: variant(&base, &name, v, |_| {})?,
                variant: v,
                single: None,
            });
            if null {
                specs.extend(single_projection_specs(&base, stem, v)?);
            }
        }
    }
    Ok(specs)
}

/// The null-space experiment with each projection alone (no switching
/// events), in the order N1, N3, N2.
fn single_projection_specs(
    base: &Scenario,
    stem: &str,
    v: Variant,
) -> Result<Vec<RunSpec>, ReproduceError> {
    let mut specs = Vec::new();
    for (p, pname) in [
        (Projection::N1, "n1"),
        (Projection::N3, "n3"),
        (Projection::N2, "n2"),
    ] {
        let name = format!("nullspace-{pname}{}", v.suffix());
        let scenario = variant(base, &name, v, |s| {
            s.events.clear();
            s.controller
                .insert("projection".into(), toml::Value::String(pname.into()));
        })?;
        specs.push(RunSpec {
            name,
            experiment: stem.to_string(),
            scenario,
            variant: v,
            single: Some(p),
        });
    }
    Ok(specs)
}

/// Runs all `specs` in parallel; returns the results, in order, and the
/// wall time of all of them, s.
pub(super) fn run_all(
    specs: Vec<RunSpec>,
    progress: &(dyn Fn(&str, f64) + Sync),
) -> Result<(Vec<RunResult>, f64), ReproduceError> {
    let start = Instant::now();
    let results = specs
        .into_par_iter()
        .map(|s| execute(s, progress))
        .collect::<Result<_, _>>()?;
    Ok((results, start.elapsed().as_secs_f64()))
}

/// Runs one simulation, reporting its progress in steps of 5 %. A run
/// whose log holds a non-finite value fails ([`impedance_sim::SimError::NonFiniteLog`]):
/// its metrics would be meaningless.
pub(super) fn execute(
    spec: RunSpec,
    progress: &(dyn Fn(&str, f64) + Sync),
) -> Result<RunResult, ReproduceError> {
    let err = |e| sim_error(&spec.name, e);
    let mut run = simulation(&spec.scenario).map_err(err)?;
    let mut last = 0.0;
    let wall = run
        .run(&mut |p| {
            let f = p.t / p.duration;
            if f - last >= 0.05 || f >= 1.0 {
                last = f;
                progress(&spec.name, f);
            }
        })
        .map_err(err)?;
    if let Some(e) = run.non_finite_log() {
        return Err(err(e));
    }
    Ok(RunResult {
        log: run.log.clone(),
        event_errors: run.event_errors.clone(),
        spec,
        wall_s: wall,
    })
}

/// The simulation of a scenario with the controller its `[controller]`
/// table names.
fn simulation(scenario: &Scenario) -> Result<Run<7, AnyController<7>>, impedance_sim::SimError> {
    Run::<7, AnyController<7>>::new::<AnyFactory>(scenario)
}
