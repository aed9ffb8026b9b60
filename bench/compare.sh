#!/usr/bin/env bash
# Rebuilds a tried-and-removed variant (or a timing-only build) of the step and times it
# against the commit it was made from, alternating the two binaries (docs/performance.md).
#
#   bench/experiments/run.sh PATCH BASE [ROUNDS] [-- BENCH ARGS]
#   bench/experiments/run.sh bench/experiments/packed-pairs.patch 581b4f5 6 -- --beads 100000 --steps 200 --threads 1
#
# PATCH may also be a commit (the variant is that commit: two versions of cedem) or `-`
# (the variant is BASE itself: how far the method's ratio strays from 1).
#
# Builds BASE and BASE + PATCH in git worktrees under ${WORK:-target/experiments}, then
# runs `cedem bench ARGS` ROUNDS times for each, alternating, and prints the medians of
# bead_steps_per_second (all terms, and without friction and pressure; with --growing, of
# the growing tissue, and growing_over_static).
#
# PAIRED=1: runs the two at the same time instead, one thread each, pinned to cores 0
# and 1 (swapped every round), and prints the median of the per-round ratios
# variant / base. Both see the same phase of a noisy machine, so the ratio is much
# steadier than alternating runs (±3% against ±20%); ARGS must not set --threads. Each
# round's two JSON lines are appended to $work/paired.jsonl.
set -euo pipefail
cd "$(dirname "$0")/../.."
# BASE and a commit PATCH resolve here, not in the worktrees (where HEAD is their own).
variant=$1; base=$(git rev-parse --verify "$2^{commit}"); shift 2
patch=""; commit=$base
if [ "$variant" = - ]; then :
elif [ -f "$variant" ]; then patch=$(realpath "$variant")
else commit=$(git rev-parse --verify "$variant^{commit}"); fi
rounds=5
if [ $# -gt 0 ] && [ "$1" != "--" ]; then rounds=$1; shift; fi
[ "${1:-}" = "--" ] && shift
args=("$@"); [ ${#args[@]} -gt 0 ] || args=(--beads 100000 --steps 200 --threads 1)
work=${WORK:-target/experiments}
mkdir -p "$work"
build() { # dir, commit, patch (or empty)
    local d=$work/$1
    [ -d "$d" ] || git worktree add -q --detach "$d" "$2"
    git -C "$d" checkout -q --force "$2"
    if [ -n "$3" ]; then git -C "$d" apply "$3"; fi
    (cd "$d" && cargo build --release --quiet)
    echo "$d/target/release/cedem"
}
a=$(build base "$base" ""); b=$(build variant "$commit" "$patch")
if [ "${PAIRED:-0}" = 1 ]; then
    ratios=()
    for r in $(seq "$rounds"); do
        ca=$((r % 2)); cb=$((1 - ca))
        taskset -c $ca "$a" bench "${args[@]}" --threads 1 > "$work/a.json" &
        taskset -c $cb "$b" bench "${args[@]}" --threads 1 > "$work/b.json" &
        wait
        echo "base $(cat "$work/a.json")" >> "$work/paired.jsonl"
        echo "variant $(cat "$work/b.json")" >> "$work/paired.jsonl"
        ratios+=("$(python3 -c '
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:])
k = "bead_steps_per_second"
if "growing" in a:  # --growing: the growing tissue, and its ratio to the static step
    print(b["growing"][k] / a["growing"][k], b["growing_over_static"] / a["growing_over_static"])
else:
    print(b[k] / a[k], b["without_friction_pressure"][k] / a["without_friction_pressure"][k])' "$work/a.json" "$work/b.json")")
    done
    printf '%s\n' "${ratios[@]}" | python3 -c '
import statistics, sys
r = [tuple(map(float, l.split())) for l in sys.stdin]
print("variant / base, run side by side: median %.3f (all terms; --growing: the growing tissue), %.3f (no friction, no pressure; --growing: growing / static), %d rounds: %s"
      % (statistics.median(a for a, _ in r), statistics.median(b for _, b in r), len(r), " ".join("%.3f" % b for _, b in r)))'
    exit 0
fi
out=$(mktemp)
for _ in $(seq "$rounds"); do
    for bin in "$a" "$b"; do echo "$bin $("$bin" bench "${args[@]}")" >> "$out"; done
done
python3 - "$out" "$a" "$b" <<'PY'
import json, statistics, sys
out, a, b = sys.argv[1:]
runs = {a: [], b: []}
for line in open(out):
    bin, js = line.split(" ", 1)
    d = json.loads(js)
    if "growing" in d:  # --growing
        runs[bin].append((d["growing"]["bead_steps_per_second"], d["growing_over_static"]))
    else:
        runs[bin].append((d["bead_steps_per_second"], d["without_friction_pressure"]["bead_steps_per_second"]))
growing = "growing" in d
for name, bin in (("base", a), ("variant", b)):
    v = runs[bin]
    if growing:
        print(f"{name:8s} median {statistics.median(x for x, _ in v):.3g} bead-steps/s (growing tissue), "
              f"growing / static {statistics.median(y for _, y in v):.3f} ({' '.join('%.3f' % y for _, y in v)}), {len(v)} runs")
    else:
        print(f"{name:8s} median {statistics.median(x for x, _ in v):.3g} bead-steps/s (all terms), "
              f"{statistics.median(y for _, y in v):.3g} (no friction, no pressure), {len(v)} runs")
PY
