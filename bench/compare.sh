#!/usr/bin/env bash
# Times two builds of cedem against each other with `cedem bench` (docs/performance.md,
# How to measure): two commits, or a commit and a patch on it.
#
#   bench/compare.sh VARIANT BASE [ROUNDS] [-- BENCH ARGS]
#   PAIRED=1 bench/compare.sh HEAD 17b83d0 8 -- --beads 100000 --steps 600
#   git show 17b83d0:bench/experiments/bonds-ahead-four.patch > /tmp/p.patch
#   PAIRED=1 bench/compare.sh /tmp/p.patch 19072ec 6 -- --beads 100000 --steps 600
#
# VARIANT is a commit, a patch file (the variant is BASE with it applied), `-` (the
# variant is BASE itself: how far the method's ratio strays from 1), or a built cedem
# binary; BASE is a commit or a built binary (used as they are, nothing built).
#
# Builds BASE and the variant in git worktrees under ${WORK:-target/compare}, then runs
# `cedem bench ARGS` ROUNDS times for each (default 5), alternating, and prints the
# medians of bead_steps_per_second (all terms, and without friction and pressure; with
# --growing, of the growing tissue, and growing_over_static).
#
# PAIRED=1: runs the two at the same time instead, one thread each, pinned to cores 0
# and 1 (swapped every round), and prints the median of the per-round ratios
# variant / base. Both see the same phase of a noisy machine, so the ratio is much
# steadier than alternating runs (±3% against ±20%); ARGS must not set --threads. Each
# round's two JSON lines are appended to $WORK/paired.jsonl.
#
# The worktrees stay registered for the next run; `git worktree remove --force
# target/compare/base` (and `.../variant`) removes them.
set -euo pipefail
cd "$(dirname "$0")/.."
# BASE and a commit VARIANT resolve here, not in the worktrees (where HEAD is their own).
# A built binary (an executable file) is taken as it is.
is_bin() { [ -f "$1" ] && [ -x "$1" ]; }
variant=$1; base=$2; shift 2
rounds=5
if [ $# -gt 0 ] && [ "$1" != "--" ]; then rounds=$1; shift; fi
[ "${1:-}" = "--" ] && shift
args=("$@"); [ ${#args[@]} -gt 0 ] || args=(--beads 100000 --steps 200 --threads 1)
work=${WORK:-target/compare}
mkdir -p "$work"
build() { # dir, commit, patch (or empty)
    local d=$work/$1
    [ -d "$d" ] || git worktree add -q --detach "$d" "$2"
    git -C "$d" checkout -q --force "$2"
    if [ -n "$3" ]; then git -C "$d" apply "$3"; fi
    (cd "$d" && cargo build --release --quiet)
    echo "$d/target/release/cedem"
}
if is_bin "$base"; then a=$(realpath "$base"); base=""
else base=$(git rev-parse --verify "$base^{commit}"); a=$(build base "$base" ""); fi
if is_bin "$variant"; then b=$(realpath "$variant")
elif [ "$variant" = - ]; then
    [ -n "$base" ] || { echo "VARIANT - needs a commit as BASE" >&2; exit 2; }
    b=$(build variant "$base" "")
elif [ -f "$variant" ]; then
    [ -n "$base" ] || { echo "a patch needs a commit as BASE" >&2; exit 2; }
    b=$(build variant "$base" "$(realpath "$variant")")
else b=$(build variant "$(git rev-parse --verify "$variant^{commit}")" ""); fi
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
