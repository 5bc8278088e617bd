"""impedance.Controller against the typed Rust controller bit for bit on a
recorded input sequence (the Rust example `controller_trace`), and its
options, online changes and every error path."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

import impedance

from conftest import DATA, ROOT

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - the pinned test environment has Python 3.11+
    tomllib = None

LWR = ROOT / "robots/lwr/lwr.toml"
CONFIG = {
    "law": "passive",
    "projection": "n3",
    "stiffness": {"translational": [4000.0] * 3, "rotational": [300.0] * 3},
    "damping": {"design": "double_diagonalization", "xi": [0.3, 1.0, 0.3, 0.7, 0.7, 0.7]},
    "nullspace": {"stiffness": 10.0, "damping": 1.0},
}


@pytest.mark.skipif(tomllib is None, reason="reading the trace input needs tomllib (Python 3.11+)")
def test_update_is_the_rust_controller_bit_for_bit(controller_trace):
    doc = tomllib.loads((DATA / "controller_trace.toml").read_text())
    robot = impedance.Robot((DATA / doc["robot"]).resolve())
    c = impedance.Controller(robot, doc["config"])
    sp = doc["setpoint"]
    c.set_setpoint(sp["position"], np.reshape(sp["rotation"], (3, 3)))
    c.reset(doc["q0"])
    out = np.empty(7)
    assert len(controller_trace) == len(doc["cycles"]) == 300
    for k, cycle in enumerate(doc["cycles"]):
        event = cycle.get("event", {})
        if "stiffness" in event:
            c.set_stiffness(event["stiffness"])
        elif "xi" in event:
            c.set_damping(xi=event["xi"])
        elif "design" in event:
            c.set_damping(design=event["design"])
        elif "projection" in event:
            c.set_projection(event["projection"])
        elif "setpoint" in event:
            c.set_setpoint(event["setpoint"]["position"], np.reshape(event["setpoint"]["rotation"], (3, 3)))
        # Alternate between a new array and out=.
        kwargs = {"out": out} if k % 2 else {}
        tau_d = c.update(np.array(cycle["q"]), np.array(cycle["qd"]), wrench=cycle.get("wrench"), t=cycle["t"], **kwargs)
        assert tau_d.tolist() == controller_trace[k], f"cycle {k}"
    assert c.diagnostics["projection[1=N1,2=N2,3=N3]"] == 1.0


@pytest.fixture()
def robot():
    return impedance.Robot(LWR)


def test_the_three_forms_of_a_configuration_build_the_same_controller(robot, tmp_path):
    text = """law = "passive"
