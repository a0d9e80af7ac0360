#!/usr/bin/env bash
# The Python package's check: a fresh virtual environment under target/, the one pip command a
# user runs (`pip install ./crates/vap-py`: maturin builds the abi3 wheel as the PEP 517
# backend), then its pytest tests against the `vap` command line.
#
#   scripts/python-check.sh           reuse target/python-venv if it is there
#   scripts/python-check.sh --fresh   start from an empty virtual environment
#
# Needs python3 (3.9 or newer) with venv and pip, and network to PyPI for maturin, pytest and
# numpy; scripts/prerequisites.sh adds python3-venv on Debian where it can.
set -euo pipefail

script_dir="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd -P)"
cd "$script_dir/.."

# shellcheck source=scripts/prerequisites.sh
source scripts/prerequisites.sh

fresh=0
for arg in "$@"; do
    case "$arg" in
    --fresh) fresh=1 ;;
    -h | --help)
        sed -n '2,11p' "$0" | sed 's/^# \{0,1\}//'
        exit 0
        ;;
    *) vap_fail "unknown argument '$arg' (scripts/python-check.sh [--fresh])" ;;
    esac
done

vap_require_cargo
vap_require_cc
vap_require_venv

target_dir="${CARGO_TARGET_DIR:-target}"
[[ "$target_dir" == /* ]] || target_dir="$(pwd -P)/$target_dir"
venv="$target_dir/python-venv"
if [[ $fresh -eq 1 ]]; then
    rm -rf "$venv"
fi
if [[ ! -x "$venv/bin/python" ]]; then
    python3 -m venv "$venv"
fi
py="$venv/bin/python"

set -x
"$py" -m pip install --quiet --upgrade pip
"$py" -m pip install --quiet maturin pytest numpy
# What the README tells users to run; --force-reinstall so a rebuilt wheel replaces the last.
"$py" -m pip install --force-reinstall --no-deps ./crates/vap-py
"$py" -c 'import vap; print("vap", vap.__version__, "from", vap.__file__)'

# The tests compare with the command line.
cargo build -p vap-cli
VAP_CLI="$target_dir/debug/vap" "$py" -m pytest -q crates/vap-py/tests
