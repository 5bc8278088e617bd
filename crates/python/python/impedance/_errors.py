"""The exceptions of the package.

Every error the Rust code reports arrives as one of these, each with the
message of the Rust error and, where the error names them, the offending
configuration key (``key``, dotted: ``"damping.xi[0]"``,
``"controller.stiffness.translational"``) and the file (``file``).
Wrong shapes and dtypes of arrays are plain ``ValueError``.
"""

from __future__ import annotations

from typing import Optional

__all__ = [
    "Error",
    "ConfigError",
    "RobotError",
    "ScenarioError",
    "SingularError",
    "SimulationError",
    "InternalError",
]


class Error(Exception):
    """Base class of the package's errors.

    Attributes:
        key: the dotted configuration key the error is about, or None.
        file: the file the error is about, or None.
    """

    def __init__(self, message: str, key: Optional[str] = None, file: Optional[str] = None):
        super().__init__(message)
        self.key = key
        self.file = file


class ConfigError(Error, ValueError):
    """A controller configuration (TOML file, TOML text or dict) or an
    online change that the controller refuses."""


class RobotError(Error, ValueError):
    """A URDF or robot file that cannot be used."""


class ScenarioError(Error, ValueError):
    """A scenario (file, TOML text, dict, or a sweep's override) that cannot
    be used."""


class SingularError(Error, ArithmeticError):
    """A quantity that does not exist at this state: ``M`` not positive
    definite, or ``J M⁻¹ Jᵀ`` singular (``J`` has lost rank)."""


class SimulationError(Error, RuntimeError):
    """A simulation that failed on the way (a non-finite state)."""


class InternalError(Error, RuntimeError):
    """A defect inside the package (a Rust panic, caught at the boundary).
    Please report it with the inputs that caused it."""
