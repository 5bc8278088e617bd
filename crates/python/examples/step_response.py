"""A 5 cm step of the Panda's end effector under Cartesian impedance control.

The flexible-joint simulator runs the Panda (robots/panda/panda.toml) with
the passive impedance law (19)-(20), the null-space projection N3 (18) and
double-diagonalization damping (28) at ξ = 0.7, and the script plots the
step response (matplotlib, not needed by the package itself).

    python crates/python/examples/step_response.py [--out step_response.png]

Run it from the repository's root (the robot file's path is relative to it).
"""

import argparse

import impedance

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", default="step_response.png", help="the figure to write")
args = parser.parse_args()

scenario = {
    "robot": "robots/panda/panda.toml",  # URDF + flexible-joint parameters
    "duration": 2.0,  # s
    "integrator": {"method": "rk4", "rate": 9000},  # plant steps per second
    "controller": {
        "type": "impedance",
        "law": "passive",
        "projection": "n3",
        "stiffness": {"translational": [2000.0] * 3, "rotational": [200.0] * 3},  # N/m, N·m/rad
        "damping": {"design": "double_diagonalization", "xi": [0.7] * 6},
    },
    "trajectory": [
        {"type": "hold", "duration": 0.5},
        {"type": "step", "duration": 1.5, "offset": [0.05, 0.0, 0.0]},  # m, from the start pose
    ],
    "log": {"channels": ["x", "x_d", "tau_d"]},
}
run = impedance.simulate(scenario)
print(run)
print(f"largest |tau_d|: {abs(run.tau_d).max():.1f} N·m")

import matplotlib.pyplot as plt  # noqa: E402  (only the figure needs it)

plt.plot(run.t, 1000 * (run.x[:, 0] - run.x[0, 0]), label="x")
plt.plot(run.t, 1000 * (run.x_d[:, 0] - run.x[0, 0]), "--", label="setpoint")
plt.xlabel("t [s]")
plt.ylabel("x − x(0) [mm]")
plt.title("Panda, passive law, N3, ξ = 0.7")
plt.legend()
plt.savefig(args.out, dpi=120)
print(f"wrote {args.out}")
