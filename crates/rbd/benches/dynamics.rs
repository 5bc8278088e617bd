//! Timing of the dynamics algorithms on the Franka Emika Panda arm (7 joints).
//!
//! The chain is built in code with the numbers of `robots/panda/panda.urdf`:
//! joints 1–7, links 1–7, and the hand with both fingers (closed, `q = 0`)
//! merged into link 7; the end-effector frame is `panda_hand_tcp`. Each
//! benchmark cycles through the same 64 random configurations within the
//! joint limits.

#[path = "../tests/support/mod.rs"]
mod support;

use std::f64::consts::FRAC_PI_4;
use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use impedance_rbd::linalg::Cholesky;
use impedance_rbd::spatial::rpy_to_matrix;
use impedance_rbd::{
    all_terms, all_terms_with_coriolis, coriolis_matrix, crba, ee_jacobian, ee_jdot_qd,
    forward_dynamics, forward_kinematics, gravity, nonlinear_effects, rnea, BodyInertia, ChainSpec,
    FrameSpec, JointKind, JointLimits, JointSpec, Model, OpSpace, Placement,
};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use support::Rng;

const N: usize = 7;
const CONFIGS: usize = 64;

/// Inertia tensor from the six URDF numbers.
fn tensor(ixx: f64, ixy: f64, ixz: f64, iyy: f64, iyz: f64, izz: f64) -> Matrix3<f64> {
    Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz)
}

fn body(mass: f64, com: [f64; 3], i: [f64; 6]) -> BodyInertia {
    BodyInertia {
        mass,
        com: Vector3::from(com),
        inertia: tensor(i[0], i[1], i[2], i[3], i[4], i[5]),
    }
}

fn placement(xyz: [f64; 3], rpy: [f64; 3]) -> Placement {
    Placement::new(rpy_to_matrix(rpy[0], rpy[1], rpy[2]), Vector3::from(xyz))
}

/// One joint: origin xyz, origin rpy, lower, upper, effort, velocity.
type JointRow = ([f64; 3], [f64; 3], f64, f64, f64, f64);

