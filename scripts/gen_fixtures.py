#!/usr/bin/env python3
"""Generate rigid-body dynamics reference fixtures with Pinocchio.

For one URDF and one end-effector frame, the script builds the kinematic chain
from the URDF root to the frame, locks every other joint, samples (or reads)
joint-space states and writes, for each state, the joint-space dynamics,
kinematics and operational-space quantities as JSON. The exact definition of
every field is written into the output file itself (key "conventions").

Every case passes a set of internal consistency checks before anything is
written; if one fails, the script stops with an error and writes nothing.

Example:
    python3 scripts/gen_fixtures.py --urdf robots/panda/panda.urdf \\
        --ee panda_hand_tcp --seed 1001 --n-cases 50 --out fixtures/panda.json
"""

import argparse
import hashlib
import json
import math
import os
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

GRAVITY = [0.0, 0.0, -9.81]
QD_MAX = 1.5
QDD_MAX = 3.0
TAU_FRAC = 0.25
EFFORT_FALLBACK = 100.0
NEAR_SINGULAR_TARGETS = [0.01, 0.001]
RANK_RTOL = 1e-10
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class CheckFailed(RuntimeError):
    pass


# --------------------------------------------------------------------------
# URDF side information (things pinocchio does not keep: joint types, mimic)
# --------------------------------------------------------------------------

def parse_urdf_joints(path):
    root = ET.parse(path).getroot()
    if root.tag != "robot":
        raise SystemExit(f"{path}: root element is <{root.tag}>, not <robot>")
    joints = {}
    for j in root.findall("joint"):
        info = {"type": j.get("type")}
        mim = j.find("mimic")
        if mim is not None:
            info["mimic"] = {
                "joint": mim.get("joint"),
                "multiplier": float(mim.get("multiplier", "1")),
                "offset": float(mim.get("offset", "0")),
            }
        joints[j.get("name")] = info
    return root.get("name"), joints


# --------------------------------------------------------------------------
# model building
# --------------------------------------------------------------------------

def find_frame(model, name):
    """Frame id of `name`, preferring the link (BODY) frame."""
    for i, f in enumerate(model.frames):
        if f.name == name and f.type == pin.FrameType.BODY:
            return i
    for i, f in enumerate(model.frames):
        if f.name == name:
            return i
    raise SystemExit(f"frame '{name}' not found in the model")


def joint_kind(model, jid):
    """'continuous', 'prismatic' or 'revolute' for a 1-DOF pinocchio joint."""
    j = model.joints[jid]
    nq, nv = j.nq, j.nv
    short = j.shortname()
    if nv != 1:
        raise SystemExit(
            f"joint '{model.names[jid]}' ({short}) has {nv} DOF; only 1-DOF joints are supported")
    if nq == 2:
        return "continuous"
    if "Prismatic" in short or short in ("JointModelPX", "JointModelPY", "JointModelPZ"):
        return "prismatic"
    if "Revolute" in short or short in ("JointModelRX", "JointModelRY", "JointModelRZ"):
        return "revolute"
    raise SystemExit(f"joint '{model.names[jid]}' has an unsupported type {short}")


def frame_jacobian(model, data, qpin, fid):
    """6 x nv frame Jacobian, LOCAL_WORLD_ALIGNED (2-D even when nv = 1)."""
    J = pin.computeFrameJacobian(model, data, qpin, fid, LWA)
    return np.array(J, dtype=float).reshape(6, model.nv)


def mass_matrix(model, data, qpin):
    """crba with the upper triangle mirrored: exactly symmetric."""
    M = np.array(pin.crba(model, data, qpin), dtype=float).reshape(model.nv, model.nv)
    return np.triu(M) + np.triu(M, 1).T


def set_joint(model, qpin, jid, value):
    iq = model.idx_qs[jid]
    if model.joints[jid].nq == 2:
        qpin[iq] = math.cos(value)
        qpin[iq + 1] = math.sin(value)
    else:
        qpin[iq] = value


