//! The linearised closed loop of the damping experiment (Table II, double
//! diagonalization, ξ = (0.3, 1, 0.3, 0.7, 0.7, 0.7)) at its start pose:
//! exact on the rigid reduced model (4), and on the flexible-joint plant
//! with the torque loop the damping an independent linearisation of
//! (1)-(3) gives, ζ_x = 0.271 and ζ_z = 0.241 (the design notes, §5).

use std::path::Path;

use impedance_control::ControllerConfig;
use impedance_experiments::analysis::{cartesian_mode_ratios, ModeRatio, Plant};
use impedance_sim::{load_robot, Scenario};
use nalgebra::SVector;

fn ratios(plant: Plant) -> Vec<ModeRatio> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let sc = Scenario::load(&root.join("scenarios/paper/damping-double-diag-0.3-1.0-0.3.toml"))
        .expect("scenario");
    let robot = load_robot::<7>(&sc.robot_file).expect("robot");
    let q0 = SVector::<f64, 7>::from_iterator(
        sc.spec
            .initial
            .q_deg
            .clone()
            .expect("q_deg")
            .into_iter()
            .map(f64::to_radians),
    );
    let mut table = sc.spec.controller.clone();
    table.remove("type");
    let cfg = ControllerConfig::from_toml_value(&toml::Value::Table(table), "[controller]")
        .expect("config");
    cartesian_mode_ratios(&robot.model, &robot.params, &cfg, &q0, plant).expect("analysis")
}

fn xi(modes: &[ModeRatio], axis: &str) -> f64 {
    modes
        .iter()
        .find(|m| m.axis == axis)
        .map(|m| m.xi_achieved)
        .expect("axis")
}

#[test]
fn the_flexible_loop_damps_as_an_independent_linearisation_predicts() {
    let rigid = ratios(Plant::RigidReduced);
    for m in &rigid {
        assert!((m.xi_achieved - m.xi_requested).abs() < 1e-4, "{m:?}");
    }
    let flexible = ratios(Plant::FlexibleWithTorqueLoop);
    let (x, z) = (xi(&flexible, "x"), xi(&flexible, "z"));
    assert!((x - 0.271).abs() < 1e-3, "ζ_x = {x}");
    assert!((z - 0.241).abs() < 1e-3, "ζ_z = {z}");
}

/// The robot, start pose and controller of a paper scenario.
fn setup(name: &str) -> (impedance_sim::Robot<7>, SVector<f64, 7>, ControllerConfig) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let sc = Scenario::load(&root.join(format!("scenarios/paper/{name}.toml"))).expect("scenario");
    let robot = load_robot::<7>(&sc.robot_file).expect("robot");
    let q0 = SVector::<f64, 7>::from_iterator(
        sc.spec
            .initial
            .q_deg
            .clone()
            .expect("q_deg")
            .into_iter()
            .map(f64::to_radians),
    );
    let mut table = sc.spec.controller.clone();
    table.remove("type");
    let cfg = ControllerConfig::from_toml_value(&toml::Value::Table(table), "[controller]")
        .expect("config");
    (robot, q0, cfg)
}

