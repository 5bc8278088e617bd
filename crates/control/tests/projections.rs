//! Null-space projections at many random configurations: J M̄⁻¹ N2 = 0 and
//! J M̄⁻¹ N3 = 0 to round-off; N1 symmetric and idempotent with J N1 = 0;
//! N3² = N3; N2 = M̄ N1.

mod common;

use common::*;
use impedance_control::{ImpedanceController, Projection};
use impedance_rbd::Placement;
use nalgebra::SMatrix;

fn check_robot(model: &impedance_rbd::Model<7>, b: [f64; 7], seed: u64) {
    let toml = base_toml("").replace(
        "motor_inertia = [3.1, 3.2, 2.01, 1.92, 0.776, 0.391, 0.399]",
        &format!("motor_inertia = {:?}", b),
    );
    let mut ctrl = ImpedanceController::new(model, &config(&toml)).expect("config");
    let mut rng = Rng(seed);
    let mut worst = [0.0_f64; 6];
    let mut checked = 0;
    for _ in 0..200 {
        let q = rng.q(model);
        let qd = rng.vec7(1.0);
        let out = step(&mut ctrl, &q, &qd, &Placement::identity());
        assert!(!out.diagnostics.fallback);
        if out.diagnostics.lambda_regularized {
            continue;
        }
        let j = ctrl.data().j;
        let mbar = ctrl.terms().m_bar;
        let minv = mbar.try_inverse().expect("M̄ invertible");
        let n1 = ctrl.projection_matrix(Projection::N1);
        let n2 = ctrl.projection_matrix(Projection::N2);
        let n3 = ctrl.projection_matrix(Projection::N3);
        let z = SMatrix::<f64, 6, 7>::zeros();
        let scale = (j * minv).abs().max();
        let e = [
            (j * minv * n2).abs().max() / scale,
            (j * minv * n3).abs().max() / scale,
            rel(&n1, &n1.transpose()),
            rel(&(n1 * n1), &n1),
            rel(&(j * n1), &z),
            rel(&(n3 * n3), &n3),
        ];
        assert!(rel(&n2, &(mbar * n1)) < 1e-12);
        for (w, x) in worst.iter_mut().zip(e) {
            *w = w.max(x);
        }
        checked += 1;
        // N1 has the rank of the null space: trace = 7 − 6.
        assert!((n1.trace() - 1.0).abs() < 1e-9, "trace N1 = {}", n1.trace());
    }
    assert!(
        checked >= 150,
        "only {checked} configurations away from singularities"
    );
    eprintln!("worst [J M̄⁻¹N2, J M̄⁻¹N3, N1 sym, N1², J N1, N3²]: {worst:?}");
    for (k, w) in worst.iter().enumerate() {
        assert!(*w < 1e-10, "identity {k}: {w:e}");
    }
}

#[test]
fn projections_on_the_lwr() {
    check_robot(&lwr(), LWR_B, 1);
}

#[test]
fn projections_on_the_panda_rigid() {
    check_robot(&panda(), [0.0; 7], 2);
}
