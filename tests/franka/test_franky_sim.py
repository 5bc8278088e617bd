"""The project's client (`impedance run franka`) against an independent
Franka simulator: franky-sim 1.0.4 (MuJoCo FR3), started here on its own
loopback address.

franky-sim differs from a real FR3 in ways a client must tolerate, as
libfranka does: its Connect answer has an 8-byte body (status and version
as u16, 4 padding bytes) where the protocol has 3, so the version read from
bytes 1-2 is 2560 while the status (byte 0) is success; it leaves `O_ddP_O`
at 0 (the client takes gravity from its model, not from the state); it
clips torques instead of raising reflexes. Run with -s to see the numbers,
among them the overshoots beside the project's own simulator on the same
FR3 model in rigid mode."""

import csv
import json
import math
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import ROOT, binary

HOST = "127.0.0.27"
CONFIG = ROOT / "controllers" / "fr3-impedance.toml"
STEPS = ROOT / "scenarios" / "franka" / "steps.toml"
ROBOT = ROOT / "robots" / "fr3" / "fr3.toml"
STEP = 0.04  # m


@pytest.fixture(scope="module")
def franky():
    """franky-sim (MuJoCo, no window) bound to HOST only."""
    exe = Path(sys.executable).parent / "franky-sim"
    if not exe.is_file():
        pytest.fail(f"{exe} not found: install tests/franka/requirements.txt (run.sh does)")
    env = dict(os.environ, PYTHONUNBUFFERED="1", MUJOCO_GL="disable")
    proc = subprocess.Popen([str(exe), "-s", "mujoco", "--hostname", HOST],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    seen = []
    deadline = time.time() + 90
    while time.time() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        seen.append(line)
        if "Connect to the server" in line:
            break
    if not seen or "Connect to the server" not in seen[-1]:
        proc.kill()
        pytest.fail(f"franky-sim did not start: {''.join(seen)}")
    yield proc
    proc.terminate()
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout=10)


def config_for_a_shared_machine(tmp_path):
    """The shipped controller file with a watchdog that tolerates a Python
    simulator's pauses on a loaded machine (1 s without a state, not 0.1 s)."""
    text = CONFIG.read_text().replace("[franka]\n", "[franka]\nstop_after_ms = 1000.0\n", 1)
    p = tmp_path / "impedance.toml"
    p.write_text(text)
    return p


def run_client(tmp_path, *args, timeout=120):
    out = tmp_path / "log"
    r = subprocess.run([binary(), "run", "franka", "--host", HOST,
                        "--config", str(config_for_a_shared_machine(tmp_path)),
                        "--log", str(out), *args],
                       capture_output=True, text=True, timeout=timeout)
    summary = json.loads((out / "summary.json").read_text())
    return r, summary, out


def read_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    # Names holding commas (the diagnostics') are quoted in the header.
    header = rows[0]
    return header, [[float(v) for v in r] for r in rows[1:]]


def cols(header, names):
    return [header.index(n) for n in names]


def step_metrics(header, rows, segments):
    """Per step: overshoot along the step (fraction of the step), and the
    steady-state error |x - x_d| over the last 0.3 s of the segment, m."""
    t_i = header.index("t[s]")
    x_i = cols(header, ["x_x[m]", "x_y[m]", "x_z[m]"])
    d_i = cols(header, ["x_d_x[m]", "x_d_y[m]", "x_d_z[m]"])
    out = []
    for (t0, t1, axis) in segments:
        seg = [r for r in rows if t0 < r[t_i] <= t1]
        target = seg[-1][d_i[axis]]
        start = target - STEP
        peak = max(r[x_i[axis]] for r in seg)
        tail = [r for r in seg if r[t_i] > t1 - 0.3]
        sse = max(math.sqrt(sum((r[x_i[k]] - r[d_i[k]]) ** 2 for k in range(3))) for r in tail)
        out.append({"axis": "xyz"[axis], "overshoot": (peak - target) / (target - start),
                    "steady_state_error_m": sse})
    return out


