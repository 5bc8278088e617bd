//! The algorithms allocate nothing once the workspace exists: each one is
//! called 1000 times on a random 7-joint chain under an allocation counter.
//!
//! The counter replaces the global allocator of this test binary only and
//! counts per thread, so the tests may run in parallel.

mod support;

use std::hint::black_box;

use allocation_counter::{measure, AllocationInfo};
use impedance_rbd::linalg::Cholesky;
use impedance_rbd::{
    all_terms, all_terms_with_coriolis, coriolis_matrix, crba, ee_jacobian,
    ee_jacobian_time_variation, ee_jdot_qd, forward_dynamics, forward_kinematics, frame_jacobian,
    frame_placement, gravity, nonlinear_effects, right_singular_vectors, rnea,
    update_frame_placements, Data, Model, OpSpace,
};
use nalgebra::SMatrix;
use support::{build_model, random_chain, random_state, State};

const N: usize = 7;
const CALLS: usize = 1000;
const STATES: usize = 16;

/// A random 7-joint chain, its workspace and a few states to cycle through:
/// the first chain (in seed order) whose Jacobian has rank 6 in every state,
/// so that the operational-space path is measured in full.
fn setup() -> (Model<N>, Data<N>, Vec<State<N>>) {
    for seed in 0x7_a110c.. {
        let spec = random_chain(N, seed);
        let model = build_model::<N>(&spec);
        let mut data = model.make_data();
        let states: Vec<State<N>> = (0..STATES as u64)
            .map(|k| random_state::<N>(&spec, seed ^ (k << 40)))
            .collect();
        let full_rank = states.iter().all(|s| {
            let (_, sigma) = right_singular_vectors(ee_jacobian(&model, &mut data, &s.q));
            sigma[5] > 1e-3 * sigma[0]
        });
        if full_rank {
            let data = model.make_data();
            return (model, data, states);
        }
    }
    unreachable!("no full-rank chain found")
}

/// Allocations made by `CALLS` calls of `f(state)`, cycling through `states`.
fn count(states: &[State<N>], mut f: impl FnMut(&State<N>)) -> AllocationInfo {
    measure(|| {
        for k in 0..CALLS {
            f(black_box(&states[k % states.len()]));
        }
    })
}

/// The counter sees allocations at all (so that zero counts mean something).
#[test]
fn counter_counts() {
    let info = measure(|| {
        let v: Vec<f64> = black_box(vec![1.0; 100]);
        black_box(v);
    });
    assert!(info.count_total >= 1, "allocation not counted: {info:?}");
}

/// Every algorithm, one by one; the failure message lists all that allocate.
#[test]
fn algorithms_do_not_allocate() {
    let (model, mut data, states) = setup();
    let model = &model;
    let d = &mut data;
    let mut results: Vec<(&str, AllocationInfo)> = Vec::with_capacity(32);

    results.push((
        "forward_kinematics",
        count(&states, |s| forward_kinematics(model, d, &s.q)),
    ));
    results.push((
        "update_frame_placements",
        count(&states, |s| {
            forward_kinematics(model, d, &s.q);
            update_frame_placements(model, d);
            black_box(&d.o_m_frame);
        }),
    ));
    results.push((
        "frame_placement",
        count(&states, |s| {
            forward_kinematics(model, d, &s.q);
            black_box(frame_placement(model, d, model.ee_frame()));
        }),
    ));
    let mut jf = SMatrix::<f64, 6, N>::zeros();
    results.push((
        "frame_jacobian",
        count(&states, |s| {
            forward_kinematics(model, d, &s.q);
            frame_jacobian(model, d, model.ee_frame(), &mut jf);
            black_box(&jf);
        }),
    ));
    results.push((
        "ee_jacobian",
        count(&states, |s| {
            black_box(ee_jacobian(model, d, &s.q));
        }),
    ));
    results.push((
        "ee_jdot_qd",
        count(&states, |s| {
            black_box(ee_jdot_qd(model, d, &s.q, &s.qd));
        }),
    ));
    results.push((
        "ee_jacobian_time_variation",
        count(&states, |s| {
            black_box(ee_jacobian_time_variation(model, d, &s.q, &s.qd));
        }),
    ));
    results.push((
        "rnea",
        count(&states, |s| {
            black_box(rnea(model, d, &s.q, &s.qd, &s.qdd));
        }),
    ));
    results.push((
        "gravity",
        count(&states, |s| {
            black_box(gravity(model, d, &s.q));
        }),
    ));
    results.push((
        "nonlinear_effects",
        count(&states, |s| {
            black_box(nonlinear_effects(model, d, &s.q, &s.qd));
        }),
    ));
    results.push((
        "crba",
        count(&states, |s| {
            black_box(crba(model, d, &s.q));
        }),
    ));
    results.push((
        "coriolis_matrix",
        count(&states, |s| {
            black_box(coriolis_matrix(model, d, &s.q, &s.qd));
        }),
    ));
    results.push((
        "forward_dynamics",
        count(&states, |s| {
            black_box(forward_dynamics(model, d, &s.q, &s.qd, &s.qdd).ok());
        }),
    ));
    results.push((
        "all_terms",
        count(&states, |s| {
            all_terms(model, d, &s.q, &s.qd);
            black_box(&*d);
        }),
    ));
    results.push((
        "all_terms_with_coriolis",
        count(&states, |s| {
            all_terms_with_coriolis(model, d, &s.q, &s.qd);
            black_box(&*d);
        }),
    ));
    results.push((
        "right_singular_vectors",
        count(&states, |s| {
            let j = *ee_jacobian(model, d, &s.q);
            black_box(right_singular_vectors(&j));
        }),
    ));
    let mut ops = OpSpace::<N>::default();
    results.push((
        "OpSpace (crba + Cholesky + compute_lambda + compute_n3 + compute_n1)",
        count(&states, |s| {
            let j = *ee_jacobian(model, d, &s.q);
            let m = *crba(model, d, &s.q);
            if let Some(chol) = Cholesky::new(&m) {
                if ops.compute_lambda(&chol, &j).is_ok() {
                    black_box(ops.compute_n3(&j));
                }
            }
            black_box(ops.compute_n1(&j));
        }),
    ));

    let allocating: Vec<String> = results
        .iter()
        .filter(|(_, info)| info.count_total != 0)
        .map(|(name, info)| {
            format!(
                "{name}: {} allocations, {} bytes in {CALLS} calls",
                info.count_total, info.bytes_total
            )
        })
        .collect();
    assert!(
        allocating.is_empty(),
        "allocating algorithms:\n{}",
        allocating.join("\n")
    );
}

/// The OpSpace path really computes `Λ` and `N3` for these states (so the
/// measurement above covers them, not only the error branch).
#[test]
fn opspace_path_is_exercised() {
    let (model, mut data, states) = setup();
    let mut ops = OpSpace::<N>::default();
    let mut full = 0;
    for s in &states {
        let j = *ee_jacobian(&model, &mut data, &s.q);
        let m = *crba(&model, &mut data, &s.q);
        let chol = Cholesky::new(&m).expect("M is positive definite");
        if ops.compute_lambda(&chol, &j).is_ok() {
            ops.compute_n3(&j);
            full += 1;
        }
    }
    assert_eq!(
        full, STATES,
        "Λ computed for only {full} of {STATES} states"
    );
}
