#!/usr/bin/env bash
# The one check that developers and CI run alike (egui's scripts/check.sh is the model):
# formatting, clippy for native and wasm32, the dependency rules, and every test.
#
#   scripts/check.sh           everything: what CI runs (through .ci/run)
#   scripts/check.sh --quick   fmt, native clippy, the dependency rules, and the unit and
#                              property tests of vap-core, vap-io and the editor model; no
#                              browser, no LASA download, no GPU (a few minutes on a warm target/)
#
# Runs from any working directory. Needs the toolchain of rust-toolchain.toml (rustup installs
# it on first use) with the wasm32-unknown-unknown target, a C compiler, and python3 + pip for
# the LASA tests (+ venv for the Python package's tests, which fetch maturin, pytest and numpy
# from PyPI); scripts/prerequisites.sh adds what is missing where it can, or says how.
set -euo pipefail

script_dir="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd -P)"
cd "$script_dir/.."

# shellcheck source=scripts/prerequisites.sh
source scripts/prerequisites.sh

quick=0
for arg in "$@"; do
    case "$arg" in
    --quick) quick=1 ;;
    -h | --help)
        sed -n '2,8p' "$0" | sed 's/^# \{0,1\}//'
        exit 0
        ;;
    *) vap_fail "unknown argument '$arg' (scripts/check.sh [--quick])" ;;
    esac
done

# Prerequisites first, so a missing tool fails in seconds rather than after the build.
vap_require_cargo
vap_require_cc
if [[ $quick -eq 0 ]]; then
    vap_require_pip
    vap_require_venv
    vap_require_wasm_target
    vap_require_npm
    vap_require_chromium
    vap_require_lavapipe
    vap_require_cargo_deny
fi

# Every crate of every target in Cargo.lock, before anything runs offline: `cargo deny
# --offline` reads the crates of all targets (accesskit_ios, windows-sys, …), which no build on
# this machine downloads. Without --target, `cargo fetch` fetches for every platform.
cargo fetch --locked

# The whole check writes about 4 GB under target/; say what the disk has, so a full disk is
# recognised as the cause when a build later dies of it.
echo "check.sh: free disk where target/ goes: $(df -h --output=avail . | tail -n 1 | tr -d ' ')"

set -x

cargo fmt --all -- --check

set +x
# ----- dependency rules (ARCHITECTURE.md) -----
# vap-core is pure numerics: no UI, no windowing, no browser bindings, no I/O crate. vap-io is
# the same minus the I/O rule. `-e normal` leaves out dev-dependencies (criterion, proptest);
# `--target all` includes platform-specific dependencies (wasm32 too).
ui_crates='egui|eframe|wgpu|winit|web-sys|wasm-bindgen'
check_deps() {
    local krate="$1" forbidden="$2" tree bad
    tree="$(cargo tree --offline -p "$krate" -e normal --prefix none --target all)"
    bad="$(grep -E "^(${forbidden})([-_][A-Za-z0-9_-]+)? v" <<<"$tree" | sort -u || true)"
    if [[ -n "$bad" ]]; then
        echo "check.sh: $krate must not depend on these crates (see ARCHITECTURE.md):" >&2
        echo "$bad" >&2
        exit 1
    fi
    echo "dependency rule ok: $krate has none of ${forbidden//|/, }"
}
check_deps vap-core "${ui_crates}|vap-io|vap-cli|vap-app"
check_deps vap-io "${ui_crates}|vap-cli|vap-app"
check_deps vap-editor "${ui_crates}|js-sys|vap-cli|vap-app"
check_deps vap-py "${ui_crates}|vap-cli|vap-app|vap-editor"
# No two modules of a crate import each other, however indirectly.
python3 scripts/import-cycles.py
set -x

cargo clippy --workspace --all-targets -- -D warnings

if [[ $quick -eq 1 ]]; then
    # The unit and property tests of the core, vap-io, the editor model (vap-editor) and the
    # views' own logic (vap-app's lib).
    # Every test target of the two crates but vap-io's LASA test (it downloads the data set).
    io_tests=()
    for f in crates/vap-io/tests/*.rs; do
        name="$(basename "$f" .rs)"
        [[ "$name" == lasa ]] || io_tests+=(--test "$name")
    done
    cargo test -p vap-core --lib --tests
    cargo test -p vap-io --lib "${io_tests[@]}"
    cargo test -p vap-editor
    cargo test -p vap-app --lib
    set +x
    echo "check.sh: quick checks passed (scripts/check.sh without --quick runs everything)"
    exit 0
fi

# Licences, banned crates and sources against deny.toml's reviewed lists (advisories need the
# RustSec database from GitHub, out of reach here: see deny.toml).
cargo deny --offline check --hide-inclusion-graph licenses bans sources
cargo clippy -p vap-core -p vap-io --target wasm32-unknown-unknown -- -D warnings
cargo check -p vap-core --target wasm32-unknown-unknown

cargo test --workspace --all-targets
cargo test --workspace --doc

# ----- the Python package (crates/vap-py): its bindings' clippy, the wheel, pytest -----
cargo clippy -p vap-py --features python --all-targets -- -D warnings
scripts/python-check.sh

# ----- the web build in a real browser -----
cargo clippy -p vap-app --target wasm32-unknown-unknown -- -D warnings
scripts/build-web.sh
(cd web && npm ci --no-audit --no-fund)
# The one-step publish, checked: the browser test serves the published copy from a sub-path.
scripts/publish.sh --no-build target/site
node web/browser-test.mjs --dist=target/site --out=target/browser-test

set +x
echo "check.sh: target/ holds $(du -sh target 2>/dev/null | cut -f1)"
echo "check.sh: all checks passed"