class Robot:
    """The reduced (chain-only) pinocchio model plus the full one, for checks."""

    def __init__(self, urdf_path, ee_name, locks):
        self.urdf_path = urdf_path
        self.robot_name, self.urdf_joints = parse_urdf_joints(urdf_path)
        # mimic=False: a <mimic> joint is an ordinary independent joint here. Off the
        # chain it is locked like any other joint (following its master, see below).
        full = pin.buildModelFromUrdf(urdf_path, mimic=False)
        full.gravity = pin.Motion(np.array(GRAVITY), np.zeros(3))
        self.full = full
        self.full_data = full.createData()

        names = list(full.names)
        for n in locks:
            if n not in names or n == "universe":
                raise SystemExit(f"--lock {n}: no such (non-fixed) joint in the URDF")

        ee_full = find_frame(full, ee_name)
        jid = full.frames[ee_full].parentJoint
        chain = []
        while jid != 0:
            chain.append(jid)
            jid = full.parents[jid]
        chain.reverse()
        chain = [j for j in chain if names[j] not in locks]
        if not chain:
            raise SystemExit("the chain to the end-effector frame has no free joint")
        for j in chain:
            joint_kind(full, j)
        self.chain_full = chain
        chain_set = set(chain)

        # Locked joints, in pinocchio (depth-first URDF) order. A locked joint
        # takes its --lock value, else 0; a locked <mimic> joint without a
        # value of its own follows its locked master (multiplier * master +
        # offset), as the mimic relation demands.
        locked_ids = [j for j in range(1, full.njoints) if j not in chain_set]
        values = {}
        notes = []
        for j in locked_ids:
            n = names[j]
            if full.joints[j].nv != 1:
                raise SystemExit(f"joint '{n}' has {full.joints[j].nv} DOF; only 1-DOF joints are supported")
            if n in locks:
                values[n] = locks[n]
            elif not self.urdf_joints.get(n, {}).get("mimic"):
                values[n] = 0.0
        for _ in range(len(locked_ids)):
            for j in locked_ids:
                n = names[j]
                if n in values:
                    continue
                mim = self.urdf_joints.get(n, {}).get("mimic")
                if mim and mim["joint"] in values:
                    values[n] = mim["multiplier"] * values[mim["joint"]] + mim["offset"]
                    notes.append(f"{n} = {mim['multiplier']!r} * {mim['joint']} + {mim['offset']!r} (mimic)")
        for j in locked_ids:
            n = names[j]
            if n not in values:
                mim = self.urdf_joints.get(n, {}).get("mimic")
                print(f"warning: mimic joint {n} follows chain joint {mim['joint']}; "
                      f"it is locked at 0 instead", file=sys.stderr)
                values[n] = 0.0
        self.locked = [(names[j], float(values[names[j]])) for j in locked_ids]
        self.lock_notes = notes

        qref = pin.neutral(full)
        for j in locked_ids:
            set_joint(full, qref, j, values[names[j]])
        self.qref_full = qref
        model = pin.buildReducedModel(full, locked_ids, qref) if locked_ids else pin.Model(full)
        model.gravity = pin.Motion(np.array(GRAVITY), np.zeros(3))
        self.model = model
        self.data = model.createData()
        self.n = model.nv
        self.joint_names = list(model.names)[1:]
        if self.joint_names != [names[j] for j in chain]:
            raise CheckFailed("reduced model joints differ from the chain: "
                              f"{self.joint_names} vs {[names[j] for j in chain]}")
        self.ee = find_frame(model, ee_name)
        self.ee_full = ee_full
        self.ee_name = ee_name

        # limits, per chain joint
        self.kinds = [joint_kind(model, j) for j in range(1, model.njoints)]
        self.continuous = [k == "continuous" for k in self.kinds]
        lower, upper, effort, effort_used = [], [], [], []
        self.effort_fallback = {}
        for i, j in enumerate(range(1, model.njoints)):
            iq, iv = model.idx_qs[j], model.idx_vs[j]
            if self.continuous[i]:
                lower.append(None)
                upper.append(None)
            else:
                lo, hi = float(model.lowerPositionLimit[iq]), float(model.upperPositionLimit[iq])
                if not (math.isfinite(lo) and math.isfinite(hi)) or lo >= hi:
                    raise SystemExit(f"joint '{self.joint_names[i]}' has no usable position limits "
                                     f"({lo}, {hi})")
                lower.append(lo)
                upper.append(hi)
            e = float(model.effortLimit[iv])
            if math.isfinite(e) and e > 0:
                effort.append(e)
                effort_used.append(e)
            else:
                effort.append(e if math.isfinite(e) else None)
                effort_used.append(EFFORT_FALLBACK)
                self.effort_fallback[self.joint_names[i]] = EFFORT_FALLBACK
        self.lower, self.upper = lower, upper
        self.effort, self.effort_used = effort, np.array(effort_used)

    # ---- configuration helpers -------------------------------------------
    def to_pin(self, q):
        qp = np.zeros(self.model.nq)
        for i, j in enumerate(range(1, self.model.njoints)):
            set_joint(self.model, qp, j, q[i])
        return qp

    def to_full(self, q):
        qp = self.qref_full.copy()
        for i, j in enumerate(self.chain_full):
            set_joint(self.full, qp, j, q[i])
        return qp

    def within_limits(self, q):
        for i in range(self.n):
            if self.continuous[i]:
                continue
            if not (self.lower[i] <= q[i] <= self.upper[i]):
                return False
        return True

    def bounds(self, i):
        if self.continuous[i]:
            return -math.pi, math.pi
        return self.lower[i], self.upper[i]

    def random_q(self, rng):
        return np.array([rng.uniform(*self.bounds(i)) for i in range(self.n)])

    def clip(self, q):
        out = q.copy()
        for i in range(self.n):
            if not self.continuous[i]:
                out[i] = min(max(out[i], self.lower[i]), self.upper[i])
        return out

    # ---- kinematics helpers -----------------------------------------------
    def jacobian(self, q):
        return frame_jacobian(self.model, self.data, self.to_pin(q), self.ee)

    def sigma_min(self, q):
        s = np.linalg.svd(self.jacobian(q), compute_uv=False)
        return float(s[5]) if len(s) >= 6 else 0.0

    def joint_origins(self, q):
        pin.forwardKinematics(self.model, self.data, self.to_pin(q))
        return [self.data.oMi[j].translation.copy() for j in range(1, self.model.njoints)]


