//! No heap allocation in a simulation step with the impedance controller in
//! the loop (plant, torque loop, sensors, controller, logging), for the
//! benchmark scenario and the paper's null-space and damping scenarios,
//! including the online projection switches.

use std::path::Path;

use impedance_sim::{AnyController, AnyFactory, Run, Scenario};

fn root() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn steps_allocate(file: &str, warmup: usize, steps: usize) -> (u64, usize) {
    let sc = Scenario::load(&root().join(file)).expect("loads");
    let mut run = Run::<7, AnyController<7>>::new::<AnyFactory>(&sc).expect("builds");
    for _ in 0..warmup {
        run.step().expect("step");
    }
    let info = allocation_counter::measure(|| {
        for _ in 0..steps {
            run.step().expect("step");
        }
    });
    (info.count_total, run.log.rows())
}

#[test]
fn impedance_simulation_steps_do_not_allocate() {
    let seen = allocation_counter::measure(|| {
        std::hint::black_box(vec![1u8; 16]);
    });
    assert_eq!(seen.count_total, 1, "the counter sees allocations");
    // 20,000 plant steps at 3 kHz (ROS2 at the torque-loop rate): about
    // 6,700 controller cycles.
    for file in [
        "scenarios/sim/bench-impedance.toml",
        "scenarios/paper/damping-double-diag-0.3-1.0-0.3.toml",
        "scenarios/paper/damping-factorization-0.7.toml",
    ] {
        let (n, rows) = steps_allocate(file, 100, 20_000);
        assert_eq!(n, 0, "{file}");
        assert!(rows > 100, "{file}: the controller ran and logged");
    }
    // Across both projection switches of the null-space experiment
    // (t = 8.333 s and 16.667 s: plant steps 25,000 and 50,000 at 3 kHz).
    let (n, _) = steps_allocate("scenarios/paper/nullspace.toml", 20_000, 40_000);
    assert_eq!(n, 0, "nullspace.toml across the switches");
}
