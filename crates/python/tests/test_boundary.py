"""The boundary between Python and Rust: a Rust panic becomes
impedance.InternalError (never pyo3's PanicException, a BaseException),
and hostile inputs give exceptions, never a crash or a panic."""

from __future__ import annotations

import math

import numpy as np
import pytest

import impedance
from impedance import _native

from conftest import ROOT


def test_a_panic_becomes_an_internal_error():
    with pytest.raises(impedance.InternalError, match="self-test panic"):
        _native._panic_guard_selftest()
    try:
        _native._panic_guard_selftest()
    except Exception as e:  # an Exception, so ordinary handlers catch it
        assert isinstance(e, RuntimeError)


HOSTILE = [
    None,
    [],
    np.array([]),
    np.zeros((0, 7)),
    np.full(7, math.nan),
    np.full(7, math.inf),
    np.full(7, 1e308),
    np.zeros(7, dtype=complex),
    np.zeros(7, dtype=object),
    "q",
    b"1234567",
    {"q": 1},
    object(),
    np.zeros((1, 1, 1, 7)),
]


@pytest.mark.parametrize("bad", HOSTILE, ids=lambda x: type(x).__name__)
def test_hostile_inputs_raise_ordinary_exceptions(bad):
    m = impedance.Model.from_urdf(ROOT / "robots/panda/panda.urdf", "panda_hand_tcp")
    c = impedance.Controller(m, {"stiffness": {"translational": [1000.0] * 3, "rotational": [100.0] * 3}})
    calls = [
        lambda: m.mass_matrix(bad),
        lambda: m.aba(bad, bad, bad),
        lambda: m.ee_pose(bad),
        lambda: m.n3(bad),
        lambda: c.update(bad, np.zeros(7)),
        lambda: c.set_setpoint(bad, np.eye(3)),
        lambda: c.set_stiffness(bad),
    ]
    for call in calls:
        try:
            r = call()
        except (ValueError, TypeError, ArithmeticError, impedance.Error):
            continue
        # Accepted (an empty batch, non-finite states): finite or NaN
        # numbers of the right kind, never a crash.
        assert r is None or isinstance(r, (np.ndarray, tuple))


def test_an_empty_batch_gives_an_empty_result():
    m = impedance.Model.from_urdf(ROOT / "robots/panda/panda.urdf", "panda_hand_tcp")
    assert m.mass_matrix(np.zeros((0, 7))).shape == (0, 7, 7)