# --------------------------------------------------------------------------
# special configurations
# --------------------------------------------------------------------------

def elbow_stretched_q(robot, rng):
    """Random q, then joint 4 set (within its limits) to maximise |o6 - o2|,
    the distance between the origins of the 2nd and 6th joint frames.

    A grid search brackets the maximum; it is then refined by bisection on the
    sign of the analytic derivative d|o6 - o2|^2/dq4 (joint Jacobians), which
    locates a flat maximum to round-off instead of to sqrt(round-off)."""
    m, d = robot.model, robot.data
    q = robot.random_q(rng)
    lo, hi = robot.bounds(3)
    j2, j4, j6 = 2, 4, 6  # pinocchio joint ids in the reduced model
    col = m.idx_vs[j4]

    def dist(x):
        qq = q.copy()
        qq[3] = x
        o = robot.joint_origins(qq)
        return float(np.linalg.norm(o[5] - o[1]))

    def slope(x):
        qq = q.copy()
        qq[3] = x
        qp = robot.to_pin(qq)
        pin.computeJointJacobians(m, d, qp)
        r = d.oMi[j6].translation - d.oMi[j2].translation
        v = (pin.getJointJacobian(m, d, j6, LWA)[:3, col]
             - pin.getJointJacobian(m, d, j2, LWA)[:3, col])
        return float(r @ v)

    grid = np.linspace(lo, hi, 4001)
    vals = [dist(x) for x in grid]
    k = int(np.argmax(vals))
    x = grid[k]
    if 0 < k < len(grid) - 1:
        a, b = grid[k - 1], grid[k + 1]
        if slope(a) > 0 > slope(b):
            for _ in range(200):
                mid = 0.5 * (a + b)
                if mid <= a or mid >= b:
                    break
                s = slope(mid)
                if s == 0:
                    a = b = mid
                    break
                if s > 0:
                    a = mid
                else:
                    b = mid
            x = 0.5 * (a + b)
            if dist(x) < vals[k]:
                x = grid[k]
    q[3] = x
    return q


def minimise_sigma_min(robot, q0, stop_below, max_iter=2000):
    """Projected gradient descent on sigma_min(J(q)) within the joint limits."""
    q = q0.copy()
    s = robot.sigma_min(q)
    h = 1e-7
    step = 0.1
    for _ in range(max_iter):
        if s < stop_below:
            return q, s
        J = robot.jacobian(q)
        U, S, Vt = np.linalg.svd(J)
        u, v = U[:, 5], Vt[5, :]
        grad = np.zeros(robot.n)
        for k in range(robot.n):
            dq = np.zeros(robot.n)
            dq[k] = h
            dJ = (robot.jacobian(q + dq) - robot.jacobian(q - dq)) / (2 * h)
            grad[k] = u @ dJ @ v
        gn = np.linalg.norm(grad)
        if gn < 1e-12:
            break
        improved = False
        t = step
        while t > 1e-10:
            qn = robot.clip(q - t * grad / gn)
            sn = robot.sigma_min(qn)
            if sn < s:
                q, s = qn, sn
                improved = True
                step = min(2 * t, 0.5)
                break
            t *= 0.5
        if not improved:
            break
    return q, s


def near_singular_q(robot, rng, target, tries=50):
    """q with sigma_min(J) = target: minimise sigma_min from a random q_r, then
    bisect on the segment from the minimiser back to q_r."""
    for _ in range(tries):
        qr = robot.random_q(rng)
        sr = robot.sigma_min(qr)
        if sr <= target:
            continue
        qs, ss = minimise_sigma_min(robot, qr, 0.1 * target)
        if ss >= target:
            continue
        lo, hi = 0.0, 1.0  # sigma(lo) < target < sigma(hi)
        for _ in range(300):
            mid = 0.5 * (lo + hi)
            if mid <= lo or mid >= hi:
                break
            if robot.sigma_min(qs + mid * (qr - qs)) < target:
                lo = mid
            else:
                hi = mid
        cands = [qs + lo * (qr - qs), qs + hi * (qr - qs)]
        errs = [abs(robot.sigma_min(c) - target) for c in cands]
        q = cands[int(np.argmin(errs))]
        if min(errs) <= 1e-9 * target:
            return q
    return None


# --------------------------------------------------------------------------
# results
# --------------------------------------------------------------------------

