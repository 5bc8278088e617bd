//! The impedance controller at an exact singularity: the LWR arm stretched
//! upright (`q = 0`), where three rows of `J` are exactly zero (no ee
//! velocity along the arm, sideways, or about the horizontal axis no joint
//! turns). The rows and columns of `Λ⁻¹` vanish there, so a ridge relative
//! to the diagonal alone adds nothing and `Λ⁻¹` cannot be factorised; the
//! floor under the ridge (`tolerances::RIDGE_FLOOR`) must let the cycle run
//! with the torque of the law, bounded as the arm approaches the
//! singularity.

mod common;

use common::*;
use impedance_control::tolerances::RIDGE_FLOOR;
use impedance_control::{ImpedanceController, Input, Output};
use impedance_rbd::Placement;
use nalgebra::{Matrix6, SVector, Vector3, Vector6};

type V7 = SVector<f64, 7>;

fn controller() -> ImpedanceController<7> {
    let cfg = config(&base_toml("[nullspace]\nstiffness = 10.0\ndamping = 2.0\n"));
    ImpedanceController::new(&lwr(), &cfg).expect("config")
}

/// 3 cm forwards, 4 cm down the arm (the direction `J` lacks at `q = 0`).
fn target(x0: &Placement) -> Placement {
    Placement::new(x0.rot, x0.trans + Vector3::new(0.03, 0.0, -0.04))
}

#[test]
fn at_rest_at_q_zero_the_torque_is_the_spring_of_the_law() {
    let model = lwr();
    let q = V7::zeros();
    let x_d = target(&ee_pose(&model, &q));
    let mut ctrl = controller();
    let out = step(&mut ctrl, &q, &V7::zeros(), &x_d);
    assert!(!out.diagnostics.fallback, "the cycle falls back at q = 0");
    assert!(out.diagnostics.lambda_regularized);
    // At rest (q̇ = 0, v_d = a_d = 0) at the rest posture (q = q_N = 0) the
    // passive law is the spring alone: τ_d = g(q) − Jᵀ K e, e = x − x_d, with
    // no orientation error (T = I). Independent of Λ and of the damping.
    let e = Vector6::new(-0.03, 0.0, 0.04, 0.0, 0.0, 0.0);
    let k = Matrix6::from_diagonal(&Vector6::new(4000.0, 4000.0, 4000.0, 300.0, 300.0, 300.0));
    let expected = gravity_torque(&model, &q) - ee_jac(&model, &q).transpose() * (k * e);
    let err = (out.tau_d - expected).abs().max();
    assert!(
        err <= 1e-9 * expected.abs().max(),
        "{err:e}: {:?} vs {expected:?}",
        out.tau_d
    );
    // The regularised Λ is bounded in the missing directions by the floor:
    // Λ⁻¹_kk ≥ δ² f d̄ (δ² = 0.05 by default, d̄ the largest diagonal entry
    // of its block of the raw Λ⁻¹ = J M̄⁻¹ Jᵀ).
    let (li, l) = (ctrl.terms().lambda_inv, ctrl.terms().lambda);
    let m = lwr_m_bar(&model, &q);
    let j = ee_jac(&model, &q);
    let raw = j * m.try_inverse().expect("M̄") * j.transpose();
    for block in [0, 3] {
        let top = (block..block + 3).map(|i| raw[(i, i)]).fold(0.0, f64::max);
        for i in block..block + 3 {
            let floor = 0.05 * RIDGE_FLOOR * top;
            assert!(
                li[(i, i)] >= floor * (1.0 - 1e-12),
                "{i}: {} < {floor}",
                li[(i, i)]
            );
            assert!(l[(i, i)] <= 1.0 / floor * (1.0 + 1e-9), "{i}");
        }
    }
}

#[test]
fn the_torque_stays_bounded_as_the_arm_approaches_the_stretched_pose() {
    let model = lwr();
    let mut largest = Vec::new();
    // q = s·(1, …, 1) towards 0; the same random joint velocities each time.
    for s in [1e-2, 1e-3, 1e-6, 1e-9, 1e-12, 0.0] {
        let q = V7::repeat(s);
        let x_d = target(&ee_pose(&model, &q));
        let mut ctrl = controller();
        let mut rng = Rng(3);
        let mut out = Output::default();
        let (mut max, mut fallbacks) = (0.0_f64, 0);
        for k in 0..50 {
            let mut input = Input::hold(q, rng.vec7(0.2), x_d);
            input.t = k as f64 * 1e-3;
            input.dt = 1e-3;
            ctrl.update(&input, &mut out);
            fallbacks += u32::from(out.diagnostics.fallback);
            max = max.max(max_abs(&out.tau_d));
        }
        eprintln!(
            "s = {s:e}: σ_min(J) = {:.3e}, max |τ_d| = {max:.2} N·m, fallbacks {fallbacks}",
            out.diagnostics.sigma_min_j
        );
        assert_eq!(fallbacks, 0, "s = {s:e}");
        largest.push(max);
    }
    // Without the floor the torque grows like 1/s near the singularity
    // (measured 138, 194, 9.1e4, 9.1e7, 9.1e10 N·m for s = 1e-2 … 1e-12, and
    // every cycle falls back at s = 0); with it the largest torque stays that
    // of the regular neighbourhood (measured 133 N·m for every s).
    for (i, m) in largest.iter().enumerate() {
        assert!(*m <= 1.1 * largest[0], "step {i}: {m} vs {}", largest[0]);
    }
}
