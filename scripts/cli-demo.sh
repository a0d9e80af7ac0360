#!/usr/bin/env bash
# A tour of the command line: build the `vap` command line, encode the
# bundled example trajectory with N-Bernstein and automatic δ, and compare it with Bernstein
# (and the power basis) at a few orders. Runs from any working directory.
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
# shellcheck source=scripts/prerequisites.sh
source scripts/prerequisites.sh
vap_require_cargo
vap_require_cc

cargo build --release -p vap-cli
vap=target/release/vap

example=assets/examples/sharp-turn.csv
if [[ ! -f "$example" ]]; then
    mkdir -p "$(dirname "$example")"
    "$vap" example sharp-turn --out "$example"
fi

# Order 10: 9 VAPs, few enough to read as the turn's attention points (the CLI default is 20).
echo "== $example: N-Bernstein, order 10, automatic δ =="
"$vap" encode "$example" --order 10
echo
echo "== Bernstein vs N-Bernstein (automatic δ) vs power, orders 10, 15, 20, 30 =="
"$vap" compare "$example" --order 10,15,20,30
