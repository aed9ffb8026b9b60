#!/usr/bin/env bash
# One binary, its force loop fetching scattered values by gathers and by plain loads
# (`cedem bench --fetch`), side by side: one thread each, pinned to the two cores and
# swapped every round; prints each round's ratio loads / gathers (docs/performance.md,
# Sixth session).
#
#   bench/experiments/fetch.sh [ROUNDS] [-- BENCH ARGS]
#   bench/experiments/fetch.sh 4 -- --beads 100000 --steps 300 --scenario bench/lammps/no-adhesion.toml
set -euo pipefail
cd "$(dirname "$0")/../.."
rounds=${1:-4}
shift || true
[ "${1:-}" = "--" ] && shift
args=("$@")
[ ${#args[@]} -gt 0 ] || args=(--beads 100000 --steps 300)
CEDEM=${CEDEM:-target/release/cedem}
[ -x "$CEDEM" ] || cargo build --release
d=$(mktemp -d)
for r in $(seq "$rounds"); do
    if [ $((r % 2)) = 1 ]; then a=0; b=1; else a=1; b=0; fi
    taskset -c $a "$CEDEM" bench --threads 1 --fetch loads "${args[@]}" > "$d/loads.json" &
    taskset -c $b "$CEDEM" bench --threads 1 --fetch gathers "${args[@]}" > "$d/gathers.json"
    wait
    python3 - "$d" <<'PY'
import json, sys
l, g = (json.load(open(f"{sys.argv[1]}/{k}.json")) for k in ("loads", "gathers"))
bare = lambda d: d["without_friction_pressure"]["bead_steps_per_second"]
print(f"loads / gathers: {l['bead_steps_per_second'] / g['bead_steps_per_second']:.3f} (all terms), "
      f"{bare(l) / bare(g):.3f} (no friction, no pressure); loads {l['bead_steps_per_second']:.3g}, "
      f"gathers {g['bead_steps_per_second']:.3g} bead-steps/s")
PY
done
rm -r "$d"
