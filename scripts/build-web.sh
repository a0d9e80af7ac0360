#!/usr/bin/env bash
# Builds the web editor into dist/: a self-contained static site (index.html, the JS loader,
# the wasm) with relative paths only, so it works from any static host and any sub-path.
#
#   scripts/build-web.sh            release build (LTO, wasm-opt from npm's binaryen)
#   VAP_WEB_FAST=1 scripts/build-web.sh   skip wasm-opt
#
# Honours CARGO_TARGET_DIR (default target/).
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
# shellcheck source=scripts/prerequisites.sh
source scripts/prerequisites.sh
vap_require_cargo
vap_require_cc

vap_require_wasm_target
vap_require_wasm_bindgen

cargo build -p vap-app --lib --profile wasm-release --target wasm32-unknown-unknown
wasm="${CARGO_TARGET_DIR:-target}/wasm32-unknown-unknown/wasm-release/vap_app.wasm"

rm -rf dist
mkdir -p dist/pkg
wasm-bindgen --target web --no-typescript --out-dir dist/pkg "$wasm"

if [[ -z "${VAP_WEB_FAST:-}" ]]; then
    vap_require_npm
    (cd web && { [[ -d node_modules/binaryen ]] || npm ci --no-audit --no-fund; })
    # Debian's binaryen breaks eframe's wasm; npm's works.
    web/node_modules/.bin/wasm-opt -O2 --enable-bulk-memory --enable-nontrapping-float-to-int \
        --enable-sign-ext --enable-mutable-globals --enable-reference-types --enable-multivalue --enable-simd \
        dist/pkg/vap_app_bg.wasm -o dist/pkg/vap_app_bg.wasm
fi

cp index.html web/vap-studio.js dist/
# The bundled fonts' licences travel with every copy of them (Ubuntu Font Licence, condition 1).
mkdir -p dist/fonts-licences
cp crates/vap-app/assets/fonts/*.txt dist/fonts-licences/
raw=$(stat -c %s dist/pkg/vap_app_bg.wasm)
gz=$(gzip -9 -c dist/pkg/vap_app_bg.wasm | wc -c)
echo "dist/ ready: wasm $((raw / 1024)) KiB raw, $((gz / 1024)) KiB gzip"
