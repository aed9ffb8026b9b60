#!/usr/bin/env bash
# The size table of docs/performance.md: `cedem bench` at 10^4 .. 10^7 beads,
# 1 and 2 threads, medians of ROUNDS runs (one run at 10^7), the least-squares exponent
# of the cost per step against N at 2 threads, the 2-thread / 1-thread ratio at 10^6
# beads from alternating runs, and the peak RSS per bead.
#
#   bench/scaling/run.sh                 (ROUNDS=3, sizes 1e4 1e5 1e6 1e7)
#   ROUNDS=5 SIZES="10000 100000" bench/scaling/run.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
ROUNDS=${ROUNDS:-3}
SIZES=${SIZES:-"10000 100000 1000000 10000000"}
OUT=${OUT:-out/scaling}
CEDEM=${CEDEM:-target/release/cedem}
[ -x "$CEDEM" ] || cargo build --release
mkdir -p "$OUT"
: > "$OUT/runs.jsonl"
steps_for() { case $1 in 10000) echo 200 ;; 100000) echo 200 ;; 1000000) echo 60 ;; *) echo 20 ;; esac; }
for n in $SIZES; do
    s=$(steps_for "$n")
    r=$ROUNDS
    [ "$n" -ge 10000000 ] && r=1
    for k in $(seq "$r"); do
        for t in 1 2; do
            [ "$n" -ge 10000000 ] && [ "$t" = 1 ] && continue
            "$CEDEM" bench --beads "$n" --steps "$s" --threads "$t" 2>/dev/null | tail -1 >> "$OUT/runs.jsonl"
        done
    done
done
python3 - "$OUT/runs.jsonl" <<'PY'
import json, math, statistics, sys
runs = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
key = lambda r: (r["beads"], r["threads"])
groups = {}
for r in runs:
    groups.setdefault(key(r), []).append(r)
print("| beads | threads | runs | bead-steps/s (all terms) | bead-steps/s (no friction, no pressure) | ms per step | peak RSS / bead |")
print("|---:|---:|---:|---:|---:|---:|---:|")
cost = {}
for (n, t), rs in sorted(groups.items()):
    a = statistics.median(r["bead_steps_per_second"] for r in rs)
    b = statistics.median(r["without_friction_pressure"]["bead_steps_per_second"] for r in rs)
    rss = statistics.median(r["peak_rss_bytes"] for r in rs) / n
    ms = 1e3 * n / a
    if t == 2:
        cost[n] = ms
    print(f"| {n} | {t} | {len(rs)} | {a:.3e} | {b:.3e} | {ms:.3f} | {rss:.1f} B |")
if len(cost) >= 2:
    xs = [math.log(n) for n in cost]; ys = [math.log(c) for c in cost.values()]
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    e = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)
    print(f"\ncost per step at 2 threads ~ N^{e:.3f} over N = {sorted(cost)}")
m = [r for r in runs if r["beads"] > 500000 and r["beads"] < 5000000]
one = [r["bead_steps_per_second"] for r in m if r["threads"] == 1]
two = [r["bead_steps_per_second"] for r in m if r["threads"] == 2]
if one and two:
    ratios = [b / a for a, b in zip(one, two)]
    print("2 threads / 1 thread at 1e6 (alternating pairs): " + ", ".join(f"{x:.2f}" for x in ratios)
          + f"; median {statistics.median(ratios):.2f}")
PY