def compute(robot, q, qd, qdd, tau):
    m, d, fid, n = robot.model, robot.data, robot.ee, robot.n
    qp = robot.to_pin(q)
    M = mass_matrix(m, d, qp)
    g = pin.computeGeneralizedGravity(m, d, qp).copy()
    nle = pin.nonLinearEffects(m, d, qp, qd).copy()
    C = np.array(pin.computeCoriolisMatrix(m, d, qp, qd), dtype=float).reshape(n, n)
    tau_rnea = pin.rnea(m, d, qp, qd, qdd).copy()
    qdd_aba = pin.aba(m, d, qp, qd, tau).copy()
    pin.framesForwardKinematics(m, d, qp)
    oMf = pin.SE3(d.oMf[fid])
    J = frame_jacobian(m, d, qp, fid)
    pin.forwardKinematics(m, d, qp, qd, np.zeros(n))
    acc = pin.getFrameClassicalAcceleration(m, d, fid, LWA)
    Jdot_qd = np.concatenate([acc.linear, acc.angular])

    _, S, Vt = np.linalg.svd(J, full_matrices=True)
    rank = int(np.sum(S > RANK_RTOL * S[0])) if S.size and S[0] > 0 else 0
    sigma = np.zeros(6)
    sigma[: len(S)] = S
    sigma = sigma + 0.0  # no negative zeros
    Z = Vt[rank:, :].T
    N1 = Z @ Z.T
    singular = rank < 6
    Lambda = N3 = cond = None
    if not singular:
        Minv = np.linalg.inv(M)
        A = J @ Minv @ J.T
        Lambda = np.linalg.inv(A)
        Lambda = 0.5 * (Lambda + Lambda.T)
        cond = float(np.linalg.cond(A))
        N3 = np.eye(n) - J.T @ Lambda @ J @ Minv
    return {
        "rank": rank,
        "singular": singular,
        "M": M, "g": g, "nle": nle, "C": C, "tau_rnea": tau_rnea, "qdd_aba": qdd_aba,
        "pos": oMf.translation.copy(), "rot": oMf.rotation.copy(),
        "J": J, "Jdot_qd": Jdot_qd, "Lambda": Lambda, "N1": N1, "N3": N3,
        "sigma": sigma, "cond": cond,
    }


# --------------------------------------------------------------------------
# consistency checks
# --------------------------------------------------------------------------

def _require(ok, what, case_id, detail):
    if not ok:
        raise CheckFailed(f"case {case_id}: check failed: {what} ({detail})")


def _rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b))) if b.size else 1.0))


