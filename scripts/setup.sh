#!/usr/bin/env bash
# One-time setup: installs PyTorch 2.15.0 (the libtorch that tch 0.27 links)
# into a project-local .venv when it is missing, and writes .cargo/config.toml
# so that plain `cargo build`, `cargo test` and `cargo run` work afterwards
# with no environment variables, and built binaries find libtorch by rpath.
# Safe to run again: it only does what is missing.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
venv="$root/.venv"
want=2.15.0
python=${PYTHON:-python3}
export PYTHONWARNINGS=ignore

have_torch() {
    "$venv/bin/python" - "$want" <<'PY' 2>/dev/null
import sys, torch
sys.exit(0 if torch.__version__.split("+")[0] == sys.argv[1] else 1)
PY
}

if ! have_torch; then
    echo "setup: installing torch==$want into $venv (about 5 GB, once)" >&2
    [ -x "$venv/bin/python" ] || "$python" -m venv "$venv"
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check "torch==$want"
    have_torch || { echo "setup: torch $want did not import from $venv" >&2; exit 1; }
fi

torch_dir=$("$venv/bin/python" -c 'import os, torch; print(os.path.dirname(torch.__file__))')
abi=$("$venv/bin/python" -c 'import torch; print(int(torch._C._GLIBCXX_USE_CXX11_ABI))')
# The project is built on the machine that runs it, so the hot loops (the
# validity check, the planners' nearest neighbours, the TOPP solver) are
# compiled for this CPU's vector units. WAYMAKER_PORTABLE=1 builds binaries
# for any x86-64 / aarch64 CPU instead. Results do not change: no float
# reassociation is enabled either way.
cpu_flags=', "-C", "target-cpu=native"'
[ "${WAYMAKER_PORTABLE:-0}" = 1 ] && cpu_flags=''
mkdir -p "$root/.cargo"
config="$root/.cargo/config.toml"
new=$(cat <<TOML
# Written by scripts/setup.sh; do not edit (it is regenerated).
[env]
LIBTORCH = "$torch_dir"
LIBTORCH_INCLUDE = "$torch_dir"
LIBTORCH_LIB = "$torch_dir"
LIBTORCH_CXX11_ABI = "$abi"

[target.'cfg(target_os = "linux")']
rustflags = ["-C", "link-arg=-Wl,-rpath,$torch_dir/lib"$cpu_flags]

[build]
rustdocflags = ["-C", "link-arg=-Wl,-rpath,$torch_dir/lib"]
TOML
)
if [ ! -f "$config" ] || [ "$(cat "$config")" != "$new" ]; then
    printf '%s\n' "$new" > "$config.tmp" && mv "$config.tmp" "$config"
    echo "setup: wrote $config" >&2
fi
