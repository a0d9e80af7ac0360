#!/usr/bin/env bash
# Streams a large batch through `vap encode --files-from LIST --jsonl --keep-going > /dev/null`
# and prints the peak resident memory, the wall time and the CPU time (`/usr/bin/time -v`) for
# a quarter, a half and all of LIST: memory must stay flat (at most 150 MB for the whole list)
# and time grow linearly with the list.
#
# LIST has 10 503 entries: the 210 LASA demonstrations listed 50 times, and 3 bad files among
# them (one that does not parse, one too short for order 20, one that does not exist), placed
# so that the quarter holds 1, the half 2 and the whole list 3. A LASA .mat holds 7
# demonstrations and a list entry is a file, so each demonstration is first written to a CSV
# file of its own (its samples exactly, through `vap encode --document`). For comparison the
# same 10 500 demonstrations are also run as 1 500 .mat entries with --all-demos.
#
# LASA comes from the cache the tests use ($VAP_LASA_CACHE, else ~/.cache/vap-studio/lasa),
# fetched there by `vap reproduce` if missing; the CSV files and lists are written under
# $CARGO_TARGET_DIR/bench-batch (never committed).
#
#   scripts/bench-batch.sh
set -euo pipefail
cd "$(dirname "$0")/.."
TARGET="${CARGO_TARGET_DIR:-target}"
OUT="$TARGET/bench-batch"
COPIES=50
mkdir -p "$OUT"

if [[ ! -x /usr/bin/time ]]; then
    echo "bench-batch: /usr/bin/time (GNU time) is needed for the peak memory" >&2
    exit 1
fi

echo "bench-batch: building vap (release)" >&2
cargo build --release -q -p vap-cli --bin vap
VAP="$TARGET/release/vap"

LASA="${VAP_LASA_CACHE:-$HOME/.cache/vap-studio/lasa}/DataSet"
mat_count() { find "$LASA" -maxdepth 1 -name '*.mat' 2>/dev/null | wc -l; }
if [[ "$(mat_count)" -ne 30 ]]; then
    echo "bench-batch: fetching LASA into the cache" >&2
    "$VAP" reproduce --shapes Angle --out "$OUT/fetch" >/dev/null
fi
if [[ "$(mat_count)" -ne 30 ]]; then
    echo "bench-batch: expected the 30 LASA .mat files in $LASA" >&2
    exit 1
fi