def check_case(robot, cid, q, qd, qdd, tau, r):
    m, d, fid, n = robot.model, robot.data, robot.ee, robot.n
    qp = robot.to_pin(q)
    M, g, nle, C = r["M"], r["g"], r["nle"], r["C"]
    J, R = r["J"], r["rot"]
    tight = 1e-9   # exact identities, only round-off
    fd_tol = 1e-6  # identities checked with central finite differences
    h = 1e-6

    def plus(x, dx):
        return pin.integrate(m, x, dx)

    # M symmetric positive definite
    _require(np.array_equal(M, M.T), "M symmetric", cid, "")
    try:
        np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        raise CheckFailed(f"case {cid}: M is not positive definite")
    _require(np.min(np.linalg.eigvalsh(M)) > 0, "M positive definite", cid, "")

    # kinetic energy
    ke = pin.computeKineticEnergy(m, d, qp, qd)
    e = abs(ke - 0.5 * qd @ M @ qd) / max(1.0, abs(ke))
    _require(e < tight, "1/2 qd'M qd = kinetic energy", cid, e)

    # g = dV/dq (finite differences of the potential energy)
    gfd = np.zeros(n)
    for k in range(n):
        dq = np.zeros(n)
        dq[k] = h
        vp = pin.computePotentialEnergy(m, d, plus(qp, dq))
        vm = pin.computePotentialEnergy(m, d, plus(qp, -dq))
        gfd[k] = (vp - vm) / (2 * h)
    e = _rel(gfd, g)
    _require(e < fd_tol, "g = dV/dq", cid, e)

    # g, nle and rnea agree with their definitions
    e = _rel(pin.rnea(m, d, qp, np.zeros(n), np.zeros(n)), g)
    _require(e < tight, "g = rnea(q,0,0)", cid, e)
    e = _rel(pin.rnea(m, d, qp, qd, np.zeros(n)), nle)
    _require(e < tight, "nle = rnea(q,qd,0)", cid, e)
    e = _rel(M @ qdd + nle, r["tau_rnea"])
    _require(e < tight, "M qdd + nle = tau_rnea", cid, e)
    e = _rel(C @ qd + g, nle)
    _require(e < tight, "C qd + g = nle", cid, e)
    e = _rel(pin.aba(m, d, qp, qd, r["tau_rnea"]), qdd)
    _require(e < 1e-8, "aba(rnea(qdd)) = qdd", cid, e)
    e = _rel(M @ r["qdd_aba"] + nle, tau)
    _require(e < tight, "M qdd_aba + nle = tau", cid, e)

    # Mdot - 2C skew, and C is the Christoffel matrix (finite differences of M)
    def Mof(x):
        return mass_matrix(m, d, x)

    Mdot = (Mof(plus(qp, h * qd)) - Mof(plus(qp, -h * qd))) / (2 * h)
    S = Mdot - 2 * C
    e = float(np.max(np.abs(S + S.T))) / max(1.0, float(np.max(np.abs(C))))
    _require(e < fd_tol, "Mdot - 2C skew-symmetric", cid, e)
    dM = []
    for k in range(n):
        dq = np.zeros(n)
        dq[k] = h
        dM.append((Mof(plus(qp, dq)) - Mof(plus(qp, -dq))) / (2 * h))
    dM = np.array(dM)  # dM[k] = dM/dq_k
    Cfd = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            Cfd[i, j] = sum(0.5 * (dM[k][i, j] + dM[j][i, k] - dM[i][j, k]) * qd[k] for k in range(n))
    e = _rel(Cfd, C)
    _require(e < fd_tol, "C = Christoffel matrix", cid, e)

    # J against finite differences of the pose
    def pose(x):
        pin.framesForwardKinematics(m, d, x)
        return d.oMf[fid].translation.copy(), d.oMf[fid].rotation.copy()

    Jfd = np.zeros((6, n))
    for k in range(n):
        dq = np.zeros(n)
        dq[k] = h
        pp, Rp = pose(plus(qp, dq))
        pm, Rm = pose(plus(qp, -dq))
        Jfd[:3, k] = (pp - pm) / (2 * h)
        Jfd[3:, k] = pin.log3(Rp @ Rm.T) / (2 * h)
    e = _rel(Jfd, J)
    _require(e < fd_tol, "J = d pose / dq", cid, e)
    p0, R0 = pose(qp)
    _require(_rel(p0, r["pos"]) < tight and _rel(R0, R) < tight, "ee pose", cid, "")

    # Jdot qd against finite differences of J along qd
    def Jof(x):
        return frame_jacobian(m, d, x, fid)

    Jdfd = (Jof(plus(qp, h * qd)) - Jof(plus(qp, -h * qd))) / (2 * h) @ qd
    e = _rel(Jdfd, r["Jdot_qd"])
    _require(e < fd_tol, "Jdot qd = dJ/dt qd", cid, e)
    if not np.any(qd):
        _require(np.max(np.abs(r["Jdot_qd"])) < 1e-14, "Jdot qd = 0 when qd = 0", cid, "")
        _require(np.max(np.abs(C)) < 1e-14, "C = 0 when qd = 0", cid, "")

    # R orthonormal
    e = _rel(R.T @ R, np.eye(3))
    _require(e < tight and abs(np.linalg.det(R) - 1) < tight, "R orthonormal", cid, e)

    # N1
    N1, rank = r["N1"], r["rank"]
    smax = max(1.0, r["sigma"][0])
    _require(_rel(N1, N1.T) < tight, "N1 symmetric", cid, "")
    _require(_rel(N1 @ N1, N1) < tight, "N1 idempotent", cid, "")
    _require(np.max(np.abs(J @ N1)) / smax < 1e-8, "J N1 = 0", cid, np.max(np.abs(J @ N1)))
    _require(abs(np.trace(N1) - (n - rank)) < 1e-9, "trace N1 = n - rank", cid, np.trace(N1))

    # Lambda, N3
    if not r["singular"]:
        L, N3, cond = r["Lambda"], r["N3"], r["cond"]
        tol = max(1e-9, 1e-13 * cond)
        Minv = np.linalg.inv(M)
        A = J @ Minv @ J.T
        e = _rel(L @ A, np.eye(6))
        _require(e < tol, "Lambda (J M^-1 J') = I", cid, e)
        _require(np.min(np.linalg.eigvalsh(L)) > 0, "Lambda positive definite", cid, "")
        _require(np.array_equal(L, L.T), "Lambda symmetric", cid, "")
        sc = max(1.0, np.max(np.abs(N3)))
        e = np.max(np.abs(J @ Minv @ N3)) / (sc * max(1.0, np.max(np.abs(J @ Minv))))
        _require(e < tol, "J M^-1 N3 = 0", cid, e)
        e = np.max(np.abs(N3 @ J.T)) / (sc * smax)
        _require(e < tol, "N3 J' = 0", cid, e)
        e = _rel(N3 @ N3, N3)
        _require(e < tol, "N3 idempotent", cid, e)
    else:
        _require(r["Lambda"] is None and r["N3"] is None and r["cond"] is None,
                 "Lambda/N3/cond null when singular", cid, "")

    # reduced model == full model with the locked joints at their values
    fm, fd_ = robot.full, robot.full_data
    qf = robot.to_full(q)
    iv = [fm.idx_vs[j] for j in robot.chain_full]
    vf = np.zeros(fm.nv)
    af = np.zeros(fm.nv)
    vf[iv] = qd
    af[iv] = qdd
    Mf = mass_matrix(fm, fd_, qf)
    e = _rel(Mf[np.ix_(iv, iv)], M)
    _require(e < 1e-12, "reduced M = full M", cid, e)
    e = _rel(pin.rnea(fm, fd_, qf, vf, af)[iv], r["tau_rnea"])
    _require(e < 1e-12, "reduced rnea = full rnea", cid, e)
    pin.framesForwardKinematics(fm, fd_, qf)
    e = max(_rel(fd_.oMf[robot.ee_full].translation, r["pos"]),
            _rel(fd_.oMf[robot.ee_full].rotation, R))
    _require(e < 1e-12, "reduced ee pose = full ee pose", cid, e)
    Jf = frame_jacobian(fm, fd_, qf, robot.ee_full)
    e = _rel(Jf[:, iv], J)
    _require(e < 1e-12, "reduced J = full J", cid, e)


