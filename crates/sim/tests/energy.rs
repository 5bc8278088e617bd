//! Energy conservation of the integrators on the conservative plant
//! (no control, friction or damping), and RK4's order of convergence.

mod support;

use impedance_sim::{Integrator, PlantState};
use nalgebra::SVector;
use support::{conservative_plant, max_q_diff, moving_start, swinging_start};

/// The default plant rate of the shipped scenarios, Hz.
const RATE: f64 = 9000.0;

/// Runs `seconds` and returns (E(0), max |E(t) − E(0)|, max kinetic energy,
/// mean of E − E(0) over the last second).
fn energy_run(
    integrator: Integrator,
    rate: f64,
    seconds: f64,
    start: PlantState<7>,
) -> (f64, f64, f64, f64) {
    let dt = 1.0 / rate;
    let mut p = conservative_plant(integrator, dt, start);
    let e0 = p.energy().total();
    let tau_m = SVector::<f64, 7>::zeros();
    let steps = (seconds * rate).round() as u64;
    let check = (rate / 1000.0) as u64;
    let (mut drift, mut kin_max, mut tail, mut tail_n) = (0.0_f64, 0.0_f64, 0.0, 0.0);
    for k in 1..=steps {
        p.advance(&tau_m).expect("step");
        if k % check == 0 {
            let e = p.energy();
            drift = drift.max((e.total() - e0).abs());
            kin_max = kin_max.max(e.link_kinetic + e.motor_kinetic);
            if k as f64 * dt > seconds - 1.0 {
                tail += e.total() - e0;
                tail_n += 1.0;
            }
        }
    }
    (e0, drift, kin_max, tail / tail_n)
}

#[test]
fn rk4_conserves_energy_over_ten_seconds_at_the_default_step() {
    // A free swing about the hanging configuration (no control, friction or
    // damping). Drift relative to |E(0)| and to the peak kinetic energy
    // (the energy actually exchanged; the gravity datum is arbitrary).
    let (e0, drift, kin_max, _) = energy_run(Integrator::Rk4, RATE, 10.0, swinging_start());
    eprintln!(
        "RK4 swing at {RATE} Hz: E0 = {e0:.3} J, peak kinetic {kin_max:.3} J, max |dE| = {drift:.3e} J ({:.2e} of E0, {:.2e} of peak kinetic)",
        drift / e0.abs(),
        drift / kin_max
    );
    assert!(kin_max > 1.0, "the arm must actually move ({kin_max} J)");
    assert!(
        drift / e0.abs() < 1e-6,
        "drift {:e} of |E0|",
        drift / e0.abs()
    );
    assert!(
        drift / kin_max < 1e-6,
        "drift {:e} of the peak kinetic energy",
        drift / kin_max
    );
}

#[test]
fn rk4_energy_of_a_free_fall_from_upright() {
    // The arm released upright with relaxed springs and scattered joint and
    // motor velocities falls and whips (peak kinetic ~60 J, far beyond the
    // velocity limits). RK4 slightly damps the 1.2 kHz wrist mode, which
    // this violent motion keeps feeding: the drift is a loss, ~7e-6 at
    // 9 kHz and ~7e-7 at 15 kHz (error ~ dt^4.8).
    let (_, d9, k9, tail9) = energy_run(Integrator::Rk4, RATE, 10.0, moving_start());
    let (_, d15, k15, _) = energy_run(Integrator::Rk4, 15_000.0, 10.0, moving_start());
    eprintln!(
        "RK4 fall: {:.2e} of peak kinetic at 9 kHz, {:.2e} at 15 kHz",
        d9 / k9,
        d15 / k15
    );
    assert!(k9 > 10.0, "the arm must fall ({k9} J)");
    assert!(
        tail9 < 0.0,
        "the RK4 error is numerical dissipation, not a gain"
    );
    assert!(d9 / k9 < 2e-5, "drift {:e} at 9 kHz", d9 / k9);
    assert!(d15 / k15 < 1e-6, "drift {:e} at 15 kHz", d15 / k15);
}

