#!/usr/bin/env bash
# The fetch choice against the forced fetches and another build (docs/performance.md,
# "How the fetch is chosen"): per round, in turn, `cedem bench` of OTHER (if given), of
# this build with the fetch timed on the tissue, and of this build with CEDEM_FETCH=loads
# and CEDEM_FETCH=gathers; one JSON line per run into OUT, then the medians.
#
#   OTHER=path/to/another/cedem ROUNDS=5 bench/fetch.sh
set -euo pipefail
cd "$(dirname "$0")/.."
CEDEM=${CEDEM:-target/release/cedem}
[ -x "$CEDEM" ] || cargo build --release
OTHER=${OTHER:-}
ROUNDS=${ROUNDS:-5}
OUT=${OUT:-out/fetch.jsonl}
mkdir -p "$(dirname "$OUT")"
: > "$OUT"
one() { # label binary fetch args...
    local label=$1 bin=$2 fetch=$3
    shift 3
    local line
    if [ -n "$fetch" ]; then
        line=$(CEDEM_FETCH=$fetch "$bin" bench "$@" --quiet) || return 0
    else
        line=$(env -u CEDEM_FETCH "$bin" bench "$@" --quiet) || return 0
    fi
    python3 -c 'import json,sys; d=json.loads(sys.argv[1]); d["label"]=sys.argv[2]; d["args"]=sys.argv[3]; print(json.dumps(d))' \
        "$line" "$label" "$*" >> "$OUT"
}
for size in "--beads 100000 --steps 500" "--beads 1000000 --steps 60" \
    "--beads 100000 --steps 500 --scenario scenarios/mixture.toml"; do
    for _ in $(seq "$ROUNDS"); do
        [ -z "$OTHER" ] || one other "$OTHER" "" $size --threads 2
        one timed "$CEDEM" "" $size --threads 2
        one loads "$CEDEM" loads $size --threads 2
        one gathers "$CEDEM" gathers $size --threads 2
    done
done
python3 - "$OUT" <<'PY'
import collections, json, statistics, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
by = collections.defaultdict(list)
for r in rows:
    by[(r["args"], r["label"])].append(r)
for args in dict.fromkeys(r["args"] for r in rows):
    print(args)
    for label in ["other", "timed", "loads", "gathers"]:
        runs = by.get((args, label), [])
        if runs:
            rates = [r["bead_steps_per_second"] for r in runs]
            chose = collections.Counter(r["kernel"]["fetch"]["fetch"] for r in runs if "kernel" in r)
            print(f"  {label:8s} median {statistics.median(rates):.3e}  {dict(chose) or ''}")
PY
