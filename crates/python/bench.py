"""Timings of the Python package on the Panda, and of the same control
cycle written with Pinocchio's Python bindings and NumPy when ``pin`` is
installed.

    python crates/python/bench.py [--json] [--repeats 7]

Prints (median over the repeats, ns per call):

- ``update_ns``: one ``Controller.update(q, qd, out=out)`` from Python with
  NumPy arrays, along a smooth motion sampled at 1 kHz: the passive law (19)-(20), N3 (18), double-diagonalization
  damping (28), on the rigid-body Panda model (``M̄ = M``);
- ``update_new_array_ns``: the same without ``out=`` (a new array per call);
- ``mass_matrix_ns``: one ``Model.mass_matrix(q)``;
- ``batch_mass_matrix_ns_per_item``: ``Model.mass_matrix(Q)`` for a batch of
  1000 states, per state;
- ``pinocchio_cycle_ns``: the same cycle in Pinocchio (``computeAllTerms``,
  the frame Jacobian and its time variation, the Coriolis matrix) and NumPy
  (``Λ``, ``Λ̇``, the damping by double diagonalization, the pose error,
  ``N3``), or null without ``pin``;
- ``speedup``: ``pinocchio_cycle_ns / update_ns``, or null.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import statistics
import time

import numpy as np

import impedance

ROOT = pathlib.Path(__file__).resolve().parents[2]
URDF = ROOT / "robots" / "panda" / "panda.urdf"
EE = "panda_hand_tcp"
Q0 = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
K_TRANS, K_ROT, XI = 4000.0, 300.0, 0.7
K_N, D_N = 10.0, 1.0
CONFIG = {
    "law": "passive",
    "projection": "n3",
    "stiffness": {"translational": [K_TRANS] * 3, "rotational": [K_ROT] * 3},
    "damping": {"design": "double_diagonalization", "xi": [XI] * 6},
    "nullspace": {"stiffness": K_N, "damping": D_N},
}


def per_call_ns(f, calls: int, repeats: int) -> float:
    """Median over ``repeats`` of the mean time of ``calls`` calls, ns."""
    f()
    samples = []
    for _ in range(repeats):
        start = time.perf_counter_ns()
        for _ in range(calls):
            f()
        samples.append((time.perf_counter_ns() - start) / calls)
    return statistics.median(samples)


def states(n: int = 1000):
    """A smooth motion sampled at 1 kHz, as a control loop sees it: each
    joint swings by 0.1 rad about the start pose at its own frequency."""
    t = np.arange(n)[:, None] * 1e-3
    f = 2 * np.pi * np.linspace(0.5, 1.1, 7)[None, :]
    return Q0 + 0.1 * np.sin(f * t), 0.1 * f * np.cos(f * t)


def bench_impedance(repeats: int) -> dict:
    model = impedance.Model.from_urdf(URDF, EE)
    c = impedance.Controller(model, CONFIG)
    c.hold(Q0)
    c.reset(Q0)
    Q, QD = (list(a) for a in states())
    out = np.empty(7)
    k = [0]

    def update_out():
        i = k[0] = (k[0] + 1) % 1000
        c.update(Q[i], QD[i], out=out)

    def update_new():
        i = k[0] = (k[0] + 1) % 1000
        c.update(Q[i], QD[i])

    def mass():
        i = k[0] = (k[0] + 1) % 1000
        model.mass_matrix(Q[i])

    batch, _ = states()
    return {
        "update_ns": per_call_ns(update_out, 20000, repeats),
        "update_new_array_ns": per_call_ns(update_new, 20000, repeats),
        "mass_matrix_ns": per_call_ns(mass, 20000, repeats),
        "batch_mass_matrix_ns_per_item": per_call_ns(lambda: model.mass_matrix(batch), 20, repeats) / 1000,
    }


def bench_pinocchio(repeats: int):
    try:
        import pinocchio as pin
    except ImportError:
        return None
    model = pin.buildModelFromUrdf(str(URDF))
    # The fingers are off the chain: lock them at 0, as impedance.Model does.
    locked = [model.getJointId(n) for n in ("panda_finger_joint1", "panda_finger_joint2") if model.existJointName(n)]
    if locked:
        model = pin.buildReducedModel(model, locked, pin.neutral(model))
    data = model.createData()
    fid = model.getFrameId(EE)
    n = model.nv
    pin.framesForwardKinematics(model, data, Q0)
    x_d = data.oMf[fid].copy()
    K = np.diag([K_TRANS] * 3 + [K_ROT] * 3)
    xi = np.full(6, XI)
    eye = np.eye(n)

    def cycle(q, v):
        pin.computeAllTerms(model, data, q, v)
        pin.updateFramePlacements(model, data)
        M = np.triu(data.M) + np.triu(data.M, 1).T
        J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        pin.computeJointJacobiansTimeVariation(model, data, q, v)
        Jd = pin.getFrameJacobianTimeVariation(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        C = pin.computeCoriolisMatrix(model, data, q, v)
        Minv = np.linalg.inv(M)
        Lam = np.linalg.inv(J @ Minv @ J.T)  # (12)
        MiJt = Minv @ J.T
        dLinv = Jd @ MiJt + MiJt.T @ Jd.T - MiJt.T @ (C + C.T) @ MiJt
        Lam_dot = -Lam @ dLinv @ Lam
        oMf = data.oMf[fid]
        e = np.concatenate([oMf.translation - x_d.translation, pin.log3(oMf.rotation @ x_d.rotation.T)])
        xdot = J @ v
        L = np.linalg.cholesky(Lam)  # (28): K = L Q Ω² Qᵀ Lᵀ, D = 2 L Q ξ Ω Qᵀ Lᵀ
        Li = np.linalg.inv(L)
        w2, V = np.linalg.eigh(Li @ K @ Li.T)
        D = 2.0 * (L @ V) @ np.diag(xi * np.sqrt(w2)) @ (L @ V).T
        F = -K @ e - D @ xdot + 0.5 * Lam_dot @ xdot  # (19)
        tau_n = -K_N * (q - Q0) - D_N * v  # (14)
        N3 = eye - J.T @ Lam @ J @ Minv  # (18)
        return J.T @ F + data.nle + N3 @ tau_n  # (20)

    Q, QD = (list(a) for a in states())
    k = [0]

    def step():
        i = k[0] = (k[0] + 1) % 1000
        cycle(Q[i], QD[i])

    return per_call_ns(step, 2000, repeats)


def main() -> None:
    parser = argparse.ArgumentParser(description="Timings of the impedance package (Panda).")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--repeats", type=int, default=7, help="repeats per timing (median)")
    args = parser.parse_args()
    result = bench_impedance(args.repeats)
    result["pinocchio_cycle_ns"] = bench_pinocchio(args.repeats)
    p = result["pinocchio_cycle_ns"]
    result["speedup"] = p / result["update_ns"] if p else None
    if args.json:
        print(json.dumps(result))
    else:
        for key, value in result.items():
            print(f"{key:32} {'null' if value is None else f'{value:.1f}'}")


if __name__ == "__main__":
    main()
