#!/usr/bin/env bash
# Builds and installs the Python package (python/) into the project's .venv
# with its test dependencies, then runs its tests. The Ray sweep test runs
# the `waymaker` CLI, so build it first (`cargo build --release`, which
# `cargo test --workspace --release` also does) or set WAYMAKER_BIN.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
venv="$root/.venv"
python=${PYTHON:-python3}
export PYTHONWARNINGS=ignore
[ -x "$venv/bin/python" ] || "$python" -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check "$root/python[test,sb3]"
export WAYMAKER_BIN=${WAYMAKER_BIN:-$root/target/release/waymaker}
# From the tests directory, so that `waymaker` is the installed package,
# not the source tree (which has no compiled extension).
cd "$root/python/tests"
"$venv/bin/python" -m pytest -q
