#!/usr/bin/env bash
# Tests of the virtual FR3 (`impedance serve franka`) with pylibfranka 0.21.3 as the client.
#
# Makes a virtual environment with the pinned packages of requirements.txt (once; reused
# while requirements.txt is unchanged), builds the server in release mode and runs pytest
# on this directory. Extra arguments go to pytest. scripts/test runs it in the Python
# package's test environment (FRANKA_VENV and FRANKA_REQUIREMENTS).
#
#   tests/franka/run.sh            # all tests
#   tests/franka/run.sh -k gravity # some
#
# Environment: FRANKA_VENV (default target/franka-venv), FRANKA_REQUIREMENTS (the pinned
# requirements the environment is made from, default requirements.txt here; they must
# include pylibfranka and pytest), PYTHON (default python3), IMPEDANCE_BIN (a prebuilt
# server binary; skips the build).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
venv="${FRANKA_VENV:-$root/target/franka-venv}"
python="${PYTHON:-python3}"
requirements="${FRANKA_REQUIREMENTS:-$here/requirements.txt}"
stamp="$venv/.requirements"
if ! cmp -s "$requirements" "$stamp" 2>/dev/null; then
    rm -rf "$venv"
    "$python" -m venv "$venv"
    "$venv/bin/pip" install --quiet --disable-pip-version-check -r "$requirements"
    cp "$requirements" "$stamp"
fi
if [ -z "${IMPEDANCE_BIN:-}" ]; then
    (cd "$root" && cargo build --release --locked --quiet -p impedance)
    export IMPEDANCE_BIN="$root/target/release/impedance"
fi
cd "$root"
exec timeout 900 "$venv/bin/python" -m pytest -q -p no:cacheprovider "$here" "$@"