# --------------------------------------------------------------------------
# output
# --------------------------------------------------------------------------

def lst(x):
    if x is None:
        return None
    a = np.asarray(x, dtype=float)
    if not np.all(np.isfinite(a)):
        raise CheckFailed("non-finite value in output")
    return a.tolist()


CONVENTIONS = {
    "units": "SI throughout: metres, radians, kilograms, seconds, newtons and newton-metres "
             "(rad/s and rad/s^2 for joint rates of revolute joints, m/s and m/s^2 for prismatic ones).",
    "world_frame": "The frame of the URDF root link, which is fixed (no floating base). Every world "
                   "quantity (positions, rotations, Jacobian rows) is expressed in it.",
    "gravity": "Gravity is [0, 0, -9.81] m/s^2 in the world frame. It enters g, nle, tau_rnea, "
               "qdd_aba and tau.",
    "joint_order": "Every vector is indexed like joint_names, which lists the free joints of the "
                   "chain from the URDF root to ee_frame, base first; matrix rows and columns follow "
                   "the same order.",
    "joint_limits": "Per joint in joint_names: lower/upper position limit (rad or m), 'continuous' "
                    "flag, effort limit (N*m or N) as given in the URDF. Continuous joints have null "
                    "lower/upper.",
    "q": "One value per joint of joint_names: an angle in rad for revolute and continuous joints, a "
         "displacement in m for prismatic joints. Continuous joints are stored as a plain angle; "
         "Pinocchio's (cos, sin) parametrisation of them is internal only.",
    "within_limits": "true when every bounded joint satisfies lower <= q <= upper (continuous joints "
                     "never violate a limit).",
    "locked_joints": "Every joint of the URDF that is not in joint_names, with the value (rad or m) "
                     "it is held at. A locked joint is rigid: its child bodies are welded to the "
                     "parent at that value, so their mass and inertia count in every dynamic "
                     "quantity. Joints are locked at 0 unless a value was requested; a locked "
                     "<mimic> joint without a requested value follows its locked master joint "
                     "(multiplier * master + offset).",
    "joint_friction": "URDF <dynamics> damping and friction are not modelled, and there is no rotor "
                      "inertia (armature).",
    "matrices": "Nested lists in row-major order: X[i][j] is row i, column j.",
    "M": "Joint-space mass matrix from Pinocchio crba; the upper triangle is copied to the lower "
         "one, so M is exactly symmetric.",
    "g": "Gravity torque vector rnea(q, 0, 0): the joint torques that hold the arm still at q.",
    "nle": "Nonlinear effects rnea(q, qd, 0) = C(q, qd) qd + g(q).",
    "C": "Coriolis and centrifugal matrix as returned by Pinocchio computeCoriolisMatrix, i.e. the "
         "Christoffel form C_ij = sum_k 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) qd_k. With this "
         "choice C qd + g = nle and Mdot - 2C is skew-symmetric (other matrices give the same C qd).",
    "tau_rnea": "Inverse dynamics rnea(q, qd, qdd) = M qdd + C qd + g.",
    "tau": "Torque input of the forward-dynamics case: g(q) plus a perturbation drawn uniformly in "
           "+/- tau_frac times the effort limit of each joint (see generator).",
    "qdd_aba": "Forward dynamics aba(q, qd, tau) = M^-1 (tau - nle).",
    "ee_pose": "World pose of ee_frame: 'position' is the frame origin [x, y, z]; 'rotation' is the "
               "3x3 matrix R (row-major) whose columns are the frame axes in world coordinates, so a "
               "point p given in ee_frame sits at R p + position in the world.",
    "J": "6 x n Jacobian of ee_frame in Pinocchio's LOCAL_WORLD_ALIGNED convention. Rows 0-2 give "
         "the linear velocity of the frame origin, rows 3-5 the angular velocity, both in world "
         "axes: [v; w] = J qd with v the time derivative of position.",
    "Jdot_qd": "The drift term (dJ/dt) qd of that J, [linear(3); angular(3)]. It equals the "
               "classical acceleration of ee_frame at qdd = 0 (Pinocchio "
               "getFrameClassicalAcceleration, LOCAL_WORLD_ALIGNED), so the origin's acceleration "
               "and the angular acceleration are [d2p/dt2; dw/dt] = J qdd + Jdot_qd. The linear part "
               "is the classical acceleration of the origin, not the spatial one.",
    "sigma_J": "The 6 singular values of J in descending order (zeros appended when J has fewer "
               "than 6 columns).",
    "rank_J": "How many singular values of J exceed 1e-10 times the largest one.",
    "singular": "rank_J < 6. Lambda, N3 and cond_Lambda are then undefined and stored as null.",
    "cond_Lambda": "Condition number (2-norm) of J M^-1 J^T, equal to that of Lambda. Round-off in "
                   "Lambda and N3 grows roughly like cond_Lambda * 1e-16 (relative), so comparison "
                   "tolerances for them should grow with it.",
    "Lambda": "Task-space inertia (J M^-1 J^T)^-1, 6 x 6, made exactly symmetric as (L + L^T)/2. "
              "null when J is rank deficient.",
    "N1": "Kinematic (orthogonal) null-space projector I - pinv(J) J, computed as Z Z^T where the "
          "columns of Z are the right singular vectors of J beyond rank_J (rank threshold 1e-10 * "
          "sigma_max). It is symmetric and idempotent with J N1 = 0, and is given at singular q "
          "too, where the null space is larger.",
    "N3": "Dynamically consistent null-space projector for torques, N3 = I - J^T Lambda J M^-1, as "
          "in tau = J^T F + N3 tau0. J M^-1 N3 = 0 and N3 N3 = N3, but N3 is not symmetric; its "
          "transpose I - Jbar J, Jbar = M^-1 J^T Lambda, projects velocities. null when J is rank "
          "deficient.",
    "case_kinds": "zero: q = 0, even where that is outside the limits (for most arms J is rank "
                  "deficient or nearly so there); elbow_stretched (7-joint chains only): random q, then the 4th "
                  "joint set to the value within its limits that maximises the distance between "
                  "the origins of the 2nd and 6th joint frames (shoulder to wrist), i.e. the arm "
                  "stretched out; near_singular_<s>: q with sigma_min(J) = s, obtained by "
                  "minimising sigma_min starting from a random q and then bisecting on the segment "
                  "from the minimiser back to that random q; joint_limits: every bounded joint at "
                  "its lower or upper limit (chosen at random), continuous joints at +/-pi; static: "
                  "qd = 0; random: q ~ U(lower, upper), continuous joints U(-pi, pi).",
    "sampling": "qd ~ U(-qd_max, qd_max) (qd = 0 for 'static' cases), qdd ~ U(-qdd_max, qdd_max), "
                "tau = g(q) + U(-1, 1) * tau_frac * effort, per joint, independently.",
}


