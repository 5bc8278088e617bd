"""The README's "From Python" example and the package's example script
run as written (matplotlib replaced by a recorder: the package does not
need it), and the type stubs cover the native module."""

from __future__ import annotations

import ast
import re
import runpy
import sys
import types

import numpy as np
import pytest

import impedance
from impedance import _native

from conftest import ROOT

PACKAGE = ROOT / "crates" / "python"


class Recorder(types.ModuleType):
    """A stand-in for matplotlib.pyplot that records the plotted lines."""

    def __init__(self):
        super().__init__("matplotlib.pyplot")
        self.lines = []
        self.saved = []

    def plot(self, x, y, *args, **kwargs):
        self.lines.append((np.asarray(x), np.asarray(y)))

    def savefig(self, path, *args, **kwargs):
        self.saved.append(path)

    def __getattr__(self, name):
        return lambda *a, **k: None


@pytest.fixture()
def pyplot(monkeypatch):
    plt = Recorder()
    mpl = types.ModuleType("matplotlib")
    mpl.pyplot = plt
    monkeypatch.setitem(sys.modules, "matplotlib", mpl)
    monkeypatch.setitem(sys.modules, "matplotlib.pyplot", plt)
    return plt


def readme_examples() -> list:
    text = (ROOT / "README.md").read_text()
    section = text[text.index("## From Python") : text.index("## Use it as a library")]
    return re.findall(r"```python\n(.*?)```", section, re.S)


def test_the_readme_example_runs_and_plots_a_step_response(pyplot, in_root, tmp_path, monkeypatch):
    code = readme_examples()[0]
    assert len(code.strip().splitlines()) <= 15
    monkeypatch.chdir(in_root)
    exec(compile(code, "README.md", "exec"), {})
    assert pyplot.lines, "nothing plotted"
    t, x = pyplot.lines[0]
    assert len(t) == len(x) > 100
    # The response settles at the 5 cm step.
    assert abs(x[-1] - x[0] - 0.05) < 2e-3
    (ROOT / "step_response.png").unlink(missing_ok=True)


def test_the_readme_controller_example_runs(in_root):
    scope = {"impedance": impedance}
    exec(compile(readme_examples()[1], "README.md", "exec"), scope)
    # At the setpoint and at rest the controller compensates gravity alone.
    g = scope["robot"].model.gravity(scope["q"])
    np.testing.assert_allclose(scope["tau_d"], g, atol=1e-6)


def test_the_example_script_runs(pyplot, in_root, tmp_path, monkeypatch):
    monkeypatch.setattr(sys, "argv", ["step_response.py", "--out", str(tmp_path / "s.png")])
    runpy.run_path(str(PACKAGE / "examples" / "step_response.py"), run_name="__main__")
    assert pyplot.saved == [str(tmp_path / "s.png")]
    t, x = pyplot.lines[0]
    assert abs(x[-1] - 50.0) < 2.0  # mm


def test_the_stubs_name_every_native_function_and_method():
    stub = ast.parse((PACKAGE / "python" / "impedance" / "_native.pyi").read_text())
    top = {n.name for n in stub.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    public = {n for n in dir(_native) if not n.startswith("__")}
    names = {n for n in public if callable(getattr(_native, n))}
    assert names <= top, names - top
    for cls in stub.body:
        if isinstance(cls, ast.ClassDef):
            members = {n.name for n in cls.body if isinstance(n, ast.FunctionDef)}
            real = {n for n in dir(getattr(_native, cls.name)) if not n.startswith("_")}
            assert real <= members, (cls.name, real - members)