def segments_of_steps():
    """(start, end, axis) of the three 40 mm steps of steps.toml."""
    import tomllib
    sc = tomllib.loads(STEPS.read_text())
    t, out = 0.0, []
    for k, seg in enumerate(sc["trajectory"]):
        t1 = t + seg["duration"]
        if seg["type"] == "step":
            out.append((t, t1, len(out)))
        t = t1
    return out


def test_the_client_holds_the_pose_under_gravity(franky, tmp_path):
    r, s, out = run_client(tmp_path, "--duration", "5")
    assert r.returncode == 0, r.stderr
    f = s["franka"]
    # The tolerated Connect answer.
    assert f["connect_response_bytes"] == 8 and f["robot_version"] == 2560
    header, rows = read_csv(out / "franka.csv")
    x_i = cols(header, ["x_x[m]", "x_y[m]", "x_z[m]"])
    x0 = [rows[0][i] for i in x_i]
    drift = max(math.sqrt(sum((row[i] - x0[k]) ** 2 for k, i in enumerate(x_i))) for row in rows)
    print(f"\nfranky-sim hold: drift {drift * 1e3:.3f} mm over {rows[-1][0]:.2f} s, "
          f"success rate {f['success_rate']:.4f}, motion {f['motion_result']}")
    assert rows[-1][0] >= 5.0 - 1e-3
    assert s["status"] == "completed"
    assert f["motion_result"] == "Success"
    assert drift < 1e-3


def rigid_reference(tmp_path, q_start):
    """The same steps in the project's simulator, rigid mode, on the FR3
    robot file, from franky-sim's start pose, with the controller file's
    controller (its q_n the start pose, as the client sets it)."""
    text = CONFIG.read_text()
    controller = text[text.index("[controller]"):text.index("[franka]")]
    q = ", ".join(repr(v) for v in q_start)
    controller = controller.replace("[controller.nullspace]\n", f"[controller.nullspace]\nq_n = [{q}]\n", 1)
    steps = STEPS.read_text()
    trajectory = steps[steps.index("[[trajectory]]"):steps.index("[log]")]
    sc = tmp_path / "rigid.toml"
    sc.write_text(f'''name = "rigid"
robot = "{ROBOT}"
duration = 8.0
[plant]
mode = "rigid"
[integrator]
method = "rk4"
rate = 6000
[initial]
q = [{q}]
{controller}
{trajectory}
[log]
channels = ["q", "x", "x_d", "e_x"]
''')
    out = tmp_path / "rigid"
    r = subprocess.run([binary(), "simulate", str(sc), "--out", str(out)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return read_csv(out / "rigid.csv")


def test_40_mm_steps_converge_without_a_reflex(franky, tmp_path):
    r, s, out = run_client(tmp_path, "--scenario", str(STEPS))
    assert r.returncode == 0, r.stderr
    f = s["franka"]
    assert s["status"] == "completed" and f["motion_result"] == "Success"
    header, rows = read_csv(out / "steps.csv")
    segs = segments_of_steps()
    m = step_metrics(header, rows, segs)
    q_i = cols(header, [f"q{i}[rad]" for i in range(1, 8)])
    rh, rrows = rigid_reference(tmp_path, [rows[0][i] for i in q_i])
    mr = step_metrics(rh, rrows, segs)
    print("\n40 mm steps: franky-sim (MuJoCo) | project simulator, rigid FR3")
    for a, b in zip(m, mr):
        print(f"  {a['axis']}: overshoot {100 * a['overshoot']:6.2f} % | {100 * b['overshoot']:6.2f} %, "
              f"steady-state error {1e3 * a['steady_state_error_m']:.3f} mm | "
              f"{1e3 * b['steady_state_error_m']:.3f} mm")
    print(f"  success rate {f['success_rate']:.4f}, torque-limited commands {f['torque_limited']}, "
          f"rate-limited {f['rate_limited']}")
    # franky-sim's MuJoCo FR3 has joint friction (frictionloss up to
    # 1.14 N m) that the controller, without an integral term, does not
    # compensate: at 3000 N/m the arm sticks 1-3 mm short (the rigid
    # simulation without that friction: < 0.2 mm). Bound here: 4 mm.
    for a in m:
        assert a["steady_state_error_m"] < 4e-3, a
    for b in mr:
        assert b["steady_state_error_m"] < 1e-3, b