#[test]
fn semi_implicit_energy_stays_bounded() {
    // Bound asserted: |E(t) − E(0)| ≤ 1e-3 of the peak kinetic energy over
    // 10 s at the same step, and no trend: the mean error over the last
    // second is below 2e-4 of it. (The scheme conserves a modified energy;
    // the error oscillates with the motion instead of growing.)
    let (_, drift, kin_max, tail) =
        energy_run(Integrator::SemiImplicit, RATE, 10.0, swinging_start());
    let rel = drift / kin_max;
    eprintln!(
        "semi-implicit at {RATE} Hz: max |dE| / peak kinetic = {rel:.3e}, last-second mean {:.3e}",
        tail / kin_max
    );
    assert!(kin_max > 1.0, "the arm must actually move ({kin_max} J)");
    assert!(rel < 1e-3, "semi-implicit energy error {rel:e}");
    assert!(
        (tail / kin_max).abs() < 2e-4,
        "semi-implicit energy trend {:e}",
        tail / kin_max
    );
}

#[test]
fn ros2_energy_never_grows_at_the_torque_loop_rate() {
    // ROS2 is L-stable: on the conservative plant it may only dissipate
    // (the unresolved joint modes are damped), never gain energy. Bound
    // asserted at 3 kHz over 10 s: E(t) − E(0) ≤ 1e-6 of the peak kinetic
    // energy at every check, and the loss |E(t) − E(0)| ≤ 1e-4 of it.
    let dt = 1.0 / 3000.0;
    let mut p = conservative_plant(Integrator::Ros2, dt, swinging_start());
    let e0 = p.energy().total();
    let tau_m = SVector::<f64, 7>::zeros();
    let (mut gain, mut loss, mut kin_max) = (0.0_f64, 0.0_f64, 0.0_f64);
    for k in 1..=30_000u64 {
        p.advance(&tau_m).expect("step");
        if k % 3 == 0 {
            let e = p.energy();
            gain = gain.max(e.total() - e0);
            loss = loss.max(e0 - e.total());
            kin_max = kin_max.max(e.link_kinetic + e.motor_kinetic);
        }
    }
    eprintln!(
        "ROS2 at 3 kHz: peak kinetic {kin_max:.3} J, max gain {:.3e}, max loss {:.3e} of it",
        gain / kin_max,
        loss / kin_max
    );
    assert!(kin_max > 1.0, "the arm must actually move ({kin_max} J)");
    assert!(gain / kin_max < 1e-6, "energy grew by {:e}", gain / kin_max);
    assert!(loss / kin_max < 1e-4, "energy lost {:e}", loss / kin_max);
}

fn final_state(integrator: Integrator, rate: f64, seconds: f64) -> PlantState<7> {
    let mut p = conservative_plant(integrator, 1.0 / rate, swinging_start());
    let tau_m = SVector::<f64, 7>::zeros();
    for _ in 0..(seconds * rate).round() as u64 {
        p.advance(&tau_m).expect("step");
    }
    p.state
}

#[test]
fn rk4_converges_with_fourth_order() {
    let t = 0.05;
    let base = 36_000.0;
    let reference = final_state(Integrator::Rk4, base * 32.0, t);
    let errors: Vec<f64> = [1.0, 2.0, 4.0]
        .iter()
        .map(|m| max_q_diff(&final_state(Integrator::Rk4, base * m, t), &reference))
        .collect();
    let r1 = errors[0] / errors[1];
    let r2 = errors[1] / errors[2];
    eprintln!("RK4 errors {errors:?}, ratios {r1:.2} {r2:.2}");
    for r in [r1, r2] {
        assert!(
            (13.0..19.5).contains(&r),
            "error ratio {r} when the step halves, expected about 16"
        );
    }
}
