"""impedance.Model against Pinocchio's values in fixtures/*.json, with the
tolerances of the Rust fixture tests (relative, max|a − b| / max(1, max|b|):
1e-9; Λ and N3: max(1e-9, 1e-14 cond(Λ))); batches equal the single calls;
inputs of any layout; out=; the errors of shapes and dtypes."""

from __future__ import annotations

import json

import numpy as np
import pytest

import impedance

from conftest import ROOT

FIXTURES = sorted((ROOT / "fixtures").glob("*.json"))


def rel(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, (a.shape, b.shape)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def load(fixture: dict) -> impedance.Model:
    lock = {j["name"]: j["value"] for j in fixture["locked_joints"]}
    return impedance.Model.from_urdf(ROOT / fixture["urdf"], fixture["ee_frame"], lock=lock)


@pytest.fixture(scope="module", params=FIXTURES, ids=lambda p: p.stem)
def fixture(request) -> dict:
    return json.loads(request.param.read_text())


def test_the_chain_is_the_fixture_s(fixture):
    m = load(fixture)
    assert m.dof == len(fixture["joint_names"])
    assert m.joint_names == fixture["joint_names"]
    assert m.ee_frame == fixture["ee_frame"]
    lim = fixture["joint_limits"]
    np.testing.assert_allclose(m.limits["effort"], lim["effort"], rtol=1e-12)
    for i, cont in enumerate(lim["continuous"]):
        if cont:
            assert m.limits["lower"][i] == -np.inf and m.limits["upper"][i] == np.inf
        else:
            assert abs(m.limits["lower"][i] - lim["lower"][i]) < 1e-12
            assert abs(m.limits["upper"][i] - lim["upper"][i]) < 1e-12


def test_every_quantity_agrees_with_pinocchio(fixture):
    m = load(fixture)
    checked = 0
    for case in fixture["cases"]:
        q, qd, qdd, tau = (np.array(case[k]) for k in ("q", "qd", "qdd", "tau"))
        r = case["results"]
        assert rel(m.mass_matrix(q), r["M"]) < 1e-9
        assert rel(m.gravity(q), r["g"]) < 1e-9
        assert rel(m.nle(q, qd), r["nle"]) < 1e-9
        assert rel(m.coriolis(q, qd), r["C"]) < 1e-9
        assert rel(m.rnea(q, qd, qdd), r["tau_rnea"]) < 1e-9
        assert rel(m.aba(q, qd, tau), r["qdd_aba"]) < 1e-9
        p, rot = m.ee_pose(q)
        assert rel(p, r["ee_pose"]["position"]) < 1e-9
        assert rel(rot, r["ee_pose"]["rotation"]) < 1e-9
        assert rel(m.jacobian(q), r["J"]) < 1e-9
        assert rel(m.jdot_qd(q, qd), r["Jdot_qd"]) < 1e-9
        if not case["singular"]:
            assert rel(m.n1(q), r["N1"]) < 1e-9
        if r["Lambda"] is not None:
            tol = max(1e-9, 1e-14 * r["cond_Lambda"])
            assert rel(m.op_space_inertia(q), r["Lambda"]) < tol
            assert rel(m.n3(q), r["N3"]) < tol
        else:
            with pytest.raises(impedance.SingularError):
                m.op_space_inertia(q)
            with pytest.raises(impedance.SingularError):
                m.n3(q)
        checked += 1
    assert checked == len(fixture["cases"]) >= 20


def test_a_batch_is_the_stack_of_single_calls(fixture):
    m = load(fixture)
    cases = [c for c in fixture["cases"] if c["results"]["Lambda"] is not None]
    Q = np.array([c["q"] for c in cases])
    QD = np.array([c["qd"] for c in cases])
    QDD = np.array([c["qdd"] for c in cases])
    TAU = np.array([c["tau"] for c in cases])
    n = m.dof
    for name, args, shape in [
        ("mass_matrix", (Q,), (n, n)),
        ("gravity", (Q,), (n,)),
        ("nle", (Q, QD), (n,)),
        ("coriolis", (Q, QD), (n, n)),
        ("rnea", (Q, QD, QDD), (n,)),
        ("aba", (Q, QD, TAU), (n,)),
        ("jacobian", (Q,), (6, n)),
        ("jdot_qd", (Q, QD), (6,)),
        ("op_space_inertia", (Q,), (6, 6)),
        ("n1", (Q,), (n, n)),
        ("n3", (Q,), (n, n)),
    ]:
        f = getattr(m, name)
        batch = f(*args)
        assert batch.shape == (len(cases), *shape), name
        for i in range(len(cases)):
            assert np.array_equal(batch[i], f(*(a[i] for a in args))), (name, i)
        # Against Pinocchio too, row by row.
    key = {"mass_matrix": "M", "gravity": "g", "jacobian": "J"}
    for name, k in key.items():
        batch = getattr(m, name)(Q)
        for i, c in enumerate(cases):
            assert rel(batch[i], c["results"][k]) < 1e-9
    P, R = m.ee_pose(Q)
    assert P.shape == (len(cases), 3) and R.shape == (len(cases), 3, 3)
    for i, c in enumerate(cases):
        assert rel(P[i], c["results"]["ee_pose"]["position"]) < 1e-9
        assert rel(R[i], c["results"]["ee_pose"]["rotation"]) < 1e-9


@pytest.fixture(scope="module")
def panda():
    return impedance.Model.from_urdf(ROOT / "robots/panda/panda.urdf", "panda_hand_tcp")


def test_inputs_of_any_layout_and_sequences_give_the_same_numbers(panda):
    rng = np.random.default_rng(1)
    q = rng.uniform(-1, 1, 7)
    ref = panda.mass_matrix(q)
    wide = np.zeros(14)
    wide[::2] = q
    assert not wide[::2].flags.c_contiguous
    assert np.array_equal(panda.mass_matrix(wide[::2]), ref)
    assert np.array_equal(panda.mass_matrix(list(q)), ref)
    assert np.array_equal(panda.mass_matrix(tuple(q)), ref)
    Q = rng.uniform(-1, 1, (7, 5))
    fortran = Q.T  # a (5, 7) view, column-major
    assert not fortran.flags.c_contiguous
    assert np.array_equal(panda.gravity(fortran), panda.gravity(np.ascontiguousarray(fortran)))


def test_out_fills_the_caller_s_array(panda):
    q = np.linspace(-0.5, 0.5, 7)
    out = np.empty((7, 7))
    r = panda.mass_matrix(q, out=out)
    assert r is out
    assert np.array_equal(out, panda.mass_matrix(q))
    Q = np.tile(q, (4, 1))
    out = np.empty((4, 6, 7))
    assert panda.jacobian(Q, out=out) is out
    assert np.array_equal(out[2], panda.jacobian(q))
    # A non-contiguous out is filled too.
    big = np.zeros((7, 14))
    view = big[:, ::2]
    panda.coriolis(q, q, out=view)
    assert np.array_equal(view, panda.coriolis(q, q))
    assert np.all(big[:, 1::2] == 0.0)
    # So is a Fortran-order one, in its logical (row, column) order.
    f_out = np.asfortranarray(np.zeros((7, 7)))
    panda.mass_matrix(q, out=f_out)
    assert np.array_equal(f_out, panda.mass_matrix(q))


@pytest.mark.parametrize(
    "bad, message",
    [
        (np.zeros(6), "`q`: expected shape (7,) or (n, 7), got (6,)"),
        (np.zeros((2, 6)), "`q`: expected shape (7,) or (n, 7), got (2, 6)"),
        (np.zeros((2, 3, 7)), "`q`: expected shape (7,) or (n, 7), got (2, 3, 7)"),
        (np.zeros(7, dtype=np.float32), "`q`: dtype float32, float64 expected"),
        (np.zeros(7, dtype=np.int64), "`q`: dtype int64, float64 expected"),
        (np.float64(1.0), "`q`: expected shape (7,) or (n, 7), got ()"),
        ("abc", "`q`: not an array of numbers"),
        ([1.0, "x"] * 3 + [1.0], "`q`: not an array of numbers"),
    ],
)
def test_wrong_shapes_and_dtypes_are_value_errors_naming_the_argument(panda, bad, message):
    with pytest.raises(ValueError) as e:
        panda.mass_matrix(bad)
    assert message in str(e.value)


def test_out_and_batch_errors(panda):
    q = np.zeros(7)
    with pytest.raises(ValueError, match=r"`out`: expected shape \(7, 7\), got \(7,\)"):
        panda.mass_matrix(q, out=np.zeros(7))
    with pytest.raises(ValueError, match="`out`: expected a float64 array of shape"):
        panda.mass_matrix(q, out=np.zeros((7, 7), dtype=np.float32))
    ro = np.zeros((7, 7))
    ro.flags.writeable = False
    with pytest.raises(ValueError, match="`out`: .*not writeable"):
        panda.mass_matrix(q, out=ro)
    with pytest.raises(ValueError, match="`qd`: expected shape"):
        panda.nle(q, np.zeros(6))
    with pytest.raises(ValueError, match="`qd`: shape .* does not match `q`"):
        panda.nle(np.zeros((3, 7)), np.zeros(7))
    # A singular state inside a batch names its row.
    Q = np.array([np.full(7, 0.3), np.zeros(7)])
    stretched = impedance.Model.from_urdf(ROOT / "robots/lwr/lwr.urdf", "lwr_tcp")
    with pytest.raises(impedance.SingularError, match="row 1"):
        stretched.op_space_inertia(Q)


def test_urdf_errors_name_the_file():
    with pytest.raises(impedance.RobotError, match="nosuch.urdf"):
        impedance.Model.from_urdf(ROOT / "nosuch.urdf", "tool")
    with pytest.raises(impedance.RobotError, match="no_such_link"):
        impedance.Model.from_urdf(ROOT / "robots/panda/panda.urdf", "no_such_link")
    with pytest.raises(ValueError, match="lock"):
        impedance.Model.from_urdf(ROOT / "robots/panda/panda.urdf", "panda_hand_tcp", lock={"panda_finger_joint1": "x"})
