#!/usr/bin/env bash
# The main job: build the VAP Studio editor for the web and serve it on 127.0.0.1, with the
# bundled example (assets/examples/sharp-turn.csv) loaded. Open the printed address in a browser.
#
#   scripts/run.sh                 http://127.0.0.1:8080/
#   PORT=9000 scripts/run.sh       another port
#   scripts/run.sh --native        the same app as a desktop window instead
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
# shellcheck source=scripts/prerequisites.sh
source scripts/prerequisites.sh
vap_require_cargo
vap_require_cc

if [[ "${1:-}" == "--native" ]]; then
    exec cargo run --release -p vap-app --bin vap-studio
fi

scripts/build-web.sh
port="${PORT:-8080}"
command -v python3 >/dev/null || vap_apt_install python3 || vap_fail "serving needs python3: sudo apt-get install -y python3"
echo
echo "VAP Studio: http://127.0.0.1:${port}/   (Ctrl+C to stop)"
echo "  It draws through WebGPU on a hardware adapter, WebGL2 otherwise; ?renderer=gl forces WebGL2, ?renderer=webgpu WebGPU."
exec python3 -m http.server "$port" --bind 127.0.0.1 --directory dist