/// The Panda arm with its hand, from the numbers of `robots/panda/panda.urdf`.
fn panda() -> ChainSpec {
    use std::f64::consts::FRAC_PI_2 as R;
    let joints: [JointRow; N] = [
        (
            [0.0, 0.0, 0.333],
            [0.0, 0.0, 0.0],
            -2.8973,
            2.8973,
            87.0,
            2.175,
        ),
        (
            [0.0, 0.0, 0.0],
            [-R, 0.0, 0.0],
            -1.7628,
            1.7628,
            87.0,
            2.175,
        ),
        (
            [0.0, -0.316, 0.0],
            [R, 0.0, 0.0],
            -2.8973,
            2.8973,
            87.0,
            2.175,
        ),
        (
            [0.0825, 0.0, 0.0],
            [R, 0.0, 0.0],
            -3.0718,
            -0.0698,
            87.0,
            2.175,
        ),
        (
            [-0.0825, 0.384, 0.0],
            [-R, 0.0, 0.0],
            -2.8973,
            2.8973,
            12.0,
            2.61,
        ),
        ([0.0, 0.0, 0.0], [R, 0.0, 0.0], -0.0175, 3.7525, 12.0, 2.61),
        (
            [0.088, 0.0, 0.0],
            [R, 0.0, 0.0],
            -2.8973,
            2.8973,
            12.0,
            2.61,
        ),
    ];
    let mut bodies = vec![
        body(
            4.970684,
            [0.003875, 0.002081, -0.04762],
            [0.70337, -0.000139, 0.006772, 0.70661, 0.019169, 0.009117],
        ),
        body(
            0.646926,
            [-0.003141, -0.02872, 0.003495],
            [0.007962, -0.003925, 0.010254, 0.02811, 0.000704, 0.025995],
        ),
        body(
            3.228604,
            [0.027518, 0.039252, -0.066502],
            [0.037242, -0.004761, -0.011396, 0.036155, -0.012805, 0.01083],
        ),
        body(
            3.587895,
            [-0.05317, 0.104419, 0.027454],
            [0.025853, 0.007796, -0.001332, 0.019552, 0.008641, 0.028323],
        ),
        body(
            1.225946,
            [-0.011953, 0.041065, -0.038437],
            [0.035549, -0.002117, -0.004037, 0.029474, 0.000229, 0.008627],
        ),
        body(
            1.666555,
            [0.060149, -0.014117, -0.010517],
            [0.001964, 0.000109, -0.001158, 0.004354, 0.000341, 0.005433],
        ),
        body(
            0.735522,
            [0.010517, -0.004252, 0.061597],
            [
                0.012516, -0.000428, -0.001196, 0.010027, -0.000741, 0.004815,
            ],
        ),
    ];
    // Flange 0.107 m along link 7, hand turned by −45° about z, fingers at
    // 0.0584 m in the hand, tool centre point at 0.1034 m in the hand.
    let flange = placement([0.0, 0.0, 0.107], [0.0, 0.0, 0.0]);
    let hand = flange.compose(&placement([0.0, 0.0, 0.0], [0.0, 0.0, -FRAC_PI_4]));
    let fingers = hand.compose(&placement([0.0, 0.0, 0.0584], [0.0, 0.0, 0.0]));
    let tcp = hand.compose(&placement([0.0, 0.0, 0.1034], [0.0, 0.0, 0.0]));
    let hand_body = body(
        0.73,
        [-0.01, 0.0, 0.03],
        [0.001, 0.0, 0.0, 0.0025, 0.0, 0.0017],
    );
    let finger = body(0.015, [0.0; 3], [2.375e-6, 0.0, 0.0, 2.375e-6, 0.0, 7.5e-7]);
    bodies[6] = bodies[6]
        .merge(&hand_body.transformed(&hand))
        .merge(&finger.transformed(&fingers))
        .merge(&finger.transformed(&fingers));
    let mut frames: Vec<FrameSpec> = (0..=N)
        .map(|b| FrameSpec {
            name: format!("panda_link{b}"),
            body: b,
            placement: Placement::identity(),
        })
        .collect();
    for (name, x) in [
        ("panda_link8", flange),
        ("panda_hand", hand),
        ("panda_hand_tcp", tcp),
    ] {
        frames.push(FrameSpec {
            name: name.into(),
            body: N,
            placement: x,
        });
    }
    let ee_frame = frames.len() - 1;
    ChainSpec {
        name: "panda".into(),
        joints: joints
            .iter()
            .enumerate()
            .map(
                |(i, &(xyz, rpy, lower, upper, effort, velocity))| JointSpec {
                    name: format!("panda_joint{}", i + 1),
                    kind: JointKind::Revolute,
                    origin: placement(xyz, rpy),
                    axis: Vector3::z(),
                    limits: JointLimits {
                        lower,
                        upper,
                        velocity,
                        effort,
                    },
                },
            )
            .collect(),
        bodies,
        base: body(
            0.629769,
            [-0.041018, -0.00014, 0.049974],
            [0.00315, 8.2904e-07, 0.00015, 0.00388, 8.2299e-06, 0.004285],
        ),
        frames,
        ee_frame,
        gravity: Vector3::new(0.0, 0.0, -9.81),
    }
}

struct Config {
    q: SVector<f64, N>,
    qd: SVector<f64, N>,
    qdd: SVector<f64, N>,
    tau: SVector<f64, N>,
    j: SMatrix<f64, 6, N>,
}

