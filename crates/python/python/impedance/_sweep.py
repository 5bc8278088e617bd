"""Parameter sweeps: one simulation per set of overrides of a base
scenario, on one core, several processes or a Ray cluster, each measured
by the Rust experiments code (the step metrics of ``impedance reproduce``).
"""

from __future__ import annotations

import itertools
import os
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Union

from . import _native

__all__ = ["sweep", "grid"]

Overrides = Union[Sequence[Mapping[str, Any]], Mapping[str, Sequence[Any]]]


def grid(axes: Mapping[str, Iterable[Any]]) -> List[Dict[str, Any]]:
    """The overrides of every combination of the values of ``axes``.

    ``axes`` maps (dotted) scenario keys to the values to sweep, e.g.
    ``{"controller.stiffness.translational": [[500.0] * 3, [1000.0] * 3],
    "controller.damping.design": ["factorization", "double_diagonalization"]}``;
    the result has one dict per combination, the last key varying fastest.
    """
    keys = list(axes)
    values = [list(axes[k]) for k in keys]
    return [dict(zip(keys, combo)) for combo in itertools.product(*values)]


def _run_point(text: str, path: str, overrides: Dict[str, Any]) -> Dict[str, Any]:
    """One sweep point (the unit of work of every backend)."""
    return _native.run_point(text, path, dict(overrides))


def sweep(
    base: Union[str, "os.PathLike[str]", Mapping[str, Any]],
    overrides: Overrides,
    backend: str = "serial",
    *,
    workers: Optional[int] = None,
    address: Optional[str] = None,
) -> List[Dict[str, Any]]:
    """Runs one simulation per override of ``base`` and measures each.

    Args:
        base: the base scenario: a file path, TOML text or a dict (text and
            dicts resolve ``robot`` against the current directory).
        overrides: a list of dicts, each merged into ``base`` for one run
            (nested dicts merge table by table; a dotted key such as
            ``"controller.damping.xi"`` names a nested key), or a dict of
            key to list of values, swept as the grid of all combinations
            (``grid``).
        backend: ``"serial"`` (this process), ``"processes"`` (a process
            pool of ``workers`` processes, default the number of CPUs) or
            ``"ray"``: each run a Ray task, on the Ray the process is
            connected to, or else ``ray.init(address)``: a local Ray by
            default, any cluster by its address (or ``RAY_ADDRESS``). The
            workers must see the scenario's robot files at the same paths.
            Ray is the optional extra ``impedance[ray]``.
        workers: processes of the ``"processes"`` backend.
        address: the Ray cluster to start or join when Ray is not yet
            initialised (``ray.init(address=address)``).

    Returns:
        One dict per run, in the order of the overrides: ``index``,
        ``overrides``, ``scenario``, ``status`` (``"completed"`` or
        ``"failed"``, with ``error``), ``steps`` (per setpoint step of the
        trajectory: ``axis``, ``t_start_s``, ``t_end_s``, ``step_m``,
        ``overshoot_pct``, ``xi_estimated`` (ξ from the overshoot,
        ``−ln(OS)/√(π² + ln²(OS))``), ``settling_time_s`` (2 % band),
        ``steady_state_error_mm``, ``max_cross_coupling_mm``,
        ``final_cross_coupling_mm``), the extremes over the steps
        (``overshoot_pct`` and ``settling_time_s`` and
        ``steady_state_error_mm`` the largest, ``xi_estimated`` the
        smallest; None without steps), ``max_torque_nm`` (the largest
        commanded ``|τ_d|``), ``simulated_s`` and ``runtime_s`` (wall time
        of the simulation, the one number that differs between backends).
        The backends give identical numbers otherwise, and the step metrics
        are those of ``impedance reproduce --sweep stiffness`` on the same
        points.

    Raises:
        ScenarioError: an override that does not fit the scenario (raised
            before anything runs, with ``key``).
        ImportError: ``backend="ray"`` without Ray installed.
    """
    if isinstance(overrides, Mapping):
        points = grid(overrides)
    else:
        points = [dict(o) for o in overrides]
    text, path = _native.scenario_source(base)
    path = os.fspath(path)
    for o in points:
        _native.check_point(text, path, o)
    if backend == "serial":
        results = [_run_point(text, path, o) for o in points]
    elif backend == "processes":
        results = _processes(text, path, points, workers)
    elif backend == "ray":
        results = _ray(text, path, points, address)
    else:
        raise ValueError(f'`backend` = {backend!r}: expected "serial", "processes" or "ray"')
    for i, (o, r) in enumerate(zip(points, results)):
        r["index"] = i
        r["overrides"] = o
    return results


def _processes(text: str, path: str, points: List[Dict[str, Any]], workers: Optional[int]) -> List[Dict[str, Any]]:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    n = workers or os.cpu_count() or 1
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=min(n, max(1, len(points))), mp_context=ctx) as pool:
        return list(pool.map(_run_point, [text] * len(points), [path] * len(points), points))


def _ray(text: str, path: str, points: List[Dict[str, Any]], address: Optional[str]) -> List[Dict[str, Any]]:
    try:
        import ray
    except ImportError as e:
        raise ImportError(
            'backend="ray" needs Ray: pip install "impedance[ray]" (or pip install ray)'
        ) from e
    if not ray.is_initialized():
        ray.init(address=address)
    task = ray.remote(_run_point)
    return list(ray.get([task.remote(text, path, o) for o in points]))