# One CSV per demonstration: t and the dims of the document's samples, numbers as JSON wrote
# them (shortest round-trip form, so the CSV reads back to the same f64).
DEMOS="$OUT/demos"
if [[ "$(find "$DEMOS" -name '*.csv' 2>/dev/null | wc -l)" -ne 210 ]]; then
    echo "bench-batch: writing the 210 demonstrations as CSV files" >&2
    rm -rf "$DEMOS"
    mkdir -p "$DEMOS"
    for mat in "$LASA"/*.mat; do
        "$VAP" encode "$mat" --all-demos --document --jsonl
    done | python3 -c '
import json, os, sys
out = sys.argv[1]
for line in sys.stdin:
    doc = json.loads(line)
    samples = doc["demonstration"]
    name = doc["name"].replace(" ", "-")
    with open(os.path.join(out, name + ".csv"), "w") as f:
        f.write(",".join(["t"] + doc["dims"]) + "\n")
        for t, p in zip(samples["t"], samples["positions"]):
            f.write(",".join(repr(v) for v in [t] + p) + "\n")
' "$DEMOS"
fi
if [[ "$(find "$DEMOS" -name '*.csv' | wc -l)" -ne 210 ]]; then
    echo "bench-batch: expected 210 demonstration files in $DEMOS" >&2
    exit 1
fi

BAD="$OUT/bad"
mkdir -p "$BAD"
printf 't,x,y\n0,1,2\n1,abc,3\n' >"$BAD/not-a-number.csv"
printf 't,x,y\n0,1,2\n1,2,3\n2,3,4\n' >"$BAD/too-short.csv"
rm -f "$BAD/missing.csv"

# write_list LIST FILE... : the files COPIES times, the bad ones after copies 5, 20 and 40.
write_list() {
    local list="$1"
    shift
    : >"$list"
    for copy in $(seq "$COPIES"); do
        printf '%s\n' "$@" >>"$list"
        case "$copy" in
        5) echo "$BAD/not-a-number.csv" >>"$list" ;;
        20) echo "$BAD/too-short.csv" >>"$list" ;;
        40) echo "$BAD/missing.csv" >>"$list" ;;
        esac
    done
}
LIST="$OUT/list.txt"
MATS="$OUT/mats.txt"
write_list "$LIST" "$DEMOS"/*.csv
write_list "$MATS" "$LASA"/*.mat
TOTAL="$(wc -l <"$LIST")"

# timed LABEL LIST [OPTIONS…]: one run under /usr/bin/time -v; prints a row of the table.
timed() {
    local label="$1" list="$2"
    shift 2
    local entries status=0
    entries="$(wc -l <"$list")"
    /usr/bin/time -v "$VAP" encode --files-from "$list" --jsonl --keep-going "$@" \
        >/dev/null 2>"$OUT/time.txt" || status=$?
    # Bad files make the exit status 1, and `vap` says how many there were.
    if [[ "$status" -ne 1 ]] || ! grep -q "^vap: --keep-going: [0-9]* of $entries inputs failed" "$OUT/time.txt"; then
        echo "bench-batch: unexpected end of the run (status $status):" >&2
        cat "$OUT/time.txt" >&2
        exit 1
    fi
    local failed rss wall cpu
    failed="$(sed -n 's/^vap: --keep-going: \([0-9]*\) of .*/\1/p' "$OUT/time.txt")"
    rss="$(awk -F': ' '/Maximum resident set size/ {print $2}' "$OUT/time.txt")"
    # User + system: what the run cost, whatever else shares the cores.
    cpu="$(awk -F': ' '/(User|System) time \(seconds\)/ {s += $2} END {printf "%.2f", s}' "$OUT/time.txt")"
    # "h:mm:ss" or "m:ss.ss" → seconds.
    wall="$(awk -F': ' '/Elapsed \(wall clock\)/ {
        n = split($2, p, ":"); s = 0
        for (i = 1; i <= n; i++) s = s * 60 + p[i]
        printf "%.2f", s }' "$OUT/time.txt")"
    LAST_RSS_KB="$rss"
    printf '| %s | %d | %d | %.1f MB | %s s | %s s |\n' "$label" "$entries" "$failed" \
        "$(awk -v k="$rss" 'BEGIN {print k * 1024 / 1e6}')" "$wall" "$cpu"
}

head -n "$((TOTAL / 4))" "$LIST" >"$OUT/quarter.txt"
head -n "$((TOTAL / 2))" "$LIST" >"$OUT/half.txt"
"$VAP" encode "$DEMOS/Angle-demo-1.csv" >/dev/null # warms the file cache

echo "vap encode --files-from LIST --jsonl --keep-going > /dev/null; $(nproc) threads"
echo
echo "| list | entries | bad | peak RSS | wall | CPU (user + sys) |"
echo "|---|---|---|---|---|---|"
timed "1/4 (CSV, one demonstration each)" "$OUT/quarter.txt"
timed "1/2 (CSV, one demonstration each)" "$OUT/half.txt"
timed "all (CSV, one demonstration each)" "$LIST"
FULL_RSS_KB="$LAST_RSS_KB"
timed "all, as .mat files (--all-demos: 7 each)" "$MATS" --all-demos

# The output itself: one line per entry, the bad files' lines in place.
read -r nlines nbad < <("$VAP" encode --files-from "$LIST" --jsonl --keep-going 2>/dev/null |
    awk '/^\{"file":"[^"]*","error":/ { bad++ } END { print NR, bad + 0 }')
echo
echo "check: the whole list gives $nlines lines, $nbad of them errors"
if [[ "$nlines" -ne "$TOTAL" || "$nbad" -ne 3 ]]; then
    echo "bench-batch: expected $TOTAL lines and 3 errors" >&2
    exit 1
fi
if ((FULL_RSS_KB * 1024 > 150000000)); then
    echo "bench-batch: the whole list peaked at $((FULL_RSS_KB / 1000)) MB, over the 150 MB target" >&2
    exit 1
fi
