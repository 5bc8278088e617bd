"""The result of ``impedance.simulate``."""

from __future__ import annotations

from typing import Any, Dict, List, Optional, Tuple

import numpy as np

CHANNELS: Tuple[str, ...] = (
    "q",
    "qd",
    "theta",
    "theta_dot",
    "tau",
    "tau_d",
    "tau_m",
    "x",
    "x_d",
    "e_x",
    "f_ext",
    "f_meas",
    "diagnostics",
)
"""The channels a scenario's ``[log] channels`` can name."""

_DOC = {
    "q": "link positions q, rad, (rows, dof)",
    "qd": "link velocities q̇, rad/s, (rows, dof)",
    "theta": "motor positions θ (link side), rad, (rows, dof)",
    "theta_dot": "motor velocities θ̇, rad/s, (rows, dof)",
    "tau": "joint torques τ = K(θ − q) (flexible plant), N·m, (rows, dof)",
    "tau_d": "desired joint torques τ_d of the controller, N·m, (rows, dof)",
    "tau_m": "motor torques τ_m of the torque loop (3), N·m, (rows, dof)",
    "x": "end-effector position, world frame, m, (rows, 3)",
    "x_d": "setpoint position, world frame, m, (rows, 3)",
    "e_x": "pose error [m; rad], (rows, 6)",
    "f_ext": "external wrench on the end effector [N; N·m], (rows, 6)",
    "f_meas": "the F/T sensor's wrench [N; N·m], (rows, 6)",
    "diagnostics": "the controller's diagnostics, (rows, len(diagnostic_names))",
}


class Simulation:
    """The log and the summary of one simulated scenario.

    Attributes:
        t: time of each logged row, s, shape ``(rows,)``.
        q, qd, theta, theta_dot, tau, tau_d, tau_m, x, x_d, e_x, f_ext,
        f_meas, diagnostics: one array per logged channel, one row per
            logged controller cycle (a channel the scenario did not log
            raises ``AttributeError`` naming ``[log] channels``).
        data: the whole log, shape ``(rows, len(columns))``.
        columns: the column names with units (``"q1[rad]"``), as in the CSV
            of ``impedance simulate``.
        channels: dict channel name to its array.
        names: dict channel name to its column names.
        units: dict channel name to the unit of each of its columns.
        summary: ``summary.json`` as a dict (status, rates, statistics,
            final state, ...).
        event_errors: the scenario events the controller refused.
        error: the error of a failed run, or None.
    """

    def __init__(self, raw: Dict[str, Any]):
        self.data: np.ndarray = raw["data"]
        self.columns: List[str] = list(raw["columns"])
        self.summary: Dict[str, Any] = raw["summary"]
        self.event_errors: List[str] = list(raw["event_errors"])
        self.error: Optional[str] = raw["error"]
        self.t: np.ndarray = self.data[:, 0]
        self.channels: Dict[str, np.ndarray] = {}
        self.names: Dict[str, List[str]] = {"t": self.columns[:1]}
        self.units: Dict[str, List[str]] = {"t": ["s"]}
        for name, start, end in raw["channels"]:
            self.channels[name] = self.data[:, start:end]
            cols = self.columns[start:end]
            self.names[name] = cols
            self.units[name] = [c[c.index("[") + 1 : -1] if "[" in c else "" for c in cols]

    @property
    def diagnostic_names(self) -> List[str]:
        """The names (with units) of the columns of ``diagnostics``."""
        return self.names.get("diagnostics", [])

    def __getattr__(self, name: str) -> np.ndarray:
        channels = self.__dict__.get("channels", {})
        if name in channels:
            return channels[name]
        if name in CHANNELS:
            raise AttributeError(
                f"the channel `{name}` was not logged: add it to the scenario's [log] channels"
            )
        raise AttributeError(name)

    def __dir__(self) -> List[str]:
        return sorted(set(super().__dir__()) | set(self.channels))

    def __repr__(self) -> str:
        return (
            f"Simulation(scenario={self.summary.get('scenario')!r}, rows={len(self.t)}, "
            f"channels={list(self.channels)}, status={self.summary.get('status')!r})"
        )
