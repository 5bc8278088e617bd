"""impedance.sweep: the serial, process and Ray backends give the same
numbers; the step metrics equal those of `impedance reproduce --sweep
stiffness` on the same points; overrides and their errors."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import pytest

import impedance

from conftest import DATA, ROOT

STEP = DATA / "step.toml"
GRID = {
    "controller.stiffness.translational": [[k] * 3 for k in (1000.0, 2000.0, 4000.0, 8000.0)],
    "controller.damping.design": ["factorization", "double_diagonalization"],
    "controller.damping.xi": [[0.5] * 6, [0.9] * 6],
}


def without_runtime(results):
    return [{k: v for k, v in r.items() if k != "runtime_s"} for r in results]


@pytest.fixture(scope="module")
def serial():
    return impedance.sweep(STEP, GRID)


def test_a_grid_is_every_combination(serial):
    points = impedance.grid(GRID)
    assert len(points) == len(serial) == 16
    assert points[1] == {
        "controller.stiffness.translational": [1000.0] * 3,
        "controller.damping.design": "factorization",
        "controller.damping.xi": [0.9] * 6,
    }
    for i, r in enumerate(serial):
        assert r["index"] == i and r["overrides"] == points[i]
        assert r["status"] == "completed"
        assert len(r["steps"]) == 1 and r["steps"][0]["axis"] == "x"
        s = r["steps"][0]
        assert r["overshoot_pct"] == s["overshoot_pct"] and r["xi_estimated"] == s["xi_estimated"]
        assert r["max_torque_nm"] > 0.0 and r["runtime_s"] > 0.0
    # A lower ratio overshoots more: ξ = 0.5 against 0.9, same design and stiffness.
    for lo, hi in zip(serial[0::2], serial[1::2]):
        assert lo["overshoot_pct"] > hi["overshoot_pct"]


def test_processes_give_the_serial_numbers(serial):
    results = impedance.sweep(STEP, GRID, backend="processes", workers=2)
    assert without_runtime(results) == without_runtime(serial)


def test_ray_with_two_cpus_gives_the_serial_numbers(serial):
    ray = pytest.importorskip("ray")
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        start = time.perf_counter()
        results = impedance.sweep(STEP, GRID, backend="ray")
        elapsed = time.perf_counter() - start
    finally:
        ray.shutdown()
    print(f"16 runs on a local Ray with 2 CPUs: {elapsed:.1f} s")
    assert without_runtime(results) == without_runtime(serial)


def test_the_step_metrics_are_those_of_reproduce_sweep_stiffness(impedance_bin, tmp_path, in_root):
    subprocess.run(
        [str(impedance_bin), "reproduce", "--sweep", "stiffness", "--out", str(tmp_path)],
        check=True,
        capture_output=True,
    )
    cli = json.loads((tmp_path / "sweep-stiffness.json").read_text())
    designs = ["factorization", "double_diagonalization"]
    stiffness = sorted({p["stiffness_n_per_m"] for p in cli})
    assert len(stiffness) == 5
    results = impedance.sweep(
        ROOT / "scenarios/paper/damping-factorization-0.3-1.0-0.3.toml",
        {
            "plant.friction_scale": [0.0],
            "controller.damping.design": designs,
            "controller.stiffness.translational": [[k] * 3 for k in stiffness],
        },
    )
    assert len(results) == 10
    compared = 0
    for p in cli:
        (r,) = [
            r
            for r in results
            if r["overrides"]["controller.damping.design"] == p["design"]
            and r["overrides"]["controller.stiffness.translational"][0] == p["stiffness_n_per_m"]
        ]
        (step,) = [s for s in r["steps"] if s["axis"] == p["axis"]]
        assert step["xi_estimated"] == p["xi_step"], p
        assert step["overshoot_pct"] == p["overshoot_pct"], p
        compared += 1
    assert compared == len(cli) == 30


def test_override_errors_are_raised_before_anything_runs():
    with pytest.raises(impedance.ScenarioError) as e:
        impedance.sweep(STEP, [{"controller.damping.zeta": 1.0}])
    assert e.value.key == "controller.damping.zeta"
    with pytest.raises(impedance.ScenarioError) as e:
        impedance.sweep(STEP, [{}, {"duration.x": 1.0}])
    assert e.value.key == "duration"
    with pytest.raises(impedance.ScenarioError) as e:
        impedance.sweep(STEP, [{"controller": {"damping": {"xi": [2.0] * 6}}}])
    assert e.value.key == "controller.damping.xi[0]", str(e.value)
    with pytest.raises(ValueError, match="`backend`"):
        impedance.sweep(STEP, [{}], backend="threads")


def test_ray_missing_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)
    with pytest.raises(ImportError, match=r"impedance\[ray\]"):
        impedance.sweep(STEP, [{}], backend="ray")


def test_nested_and_dotted_overrides_are_the_same():
    a = impedance.sweep(STEP, [{"controller": {"stiffness": {"translational": [2000.0] * 3}}}])
    b = impedance.sweep(STEP, [{"controller.stiffness.translational": [2000.0] * 3}])
    assert without_runtime(a)[0]["steps"] == without_runtime(b)[0]["steps"]