#[test]
fn every_row_of_the_eigenvalue_table_has_its_own_closed_loop_mode() {
    use impedance_control::config::ScalarOrVector;
    use impedance_control::DampingDesign;
    use impedance_experiments::analysis::FREQUENCY_TOLERANCE;
    let (robot, q0, cfg0) = setup("damping-factorization-0.7");
    for design in DampingDesign::ALL {
        for xi in [[0.7; 6], [0.3, 1.0, 0.3, 0.7, 0.7, 0.7]] {
            let mut cfg = cfg0.clone();
            cfg.damping.design = design;
            cfg.damping.xi = ScalarOrVector::Vector(xi.to_vec());
            for plant in [Plant::RigidReduced, Plant::FlexibleWithTorqueLoop] {
                let modes = cartesian_mode_ratios(&robot.model, &robot.params, &cfg, &q0, plant)
                    .expect("analysis");
                let case = format!("{design:?} ξ = {xi:?} {plant:?}");
                assert_eq!(modes.len(), 6, "{case}");
                // No closed-loop eigenvalue serves two rows.
                let mut used: Vec<[f64; 2]> = Vec::new();
                for m in &modes {
                    assert_eq!(m.eigenvalues.len(), 2, "{case}: {m:?}");
                    for ev in &m.eigenvalues {
                        assert!(
                            !used.iter().any(|u| (u[0] - ev[0]).abs() < 1e-9
                                && (u[1] - ev[1]).abs() < 1e-9),
                            "{case}: {ev:?} used twice"
                        );
                        used.push(*ev);
                    }
                    // The frequency and ξ follow from the assigned eigenvalues.
                    let [a, b] = [m.eigenvalues[0], m.eigenvalues[1]];
                    let omega = if a[1].abs() > 0.0 {
                        a[0].hypot(a[1])
                    } else {
                        (a[0] * b[0]).sqrt()
                    };
                    let f = omega / (2.0 * std::f64::consts::PI);
                    assert!((f - m.eigen_frequency_hz).abs() < 1e-9 * f, "{case}: {m:?}");
                    // Near the undamped mode it claims, or flagged.
                    let near = (f / m.frequency_hz - 1.0).abs() <= FREQUENCY_TOLERANCE;
                    assert_eq!(m.flagged, !near, "{case}: {m:?}");
                    assert!((0.0..=1.0).contains(&m.assignment_share), "{case}: {m:?}");
                }
                // The double-diagonalization design decouples the rigid loop:
                // every closed-loop mode is exactly an undamped mode with the
                // requested ξ.
                if design == DampingDesign::DoubleDiagonalization && plant == Plant::RigidReduced {
                    for m in &modes {
                        assert!(!m.flagged, "{case}: {m:?}");
                        assert!(
                            (m.eigen_frequency_hz / m.frequency_hz - 1.0).abs() < 1e-4,
                            "{case}: {m:?}"
                        );
                        assert!(m.assignment_share > 0.99, "{case}: {m:?}");
                    }
                }
            }
        }
    }
}

#[test]
fn the_null_space_period_of_n2_is_that_of_unit_inertia() {
    use impedance_control::Projection;
    use impedance_experiments::analysis::nullspace_mode;
    let (robot, q0, cfg0) = setup("nullspace");
    for p in [Projection::N1, Projection::N2, Projection::N3] {
        let mut cfg = cfg0.clone();
        cfg.projection = p;
        let m = nullspace_mode(&robot.model, &robot.params, &cfg, &q0, Plant::RigidReduced)
            .expect("mode");
        let k_n = 50.0;
        assert_eq!(m.stiffness, k_n);
        // d_N = −0.5 √k_N excites the mode: an unstable pair.
        assert!(m.xi < 0.0, "{m:?}");
        let unit = 2.0 * std::f64::consts::PI / k_n.sqrt();
        let inertia = 2.0 * std::f64::consts::PI * (m.nullspace_inertia / k_n).sqrt();
        eprintln!(
            "{p:?}: period {:.3} s, unit-inertia {unit:.3} s, 2π√(m_N/k_N) = {inertia:.3} s (m_N = {:.3})",
            m.period_s, m.nullspace_inertia
        );
        // N2 shapes the null-space inertia to one: its period is 2π/√k_N
        // up to the coupling with the Cartesian modes; N1 and N3 follow the
        // arm's null-space inertia m_N = V M̄ Vᵀ instead.
        let expected = if p == Projection::N2 { unit } else { inertia };
        assert!(
            (m.period_s / expected - 1.0).abs() < 0.12,
            "{p:?}: {} s vs {expected} s",
            m.period_s
        );
    }
}
