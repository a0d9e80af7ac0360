#!/usr/bin/env bash
# Benchmarks the core against its peers on this machine, in one invocation (issue 8):
#   - automatic-δ N-Bernstein encoding of the 210 LASA demos vs a numpy/scipy implementation
#     written from docs/method.md §2–3 (benches/peers/nbernstein.py);
#   - DMP fit + rollout vs the `movement_primitives` package (benches/peers/dmp_mp.py);
# each single-threaded and on all cores, whole process (timed here) and compute only (timed
# inside), REPEATS times alternating ours and the peer; plus our kernels at m = 1000, n = 30,
# d = 2, the scaling sweep, and the machine's scalar f64 multiply-add rate.
# Writes target/bench/results.json (+ sweep.json, sweep.svg) and prints the table.
#
#   scripts/bench.sh [REPEATS]          (default 5; the LASA data is fetched into the cache)
set -euo pipefail
cd "$(dirname "$0")/.."
REPEATS="${1:-5}"
CACHE="${HOME}/.cache/vap-studio"
VENV="${CACHE}/bench-venv"
TARGET="${CARGO_TARGET_DIR:-target}"
OUT="target/bench"
mkdir -p "$OUT"

if [[ ! -x "$VENV/bin/python" ]] || ! "$VENV/bin/python" -c "import movement_primitives.dmp, scipy" 2>/dev/null; then
    echo "bench: setting up $VENV" >&2
    python3 -m venv "$VENV"
    "$VENV/bin/pip" install -q -r benches/peers/requirements.txt
fi
PY="$VENV/bin/python"

echo "bench: building vap-bench (release)" >&2
cargo build --profile bench -q -p vap-lasa-tests --bin vap-bench
BIN="$TARGET/release/vap-bench"
"$BIN" dmp >/dev/null # fetches the LASA data into the cache on first use, warms the file cache

NPROC="$(nproc)"
RAW="$OUT/raw.jsonl"
: >"$RAW"
now() { date +%s%N; }
# run LABEL SIDE JOBS CMD... : one timed process; appends its JSON line plus the wall time.
run() {
    local label="$1" side="$2" jobs="$3"
    shift 3
    local t0 t1 line
    t0="$(now)"
    line="$("$@")"
    t1="$(now)"
    printf '{"bench": "%s", "side": "%s", "threads": %s, "process_s": %s, "out": %s}\n' \
        "$label" "$side" "$jobs" "$(awk -v a="$t0" -v b="$t1" 'BEGIN{printf "%.6f", (b-a)/1e9}')" \
        "$line" >>"$RAW"
}
# The peers get one BLAS thread per process; "all cores" is a process pool of nproc workers.
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1
for r in $(seq "$REPEATS"); do
    echo "bench: round $r/$REPEATS" >&2
    for jobs in 1 "$NPROC"; do
        ours=$([[ $jobs == 1 ]] && echo 1 || echo 0)
        run encode ours "$jobs" "$BIN" encode --order 20 --threads "$ours"
        run encode peer "$jobs" "$PY" benches/peers/nbernstein.py --order 20 --jobs "$jobs"
        run dmp ours "$jobs" "$BIN" dmp --weights 20 --threads "$ours"
        run dmp peer "$jobs" "$PY" benches/peers/dmp_mp.py --weights 20 --jobs "$jobs"
    done
    "$BIN" kernel >>"$OUT/kernel.jsonl.tmp"
done
mv "$OUT/kernel.jsonl.tmp" "$OUT/kernel.jsonl"
"$BIN" fma >"$OUT/fma.json"
"$BIN" sweep "$OUT/sweep.json" >/dev/null
"$PY" benches/peers/report.py "$OUT"