def case_record(cid, kind, robot, q, qd, qdd, tau, r):
    return {
        "id": cid,
        "kind": kind,
        "within_limits": robot.within_limits(q),
        "singular": r["singular"],
        "rank_J": r["rank"],
        "q": lst(q), "qd": lst(qd), "qdd": lst(qdd), "tau": lst(tau),
        "results": {
            "M": lst(r["M"]), "g": lst(r["g"]), "nle": lst(r["nle"]), "C": lst(r["C"]),
            "tau_rnea": lst(r["tau_rnea"]), "qdd_aba": lst(r["qdd_aba"]),
            "ee_pose": {"position": lst(r["pos"]), "rotation": lst(r["rot"])},
            "J": lst(r["J"]), "Jdot_qd": lst(r["Jdot_qd"]),
            "Lambda": lst(r["Lambda"]), "N1": lst(r["N1"]), "N3": lst(r["N3"]),
            "sigma_J": lst(r["sigma"]), "cond_Lambda": r["cond"],
        },
    }


def sample_cases(robot, rng, n_cases):
    n = robot.n
    kinds = ["zero"]
    skipped = []
    if n == 7:
        kinds.append("elbow_stretched")
    else:
        skipped.append("elbow_stretched (chain does not have 7 joints)")
    if n >= 6:
        kinds += [f"near_singular_{s}" for s in NEAR_SINGULAR_TARGETS]
    else:
        skipped += [f"near_singular_{s} (fewer than 6 joints)" for s in NEAR_SINGULAR_TARGETS]
    kinds += ["joint_limits", "static"]
    kinds = kinds[:n_cases]
    kinds += ["random"] * (n_cases - len(kinds))

    cases = []
    for kind in kinds:
        if kind == "zero":
            q = np.zeros(n)
        elif kind == "elbow_stretched":
            q = elbow_stretched_q(robot, rng)
        elif kind.startswith("near_singular_"):
            target = float(kind[len("near_singular_"):])
            q = near_singular_q(robot, rng, target)
            if q is None:
                skipped.append(f"{kind} (no configuration found)")
                print(f"warning: could not reach sigma_min = {target}; using a random case",
                      file=sys.stderr)
                kind, q = "random", robot.random_q(rng)
        elif kind == "joint_limits":
            q = np.array([
                (math.pi if rng.uniform() < 0.5 else -math.pi) if robot.continuous[i]
                else (robot.lower[i] if rng.uniform() < 0.5 else robot.upper[i])
                for i in range(n)])
        else:  # static, random
            q = robot.random_q(rng)
        qd = rng.uniform(-QD_MAX, QD_MAX, n)
        if kind == "static":
            qd = np.zeros(n)
        qdd = rng.uniform(-QDD_MAX, QDD_MAX, n)
        g = pin.computeGeneralizedGravity(robot.model, robot.data, robot.to_pin(q)).copy()
        tau = g + rng.uniform(-1.0, 1.0, n) * TAU_FRAC * robot.effort_used
        cases.append((len(cases), kind, q, qd, qdd, tau))
    return cases, skipped