projection = "n3"
[stiffness]
translational = [4000.0, 4000.0, 4000.0]
rotational = [300.0, 300.0, 300.0]
[damping]
design = "double_diagonalization"
xi = [0.3, 1.0, 0.3, 0.7, 0.7, 0.7]
[nullspace]
stiffness = 10.0
damping = 1.0
"""
    path = tmp_path / "c.toml"
    path.write_text(text)
    q = robot.q0 + 0.01
    results = []
    for config in (CONFIG, text, path, str(path)):
        c = impedance.Controller(robot, config)
        c.reset(robot.q0)
        results.append(c.update(q, np.full(7, 0.1)).tolist())
    assert all(r == results[0] for r in results)


def test_properties_setpoint_hold_and_time_stamps(robot):
    c = impedance.Controller(robot, dict(CONFIG, period=0.002))
    assert (c.dof, c.type, c.period) == (7, "impedance", 0.002)
    model = robot.model
    p0, r0 = model.ee_pose(robot.q0)
    p, r = c.setpoint
    assert np.array_equal(p, p0) and np.array_equal(r, r0)
    q = robot.q0 + 0.05
    c.hold(q)
    assert np.array_equal(c.setpoint[0], model.ee_pose(q)[0])
    # Without t the cycles advance by the period: the same as stamping them.
    a = impedance.Controller(robot, dict(CONFIG, period=0.002))
    b = impedance.Controller(robot, dict(CONFIG, period=0.002))
    for ctl in (a, b):
        ctl.hold(robot.q0)
        ctl.set_setpoint(p0 + [0.02, 0, 0], r0)
        ctl.reset(robot.q0)
    for k in range(20):
        qk = robot.q0 + 0.001 * k
        assert a.update(qk, np.zeros(7)).tolist() == b.update(qk, np.zeros(7), t=0.002 * k).tolist()


def test_out_returns_the_caller_s_array(robot):
    c = impedance.Controller(robot, CONFIG)
    c.reset(robot.q0)
    out = np.zeros(7)
    r = c.update(robot.q0 + 0.01, np.zeros(7), out=out, t=0.0)
    assert r is out and np.any(out != 0.0)
    c2 = impedance.Controller(robot, CONFIG)
    c2.reset(robot.q0)
    assert np.array_equal(c2.update(robot.q0 + 0.01, np.zeros(7), t=0.0), out)


def test_a_model_alone_gives_the_rigid_body_controller():
    m = impedance.Model.from_urdf(ROOT / "robots/lwr/lwr.urdf", "lwr_tcp")
    robot = impedance.Robot(LWR)
    rigid = impedance.Controller(m, CONFIG)
    no_b = impedance.Controller(robot, dict(CONFIG, reduced_inertia={"motor_inertia": 0.0}))
    with_b = impedance.Controller(robot, CONFIG)
    for c in (rigid, no_b, with_b):
        c.hold(robot.q0)
        c.set_setpoint(c.setpoint[0] + [0.0, 0.0, 0.02], c.setpoint[1])
        c.reset(robot.q0)
    q, qd = robot.q0 + 0.01, np.full(7, 0.2)
    a, b, w = (c.update(q, qd, t=0.0) for c in (rigid, no_b, with_b))
    assert a.tolist() == b.tolist()
    assert a.tolist() != w.tolist()


def test_gravity_pd_and_diagnostics(robot):
    c = impedance.Controller(robot, {"type": "gravity_pd"})
    assert c.type == "gravity_pd"
    c.hold(robot.q0)
    tau = c.update(robot.q0, np.zeros(7))
    g = robot.model.gravity(robot.q0)
    np.testing.assert_allclose(tau, g, atol=1e-9)
    d = impedance.Controller(robot, CONFIG)
    d.reset(robot.q0)
    d.update(robot.q0, np.zeros(7))
    diag = d.diagnostics
    assert diag["fallback"] is False
    assert "sigma_min_J[-]" in diag and all(isinstance(v, (float, bool)) for v in diag.values())


def test_non_finite_inputs_give_a_finite_flagged_torque(robot):
    c = impedance.Controller(robot, CONFIG)
    c.reset(robot.q0)
    q = robot.q0.copy()
    q[2] = math.nan
    tau = c.update(q, np.zeros(7))
    assert np.all(np.isfinite(tau))
    assert c.diagnostics["fallback"] is True
    tau = c.update(robot.q0, np.full(7, math.inf))
    assert np.all(np.isfinite(tau))


def test_inputs_of_any_layout(robot):
    c = impedance.Controller(robot, CONFIG)
    c2 = impedance.Controller(robot, CONFIG)
    for x in (c, c2):
        x.reset(robot.q0)
    wide = np.zeros(14)
    wide[::2] = robot.q0 + 0.01
    a = c.update(wide[::2], [0.0] * 7, t=0.0)
    b = c2.update(np.ascontiguousarray(wide[::2]), np.zeros(7), t=0.0)
    assert a.tolist() == b.tolist()


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda c, q: c.update(q[:6], np.zeros(7)), "`q`: expected shape (7,), got (6,)"),
        (lambda c, q: c.update(q, np.zeros((7, 1))), "`qd`: expected shape (7,), got (7, 1)"),
        (lambda c, q: c.update(q, np.zeros(7), tau=np.zeros(8)), "`tau`: expected shape (7,), got (8,)"),
        (lambda c, q: c.update(q, np.zeros(7), wrench=np.zeros(3)), "`wrench`: expected shape (6,), got (3,)"),
        (lambda c, q: c.update(q.astype(np.float32), np.zeros(7)), "`q`: dtype float32, float64 expected"),
        (lambda c, q: c.update(q, np.zeros(7), out=np.zeros(6)), "`out`: expected shape (7,), got (6,)"),
        (lambda c, q: c.update(q, np.zeros(7), out=np.zeros(7, np.float32)), "`out`: expected a float64 array"),
        (lambda c, q: c.update(q, np.zeros(7), out=[0.0] * 7), "`out`: expected a float64 array"),
        (lambda c, q: c.reset(q[:3]), "`q`: expected shape (7,), got (3,)"),
        (lambda c, q: c.hold("q"), "`q`: not an array of numbers"),
        (lambda c, q: c.set_setpoint(np.zeros(2), np.eye(3)), "`position`: expected shape (3,), got (2,)"),
        (lambda c, q: c.set_setpoint(np.zeros(3), np.eye(4)), "`rotation`: expected shape (3, 3), got (4, 4)"),
        (lambda c, q: c.set_setpoint(np.zeros(3), np.eye(3), twist=np.zeros(5)), "`twist`: expected shape (6,), got (5,)"),
        (lambda c, q: c.set_stiffness(np.eye(5)), "`k`: expected shape (6, 6) or (6,)"),
        (lambda c, q: c.set_damping(xi=np.zeros(3)), "`xi`: expected shape (6,), got (3,)"),
    ],
)
def test_wrong_shapes_and_dtypes_name_the_argument(robot, call, message):
    c = impedance.Controller(robot, CONFIG)
    c.reset(robot.q0)
    with pytest.raises(ValueError) as e:
        call(c, robot.q0.copy())
    assert message in str(e.value)
    assert not isinstance(e.value, impedance.Error), "shape errors are plain ValueErrors"


@pytest.mark.parametrize(
    "config, key",
    [
        ({"damping": {"zeta": 1.0}}, "damping.zeta"),
        (dict(CONFIG, bogus=1), "bogus"),
        (dict(CONFIG, law=3), "law"),
        (dict(CONFIG, law="fast"), "law"),
        (dict(CONFIG, damping={"design": "factorization", "xi": [1.5, 0.7, 0.7, 0.7, 0.7, 0.7]}), "damping.xi[0]"),
        (dict(CONFIG, stiffness={"translational": [1.0, 2.0], "rotational": [1.0] * 3}), "stiffness.translational"),
        (dict(CONFIG, stiffness={"translational": [math.nan] * 3, "rotational": [1.0] * 3}), "stiffness.translational"),
        ("law = 'passive'\n[damping]\nzeta = 1\n", "damping.zeta"),
    ],
)
def test_configuration_errors_carry_the_key(robot, config, key):
    with pytest.raises(impedance.ConfigError) as e:
        impedance.Controller(robot, config)
    assert e.value.key == key, str(e.value)
    assert isinstance(e.value, ValueError)


def test_other_configuration_errors(robot, tmp_path):
    with pytest.raises(impedance.ConfigError, match="line 1") as e:
        impedance.Controller(robot, "law = = 3")
    assert e.value.key is None
    with pytest.raises(impedance.ConfigError, match="nosuch.toml") as e:
        impedance.Controller(robot, str(tmp_path / "nosuch.toml"))
    assert e.value.file.endswith("nosuch.toml")
    with pytest.raises(TypeError, match="`config`"):
        impedance.Controller(robot, 3)
    with pytest.raises(TypeError, match="`model`"):
        impedance.Controller("robot", CONFIG)
    with pytest.raises(TypeError, match="`a`"):
        impedance.Controller(robot, {"a": object()})
    with pytest.raises(TypeError, match="keys must be strings"):
        impedance.Controller(robot, {1: 2})
    c = impedance.Controller(robot, CONFIG)
    with pytest.raises(impedance.ConfigError, match="damping.xi") as e:
        c.set_damping(xi=[-1.0] * 6)
    with pytest.raises(impedance.ConfigError) as e:
        c.set_projection("n4")
    assert e.value.key == "projection"
    with pytest.raises(impedance.ConfigError) as e:
        c.set_damping(design="critical")
    assert e.value.key == "damping.design"
    with pytest.raises(impedance.ConfigError):
        c.set_stiffness(-np.eye(6))


def test_robot_file_errors_carry_the_key(tmp_path):
    text = LWR.read_text().replace("stiffness = [", "stiffness = [-1.0, ", 1)
    bad = tmp_path / "lwr.toml"
    bad.write_text(text.replace('urdf = "lwr.urdf"', f'urdf = "{(ROOT / "robots/lwr/lwr.urdf").as_posix()}"'))
    with pytest.raises(impedance.RobotError) as e:
        impedance.Robot(bad)
    assert e.value.key is not None and e.value.key.startswith("joints.stiffness"), str(e.value)
    assert e.value.file == str(bad)
    with pytest.raises(impedance.RobotError, match="nosuch"):
        impedance.Robot(tmp_path / "nosuch.toml")


def test_robot_parameters_are_the_robot_file_s(robot):
    doc = tomllib.loads(LWR.read_text()) if tomllib else None
    params = robot.parameters
    assert set(params) >= {"motor_inertia", "stiffness", "k_t", "k_s", "tau_max", "friction_smoothing"}
    if doc:
        assert params["stiffness"].tolist() == [float(x) for x in doc["joints"]["stiffness"]]
        assert params["k_t"].tolist() == [float(x) for x in doc["torque_loop"]["k_t"]]
        np.testing.assert_allclose(robot.q0, np.radians(doc["initial"]["q_deg"]), rtol=0, atol=1e-15)
    assert robot.dof == 7 and robot.name == "lwr"
    assert robot.urdf.name == "lwr.urdf"


def test_help_is_enough_to_use_it():
    doc = impedance.Controller.update.__doc__
    for needle in ("(19)", "N·m", "rad/s", "LOCAL_WORLD_ALIGNED", "out", "wrench", "t:"):
        assert needle in doc, needle
    sig = impedance.Controller.update.__text_signature__
    assert "tau=None" in sig and "out=None" in sig
    assert "LOCAL_WORLD_ALIGNED" in impedance.Model.jacobian.__doc__
    assert "(12)" in impedance.Model.op_space_inertia.__doc__
