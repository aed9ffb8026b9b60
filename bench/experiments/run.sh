#!/usr/bin/env bash
# Rebuilds a tried-and-removed variant (or a timing-only build) of the step and times it
# against the commit it was made from, alternating the two binaries (docs/performance.md).
#
#   bench/experiments/run.sh PATCH BASE [ROUNDS] [-- BENCH ARGS]
#   bench/experiments/run.sh bench/experiments/packed-pairs.patch 581b4f5 6 -- --beads 100000 --steps 200 --threads 1
#
# Builds BASE and BASE + PATCH in git worktrees under ${WORK:-target/experiments}, then
# runs `cedem bench ARGS` ROUNDS times for each, alternating, and prints the medians of
# bead_steps_per_second (all terms, and without friction and pressure).
set -euo pipefail
cd "$(dirname "$0")/../.."
patch=$(realpath "$1"); base=$2; shift 2
rounds=5
if [ $# -gt 0 ] && [ "$1" != "--" ]; then rounds=$1; shift; fi
[ "${1:-}" = "--" ] && shift
args=("$@"); [ ${#args[@]} -gt 0 ] || args=(--beads 100000 --steps 200 --threads 1)
work=${WORK:-target/experiments}
mkdir -p "$work"
build() { # dir, with patch?
    local d=$work/$1
    [ -d "$d" ] || git worktree add -q --detach "$d" "$base"
    git -C "$d" checkout -q --force "$base"
    [ "$2" = yes ] && git -C "$d" apply "$patch"
    (cd "$d" && cargo build --release --quiet)
    echo "$d/target/release/cedem"
}
a=$(build base no); b=$(build variant yes)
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
    runs[bin].append((d["bead_steps_per_second"], d["without_friction_pressure"]["bead_steps_per_second"]))
for name, bin in (("base", a), ("variant", b)):
    v = runs[bin]
    print(f"{name:8s} median {statistics.median(x for x, _ in v):.3g} bead-steps/s (all terms), "
          f"{statistics.median(y for _, y in v):.3g} (no friction, no pressure), {len(v)} runs")
PY
