"""Shared fixtures: the repository, the command-line tool and the Rust
example that prints the reference controller trace (both built with cargo
on first use unless given)."""

from __future__ import annotations

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]
DATA = pathlib.Path(__file__).resolve().parent / "data"


@pytest.fixture(scope="session")
def root() -> pathlib.Path:
    return ROOT


def _cargo(*args: str) -> None:
    subprocess.run(["cargo", *args], cwd=ROOT, check=True)


@pytest.fixture(scope="session")
def impedance_bin() -> pathlib.Path:
    """The `impedance` binary: IMPEDANCE_BIN, or a release build."""
    given = os.environ.get("IMPEDANCE_BIN")
    if given:
        return pathlib.Path(given)
    _cargo("build", "--release", "--locked", "--quiet", "-p", "impedance")
    return ROOT / "target" / "release" / "impedance"


@pytest.fixture(scope="session")
def controller_trace() -> list:
    """τ_d per cycle of the Rust example `controller_trace` (the typed
    controller of impedance-control) on tests/data/controller_trace.toml."""
    out = subprocess.run(
        [
            "cargo",
            "run",
            "--profile",
            "test",
            "--locked",
            "--quiet",
            "-p",
            "impedance-control",
            "--example",
            "controller_trace",
            "--",
            str(DATA / "controller_trace.toml"),
        ],
        cwd=ROOT,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    # `{:?}` of an f64 slice is a JSON list of the shortest round-trip texts.
    import json

    return [json.loads(line) for line in out.splitlines()]


@pytest.fixture()
def in_root(monkeypatch):
    """Runs the test in the repository's root (scenario dicts and TOML text
    resolve their robot file against the current directory)."""
    monkeypatch.chdir(ROOT)
    return ROOT
