//! A start at an exact singularity: the LWR-like arm stretched upright
//! (`q = 0`), where three rows of `J` vanish (no ee velocity along the arm,
//! sideways or about the horizontal axis the joints lack). The impedance
//! controller must run from there (not fall back to gravity compensation
//! every cycle) with bounded torque, and move the arm to a setpoint in a
//! direction `J` has. (A setpoint along the arm is another matter: `Jᵀ F`
//! has no component that bends the stretched elbow, so the arm stays
//! stretched, without fallback, as any Jacobian-transpose law does.)

mod support;

use impedance_sim::{AnyController, AnyFactory, Run};
use nalgebra::SVector;
use support::scenario;

const SCENARIO: &str = r#"
robot = "../../robots/lwr/lwr.toml"
duration = 1.8
[initial]
q = [0, 0, 0, 0, 0, 0, 0]
[controller]
type = "impedance"
law = "passive"
projection = "n3"
[controller.stiffness]
translational = [4000, 4000, 4000]
rotational = [300, 300, 300]
[controller.damping]
design = "double_diagonalization"
xi = 0.7
[controller.nullspace]
stiffness = 10.0
damping = 2.0
"#;

struct Outcome {
    fallback_cycles: u64,
    cycles: u64,
    max_tau_d: SVector<f64, 7>,
    final_pos_error: f64,
    max_pos_error: f64,
}

fn run(trajectory: &str) -> Outcome {
    let sc = scenario("singular-start", &format!("{SCENARIO}{trajectory}"));
    let mut run = Run::<7, AnyController<7>>::new::<AnyFactory>(&sc).expect("builds");
    let mut max_tau_d = SVector::<f64, 7>::zeros();
    while !run.sim.done() {
        run.step().expect("the run stays finite");
        max_tau_d = max_tau_d.sup(&run.sim.tau_d().abs());
    }
    let s = run.summary(1.0, "", None);
    Outcome {
        fallback_cycles: s.fallback_cycles,
        cycles: s.controller_cycles,
        max_tau_d,
        final_pos_error: s.stats.final_pos_error_m,
        max_pos_error: s.stats.max_pos_error_m,
    }
}

#[test]
fn the_stretched_arm_is_controlled_from_q_zero() {
    let tau_max = support::lwr().params.tau_max;
    // Hold the start pose; then, after 0.2 s, a 3 cm step forwards.
    for (what, trajectory) in [
        ("hold", ""),
        (
            "step",
            "[[trajectory]]\ntype = \"hold\"\nduration = 0.2\n[[trajectory]]\ntype = \"step\"\nduration = 1.6\noffset = [0.03, 0.0, 0.0]\n",
        ),
    ] {
        let o = run(trajectory);
        eprintln!(
            "{what}: fallback cycles {} of {}, max |tau_d| per joint {:.2?} N m (tau_max {:.0?}), position error max {:.4} m, final {:.5} m",
            o.fallback_cycles,
            o.cycles,
            o.max_tau_d.as_slice(),
            tau_max.as_slice(),
            o.max_pos_error,
            o.final_pos_error
        );
        assert_eq!(o.fallback_cycles, 0, "{what}");
        assert!(o.cycles >= 1800);
        // Bounded: within the motors' limits, without saturating (measured
        // 104 of 176 N m at joint 2 for the step, the static spring torque
        // of 3 cm at 4000 N/m on the 0.8 m arm is 96 N m).
        for i in 0..7 {
            assert!(o.max_tau_d[i] < tau_max[i], "{what}: joint {}", i + 1);
        }
        // Reached within 1 mm (measured 0.6 mm, the sag of the flexible
        // joints along the arm, where the stretched arm has no stiffness).
        assert!(o.final_pos_error < 1e-3, "{what}: {}", o.final_pos_error);
    }
}