/// 64 configurations within the joint limits, velocities within the
/// velocity limits, accelerations up to 5 rad/s², and the torque and
/// Jacobian at each.
fn configs(model: &Model<N>) -> Vec<Config> {
    let mut rng = Rng::new(0x9a4da, 0);
    let mut data = model.make_data();
    (0..CONFIGS)
        .map(|_| {
            let l = model.limits();
            let q = SVector::from_fn(|i, _| rng.uniform(l[i].lower, l[i].upper));
            let qd = SVector::from_fn(|i, _| rng.uniform(-l[i].velocity, l[i].velocity));
            let qdd = SVector::from_fn(|_, _| rng.uniform(-5.0, 5.0));
            let tau = *rnea(model, &mut data, &q, &qd, &qdd);
            let j = *ee_jacobian(model, &mut data, &q);
            Config { q, qd, qdd, tau, j }
        })
        .collect()
}

/// Benchmarks `f` over the configurations, one configuration per call.
fn cycle(c: &mut Criterion, name: &str, cfgs: &[Config], mut f: impl FnMut(&Config)) {
    c.bench_function(name, |b| {
        let mut k = 0;
        b.iter(|| {
            k = (k + 1) % cfgs.len();
            f(black_box(&cfgs[k]));
        });
    });
}

fn benches(c: &mut Criterion) {
    let spec = panda();
    let model = Model::<N>::new(&spec).expect("the Panda chain is valid");
    let model = &model;
    let cfgs = configs(model);
    let mut data = model.make_data();
    let d = &mut data;

    cycle(c, "fk", &cfgs, |x| {
        forward_kinematics(model, d, &x.q);
        black_box(&d.o_m_ee);
    });
    cycle(c, "jacobian", &cfgs, |x| {
        black_box(ee_jacobian(model, d, &x.q));
    });
    cycle(c, "jdot_qd", &cfgs, |x| {
        black_box(ee_jdot_qd(model, d, &x.q, &x.qd));
    });
    cycle(c, "rnea", &cfgs, |x| {
        black_box(rnea(model, d, &x.q, &x.qd, &x.qdd));
    });
    cycle(c, "gravity", &cfgs, |x| {
        black_box(gravity(model, d, &x.q));
    });
    cycle(c, "nle", &cfgs, |x| {
        black_box(nonlinear_effects(model, d, &x.q, &x.qd));
    });
    cycle(c, "crba", &cfgs, |x| {
        black_box(crba(model, d, &x.q));
    });
    cycle(c, "coriolis", &cfgs, |x| {
        black_box(coriolis_matrix(model, d, &x.q, &x.qd));
    });
    cycle(c, "forward_dynamics", &cfgs, |x| {
        black_box(forward_dynamics(model, d, &x.q, &x.qd, &x.tau).ok());
    });
    let mut ops = OpSpace::<N>::default();
    cycle(c, "lambda", &cfgs, |x| {
        let m = *crba(model, d, &x.q);
        let chol = Cholesky::new(&m).expect("M is positive definite");
        black_box(ops.compute_lambda(&chol, &x.j).ok());
    });
    // N3 alone, from an operational-space workspace prepared per configuration.
    let mut prepared: Vec<OpSpace<N>> = cfgs
        .iter()
        .map(|x| {
            let m = *crba(model, d, &x.q);
            let chol = Cholesky::new(&m).expect("M is positive definite");
            let mut o = OpSpace::<N>::default();
            o.compute_lambda(&chol, &x.j).expect("Λ exists");
            o
        })
        .collect();
    c.bench_function("n3", |b| {
        let mut k = 0;
        b.iter(|| {
            k = (k + 1) % CONFIGS;
            black_box(prepared[k].compute_n3(black_box(&cfgs[k].j)));
        });
    });
    cycle(c, "n1", &cfgs, |x| {
        black_box(ops.compute_n1(&x.j));
    });
    cycle(c, "all_terms", &cfgs, |x| {
        all_terms(model, d, &x.q, &x.qd);
        black_box(&*d);
    });
    cycle(c, "all_terms_with_coriolis", &cfgs, |x| {
        all_terms_with_coriolis(model, d, &x.q, &x.qd);
        black_box(&*d);
    });
}

fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(1))
}

criterion_group! {
    name = dynamics;
    config = config();
    targets = benches
}
criterion_main!(dynamics);