def load_cases(path, robot):
    with open(path) as f:
        src = json.load(f)
    if "joint_names" in src and src["joint_names"] != robot.joint_names:
        raise SystemExit(f"{path}: joint_names {src['joint_names']} differ from the model's "
                         f"{robot.joint_names}")
    out = []
    for c in src["cases"]:
        vals = [np.array(c[k], dtype=float) for k in ("q", "qd", "qdd", "tau")]
        if any(v.shape != (robot.n,) for v in vals):
            raise SystemExit(f"{path}: case {c.get('id')} does not have {robot.n} joints")
        out.append((c["id"], c["kind"], *vals))
    return out


def rel_to_repo(path):
    a = os.path.abspath(path)
    rel = os.path.relpath(a, REPO_ROOT)
    return a if rel.startswith("..") else rel.replace(os.sep, "/")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--urdf", required=True, help="URDF file")
    ap.add_argument("--ee", required=True, help="end-effector frame (link) name")
    ap.add_argument("--lock", action="append", default=[], metavar="NAME=VALUE",
                    help="lock joint NAME at VALUE (rad or m); may be repeated. Joints off the "
                         "chain are locked at 0 unless given here.")
    ap.add_argument("--seed", type=int, default=1001)
    ap.add_argument("--n-cases", type=int, default=50)
    ap.add_argument("--cases-from", metavar="FILE",
                    help="take id, kind, q, qd, qdd and tau from this fixture instead of sampling")
    ap.add_argument("--robot", help="value of the 'robot' field (default: URDF file stem)")
    ap.add_argument("--urdf-origin", help="value of the 'urdf_origin' field: where the numbers "
                                          "of the URDF come from (default: the URDF path)")
    ap.add_argument("--out", required=True, help="output JSON file")
    args = ap.parse_args(argv)

    locks = {}
    for item in args.lock:
        if "=" not in item:
            raise SystemExit(f"--lock {item}: expected NAME=VALUE")
        name, val = item.split("=", 1)
        locks[name.strip()] = float(val)

    robot = Robot(args.urdf, args.ee, locks)
    if args.cases_from:
        cases = load_cases(args.cases_from, robot)
        skipped = []
    else:
        rng = np.random.default_rng(args.seed)
        cases, skipped = sample_cases(robot, rng, args.n_cases)

    records = []
    for cid, kind, q, qd, qdd, tau in cases:
        r = compute(robot, q, qd, qdd, tau)
        check_case(robot, cid, q, qd, qdd, tau, r)
        records.append(case_record(cid, kind, robot, q, qd, qdd, tau, r))

    with open(args.urdf, "rb") as f:
        sha = hashlib.sha256(f.read()).hexdigest()
    generator = {
        "seed": None if args.cases_from else args.seed,
        "n_cases": len(records),
        "near_singular_targets": NEAR_SINGULAR_TARGETS,
        "qd_max": QD_MAX,
        "qdd_max": QDD_MAX,
        "tau_frac": TAU_FRAC,
    }
    if args.cases_from:
        generator["cases_from"] = os.path.basename(args.cases_from)
    if robot.effort_fallback:
        generator["effort_fallback"] = {
            "note": "effort limit 0 or missing in the URDF: tau perturbation uses tau_frac * value",
            "joints": robot.effort_fallback}
    if robot.lock_notes:
        generator["locked_mimic"] = robot.lock_notes
    if skipped:
        generator["skipped_kinds"] = skipped

    urdf_rel = rel_to_repo(args.urdf)
    out = {
        "robot": args.robot or os.path.splitext(os.path.basename(args.urdf))[0],
        "urdf": urdf_rel,
        "urdf_sha256": sha,
        "urdf_origin": args.urdf_origin or urdf_rel,
        "urdf_robot_name": robot.robot_name,
        "ee_frame": args.ee,
        "joint_names": robot.joint_names,
        "locked_joints": [{"name": n, "value": v} for n, v in robot.locked],
        "joint_limits": {
            "lower": robot.lower,
            "upper": robot.upper,
            "continuous": robot.continuous,
            "effort": robot.effort,
        },
        "gravity": GRAVITY,
        "pinocchio_version": pin.__version__,
        "generator": generator,
        "conventions": CONVENTIONS,
        "cases": records,
    }
    text = json.dumps(out, allow_nan=False)
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        f.write(text)
        f.write("\n")
    kinds = {}
    for c in records:
        kinds[c["kind"]] = kinds.get(c["kind"], 0) + 1
    print(f"{args.out}: {len(records)} cases {kinds}, {robot.n} joints, "
          f"{len(robot.locked)} locked, all checks passed")


if __name__ == "__main__":
    try:
        main()
    except CheckFailed as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(1)
