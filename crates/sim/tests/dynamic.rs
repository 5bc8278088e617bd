//! The simulator behind one type: the same log as the typed run, from a
//! file or from TOML text, and no allocation per step.

mod support;

use impedance_sim::{AnyController, AnyFactory, DynSimulator, Run, Scenario};
use support::root;

#[test]
fn the_runtime_dof_simulator_logs_what_the_typed_one_logs() {
    let file = root().join("scenarios/sim/hold.toml");
    let mut typed =
        Run::<7, AnyController<7>>::new::<AnyFactory>(&Scenario::load(&file).expect("loads"))
            .expect("builds");
    typed.run(&mut |_| {}).expect("runs");
    let mut dynamic = DynSimulator::load(&file).expect("builds");
    assert_eq!(dynamic.dof(), 7);
    dynamic.run(&mut |_| {}).expect("runs");
    let (a, b) = (&typed.log, dynamic.log());
    assert_eq!(a.columns, b.columns);
    assert!(a.columns.iter().any(|c| c == "q1[rad]"));
    assert_eq!(a.rows(), b.rows());
    for r in 0..a.rows() {
        assert_eq!(a.row(r), b.row(r), "row {r}");
    }
    let summary = dynamic.summary(1.0);
    assert_eq!(summary.dof, 7);
    assert_eq!(summary.controller_cycles, typed.sim.cycles());
    // The same scenario from its text.
    let text = std::fs::read_to_string(&file).expect("text");
    let mut again = DynSimulator::from_toml_str(&text, &file).expect("builds");
    again.run(&mut |_| {}).expect("runs");
    assert_eq!(again.log().rows(), a.rows());
    assert_eq!(again.log().row(a.rows() - 1), a.row(a.rows() - 1));
}

#[test]
fn runtime_dof_steps_do_not_allocate() {
    let mut sim =
        DynSimulator::load(&root().join("scenarios/sim/bench-impedance.toml")).expect("builds");
    for _ in 0..100 {
        sim.step().expect("step");
    }
    let info = allocation_counter::measure(|| {
        for _ in 0..5000 {
            sim.step().expect("step");
        }
    });
    assert_eq!(info.count_total, 0);
    assert!(sim.log().rows() > 100);
}

/// The channels of the log cover its columns in order, each named by its
/// columns' prefix; the data is the rows; the largest commanded torque of
/// the statistics is the largest logged `|τ_d|` when every cycle is logged.
#[test]
fn log_channels_cover_the_columns_and_stats_keep_the_largest_command() {
    let file = root().join("scenarios/sim/hold.toml");
    let mut text = std::fs::read_to_string(&file).expect("text");
    text = text.replace("decimation = 2", "decimation = 1");
    text = text.replace("duration = 3.0", "duration = 0.5");
    let mut sim = DynSimulator::from_toml_str(&text, &file).expect("builds");
    sim.run(&mut |_| {}).expect("runs");
    let summary = sim.summary(1.0);
    let log = sim.log();
    let channels = log.channels();
    let names: Vec<&str> = channels.iter().map(|c| c.0).collect();
    assert_eq!(
        names,
        [
            "q",
            "qd",
            "theta",
            "tau",
            "tau_d",
            "tau_m",
            "x",
            "e_x",
            "diagnostics"
        ]
    );
    assert_eq!(channels[0].1.start, 1);
    for w in channels.windows(2) {
        assert_eq!(w[0].1.end, w[1].1.start);
    }
    assert_eq!(channels.last().expect("last").1.end, log.columns.len());
    for (name, range) in &channels[..channels.len() - 1] {
        for c in range.clone() {
            let col = &log.columns[c];
            let prefix = match *name {
                "e_x" => "e_",
                other => other,
            };
            assert!(col.starts_with(prefix), "{name}: {col}");
        }
    }
    assert_eq!(channels[0].1.len(), 7);
    assert_eq!(log.data().len(), log.rows() * log.columns.len());
    assert_eq!(&log.data()[..log.columns.len()], log.row(0));
    let tau_d = &channels[4].1;
    for (i, c) in tau_d.clone().enumerate() {
        let logged = log.series(c).fold(0.0_f64, |m, x| m.max(x.abs()));
        assert_eq!(summary.stats.max_tau_d_nm[i], logged, "joint {i}");
    }
}

#[test]
fn scenario_errors_name_their_key() {
    let file = root().join("scenarios/sim/hold.toml");
    let text = std::fs::read_to_string(&file).expect("text");
    let key = |edit: &dyn Fn(&str) -> String| {
        let e = DynSimulator::from_toml_str(&edit(&text), &file)
            .err()
            .expect("refused");
        assert_eq!(e.file(), Some(file.display().to_string().as_str()), "{e}");
        assert!(e.is_input());
        e.key()
    };
    assert_eq!(
        key(&|t| t.replace("duration = 3.0", "duration = -1.0")).as_deref(),
        Some("duration")
    );
    assert_eq!(
        key(&|t| t.replace("[initial]", "[initial]\nbogus = 1")).as_deref(),
        Some("bogus")
    );
    assert_eq!(
        key(&|t| t.replace("d_joint = 0.5", "d_joint = -0.5")).as_deref(),
        Some("controller.d_joint")
    );
    let table: toml::Value =
        toml::from_str(&text.replace("[initial]", "[initial]\nbogus = 1")).expect("TOML");
    let e = DynSimulator::from_toml_value(&table, &file)
        .err()
        .expect("refused");
    assert_eq!(e.key().as_deref(), Some("initial.bogus"));
}
