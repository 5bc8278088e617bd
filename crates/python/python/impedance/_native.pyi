"""Type stubs of the native module ``impedance._native`` (Rust, PyO3).

Arrays are float64 NumPy arrays (any layout; sequences of numbers are
converted; other dtypes raise ``ValueError``). Joint vectors have shape
``(dof,)``; the dynamics methods of ``Model`` also take a batch ``(n, dof)``
and return the ``n`` results stacked. SI units, world frame = URDF root,
twists and wrenches ``[linear; angular]``, the Jacobian LOCAL_WORLD_ALIGNED.
"""

from __future__ import annotations

import os
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

ArrayLike = Union[npt.NDArray[np.float64], Sequence[float], Sequence[Sequence[float]]]
Array = npt.NDArray[np.float64]
PathLike = Union[str, "os.PathLike[str]"]
Config = Union[PathLike, str, Mapping[str, Any]]

__version__: str
MAX_DOF: int

class Model:
    """A rigid-body model of a serial chain (1 to 12 joints) from a URDF."""

    @staticmethod
    def from_urdf(path: PathLike, ee: str, lock: Optional[Mapping[str, float]] = None) -> Model:
        """The chain from the URDF root to frame ``ee``; ``lock`` holds joints
        at values (rad or m). Raises ``RobotError``."""
    @property
    def dof(self) -> int: ...
    @property
    def name(self) -> str: ...
    @property
    def joint_names(self) -> List[str]: ...
    @property
    def ee_frame(self) -> str: ...
    @property
    def limits(self) -> Dict[str, Array]:
        """``lower``, ``upper`` (rad or m), ``velocity``, ``effort`` per joint."""
    def mass_matrix(self, q: ArrayLike, out: Optional[Array] = None) -> Array:
        """``M(q)``, ``(dof, dof)``, kg·m²."""
    def gravity(self, q: ArrayLike, out: Optional[Array] = None) -> Array:
        """``g(q)``, ``(dof,)``, N·m."""
    def nle(self, q: ArrayLike, qd: ArrayLike, out: Optional[Array] = None) -> Array:
        """``C(q, q̇) q̇ + g(q)``, ``(dof,)``, N·m."""
    def coriolis(self, q: ArrayLike, qd: ArrayLike, out: Optional[Array] = None) -> Array:
        """Christoffel ``C(q, q̇)``, ``(dof, dof)``, N·m·s."""
    def rnea(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, out: Optional[Array] = None) -> Array:
        """``τ = M q̈ + C q̇ + g``, ``(dof,)``, N·m."""
    def aba(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike, out: Optional[Array] = None) -> Array:
        """``q̈ = M⁻¹ (τ − C q̇ − g)``, ``(dof,)``, rad/s². Raises ``SingularError``."""
    def ee_pose(self, q: ArrayLike) -> Tuple[Array, Array]:
        """``(position (3,) m, rotation (3, 3))``, world frame."""
    def jacobian(self, q: ArrayLike, out: Optional[Array] = None) -> Array:
        """``J(q)`` of (5), ``(6, dof)``, LOCAL_WORLD_ALIGNED, ``[linear; angular]``."""
    def jdot_qd(self, q: ArrayLike, qd: ArrayLike, out: Optional[Array] = None) -> Array:
        """``J̇ q̇`` of (6), ``(6,)``, ``[m/s²; rad/s²]``."""
    def op_space_inertia(self, q: ArrayLike, out: Optional[Array] = None) -> Array:
        """``Λ = (J M⁻¹ Jᵀ)⁻¹`` of (12), ``(6, 6)``. Raises ``SingularError``."""
    def n1(self, q: ArrayLike, out: Optional[Array] = None) -> Array:
        """``N1 = I − J⁺ J`` of (15), ``(dof, dof)``."""
    def n3(self, q: ArrayLike, out: Optional[Array] = None) -> Array:
        """``N3 = I − Jᵀ Λ J M⁻¹`` of (18), ``(dof, dof)``. Raises ``SingularError``."""

class Robot:
    """A robot file: URDF plus flexible-joint parameters of (1)-(3)."""

    def __init__(self, path: PathLike) -> None: ...
    @property
    def dof(self) -> int: ...
    @property
    def name(self) -> str: ...
    @property
    def file(self) -> os.PathLike[str]: ...
    @property
    def urdf(self) -> os.PathLike[str]: ...
    @property
    def q0(self) -> Array:
        """The start pose, rad."""
    @property
    def model(self) -> Model:
        """A new rigid-body model of the links."""
    @property
    def parameters(self) -> Dict[str, Any]:
        """``motor_inertia``, ``stiffness``, ``damping``, ``coulomb``,
        ``viscous``, ``tau_max``, ``velocity_max``, ``k_t``, ``k_s`` (arrays)
        and ``friction_smoothing`` (a number)."""

class Controller:
    """The Cartesian impedance controller (or the gravity PD) of a
    configuration, for a ``Robot`` (``M̄`` of (4)) or a ``Model`` (``M̄ = M``)."""

    def __init__(self, model: Union[Robot, Model], config: Config) -> None: ...
    @property
    def dof(self) -> int: ...
    @property
    def type(self) -> str: ...
    @property
    def period(self) -> float: ...
    def update(
        self,
        q: ArrayLike,
        qd: ArrayLike,
        tau: Optional[ArrayLike] = None,
        wrench: Optional[ArrayLike] = None,
        t: Optional[float] = None,
        out: Optional[Array] = None,
    ) -> Array:
        """One cycle of (19)-(20): ``τ_d`` (N·m), ``(dof,)``."""
    def reset(self, q: ArrayLike, qd: Optional[ArrayLike] = None) -> None: ...
    def hold(self, q: ArrayLike) -> None: ...
    def set_setpoint(
        self,
        position: ArrayLike,
        rotation: ArrayLike,
        twist: Optional[ArrayLike] = None,
        acceleration: Optional[ArrayLike] = None,
    ) -> None: ...
    @property
    def setpoint(self) -> Tuple[Array, Array]: ...
    def set_stiffness(self, k: ArrayLike) -> None: ...
    def set_damping(self, design: Optional[str] = None, xi: Optional[ArrayLike] = None) -> None: ...
    def set_projection(self, projection: str) -> None: ...
    @property
    def diagnostics(self) -> Dict[str, Union[float, bool]]: ...

def simulate_raw(scenario: Config) -> Dict[str, Any]:
    """The log and summary of a scenario (``impedance.simulate`` wraps it)."""

def reproduce_raw(
    out: PathLike, scenarios: PathLike, names: Optional[List[str]] = None, sweep: Optional[str] = None
) -> Any:
    """``impedance reproduce`` (``impedance.reproduce`` wraps it)."""

def scenario_source(obj: Config) -> Tuple[str, os.PathLike[str]]:
    """A scenario as (TOML text, the path it resolves against)."""

def check_point(text: str, path: PathLike, overrides: Mapping[str, Any]) -> None:
    """Sets a sweep point up without running it; raises ``ScenarioError``."""

def run_point(text: str, path: PathLike, overrides: Mapping[str, Any]) -> Dict[str, Any]:
    """Runs one sweep point and returns its metrics."""

def _panic_guard_selftest() -> None:
    """Raises ``InternalError`` from a Rust panic (a self-test)."""
