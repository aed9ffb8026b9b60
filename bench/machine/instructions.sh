#!/usr/bin/env bash
# Instructions per bead-step of `cedem bench`, counted by valgrind's cachegrind: a figure
# that does not depend on the machine's load, for comparing two builds on a noisy machine
# where timings scatter by ±15% (docs/performance.md, How to measure).
#
#   bench/machine/instructions.sh [BIN ...]      (default: target/release/cedem)
#   BEADS=10000 SCENARIO=bench/lammps/no-adhesion.toml bench/machine/instructions.sh a b
#
# Runs each binary's benchmark twice, with 20 and 40 timed steps (5 untimed steps before
# each of its two timings either way), so the difference is 20 steps with all terms and 20
# without friction and pressure; prints the instructions per bead-step of those 40 steps.
# The scattered fetches are pinned to plain loads (CEDEM_FETCH=loads), so the timed probe
# does not choose differently between runs. TOP=N also prints the N functions with the most
# instructions per bead-step (inlined code counted in its caller, by cg_annotate). Installs
# valgrind when it is missing.
set -euo pipefail
cd "$(dirname "$0")/../.."
command -v valgrind > /dev/null || { sudo -n apt-get install -y valgrind || apt-get install -y valgrind; } > /dev/null
beads=${BEADS:-10000}
scenario=${SCENARIO:-bench/lammps/no-adhesion.toml}
[ $# -gt 0 ] || set -- target/release/cedem
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for bin in "$@"; do
    declare -A refs=()
    for steps in 20 40; do
        out=$(CEDEM_FETCH=loads valgrind --tool=cachegrind --cache-sim=no --cachegrind-out-file="$work/cg.$steps" \
            "$bin" bench --beads "$beads" --steps "$steps" --threads 1 --scenario "$scenario" --quiet 2>&1)
        refs[$steps]=$(echo "$out" | grep -oE "I +refs: +[0-9,]+" | grep -oE "[0-9,]+$" | tr -d ,)
        n=$(echo "$out" | grep -oE '"beads":[0-9]+' | grep -oE "[0-9]+$")
        [ "${TOP:-0}" -gt 0 ] && cg_annotate --show-percs=no "$work/cg.$steps" > "$work/fn.$steps" 2> /dev/null
    done
    python3 -c "import sys; a, b, n = map(int, sys.argv[2:]); print('%s: %.1f instructions per bead-step (%d beads)' % (sys.argv[1], (b - a) / (40 * n), n))" \
        "$bin" "${refs[20]}" "${refs[40]}" "$n"
    [ "${TOP:-0}" -gt 0 ] && python3 - "$work/fn.20" "$work/fn.40" "$n" "$TOP" <<'PY'
import collections, re, sys
def per_function(path):
    c = collections.Counter()
    for line in open(path):
        m = re.match(r"\s*([0-9,]+)\s+\S+?:(.*)", line)
        if m:
            c[m.group(2).strip()] += int(m.group(1).replace(",", ""))
    return c
a, b = per_function(sys.argv[1]), per_function(sys.argv[2])
n, top = int(sys.argv[3]), int(sys.argv[4])
d = {k: b[k] - a.get(k, 0) for k in b}
for k, v in sorted(d.items(), key=lambda kv: -kv[1])[:top]:
    print("  %6.1f  %s" % (v / (40 * n), k[:100]))
PY
done
