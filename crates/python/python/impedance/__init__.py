"""Cartesian impedance control of redundant, torque-controlled arms with
elastic joints (Albu-Schäffer, Ott, Frese, Hirzinger, ICRA 2003), from
Python: the rigid-body model (``Model``), robot files with flexible-joint
parameters (``Robot``), the controller (``Controller``), the simulator
(``simulate``), the paper's experiments (``reproduce``) and parameter sweeps
on one core, several processes or a Ray cluster (``sweep``).

Arrays are NumPy float64, SI units, the world frame is the URDF root,
twists and wrenches are ``[linear; angular]``, the Jacobian is
LOCAL_WORLD_ALIGNED, joint vectors are in chain order (base to tip).
Equation numbers refer to the paper.
"""

from __future__ import annotations

import os
from typing import Any, Dict, List, Optional, Sequence, Union

from . import _native
from ._errors import (
    ConfigError,
    Error,
    InternalError,
    RobotError,
    ScenarioError,
    SimulationError,
    SingularError,
)
from ._native import Controller, Model, Robot
from ._simulation import CHANNELS, Simulation
from ._sweep import grid, sweep

__version__: str = _native.__version__
MAX_DOF: int = _native.MAX_DOF

__all__ = [
    "Model",
    "Robot",
    "Controller",
    "Simulation",
    "simulate",
    "reproduce",
    "sweep",
    "grid",
    "CHANNELS",
    "MAX_DOF",
    "Error",
    "ConfigError",
    "RobotError",
    "ScenarioError",
    "SingularError",
    "SimulationError",
    "InternalError",
]

Scenario = Union[str, "os.PathLike[str]", Dict[str, Any]]


def simulate(scenario: Scenario) -> Simulation:
    """Runs a scenario to the end, as ``impedance simulate`` does.

    Args:
        scenario: a scenario file (path), TOML text, or a dict with the keys
            of a scenario file (``robot``, ``duration``, ``[initial]``,
            ``[controller]``, ``[[trajectory]]``, ``[log]``, ...; see the
            README). TOML text and dicts resolve their ``robot`` against the
            current directory.

    Returns:
        A ``Simulation``: one array per logged channel (``t``, ``q``,
        ``qd``, ``theta``, ``tau``, ``tau_d``, ``x``, ``x_d``, ``e_x``,
        ``diagnostics``, ...), the column names with units, and the summary
        (``summary.json``) as a dict.

    Raises:
        ScenarioError: a key or value the scenario cannot have (with
            ``key`` and ``file``).
        SimulationError: the run failed on the way (``error.result`` holds
            the log up to the failure).
    """
    result = Simulation(_native.simulate_raw(scenario))
    if result.error is not None:
        err = SimulationError(result.error, None, result.summary.get("scenario_file"))
        err.result = result  # type: ignore[attr-defined]
        raise err
    return result


def reproduce(
    out: Union[str, "os.PathLike[str]", None] = None,
    names: Optional[Sequence[str]] = None,
    *,
    scenarios: Union[str, "os.PathLike[str]", None] = None,
    sweep: Optional[str] = None,
) -> Any:
    """Runs the paper's experiments (Figs. 3-7), as ``impedance reproduce``.

    Args:
        out: output directory (default ``out``): CSVs, figures,
            ``metrics.json`` and ``report.md``.
        names: experiments to run (scenario stems such as ``"nullspace"``,
            ``"damping-factorization-0.7"``); default all.
        scenarios: the folder of the paper's scenario files (default
            ``scenarios/paper``, relative to the current directory).
        sweep: ``"stiffness"`` runs ``reproduce --sweep stiffness`` instead.

    Returns:
        The contents of ``metrics.json`` as a dict (with ``sweep``, the
        list of sweep points).
    """
    return _native.reproduce_raw(
        os.fspath(out if out is not None else "out"),
        os.fspath(scenarios if scenarios is not None else os.path.join("scenarios", "paper")),
        list(names) if names is not None else None,
        sweep,
    )
