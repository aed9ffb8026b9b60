#!/usr/bin/env bash
# Where a hot function's cycles go on the AVX2 machine's pipes, by static analysis: the
# function's most executed straight path, found by counting each instruction's executions
# (valgrind's callgrind), is fed to llvm-mca for Zen 3, which prints the cycles per pass
# it predicts and the work of each floating-point pipe by instruction. On Zen 3 the square
# roots, divisions and the lane-crossing shuffles (vperm2f128, vpermpd) share one pipe
# (FP1 here): docs/performance.md, What bounds a step.
#
#   bench/machine/mca.sh [FUNCTION [RANK]] [BIN]
#   bench/machine/mca.sh cedem::forces::four::chunk 2       # the sums' main path
#   bench/machine/mca.sh cedem::forces::four::pair_forces 1 # a block of eight pairs
#
# RANK picks the path by execution count (1: the most executed instructions, often an
# inner loop; 2: the next). BEADS and SCENARIO as for instructions.sh. Installs valgrind
# and llvm when missing.
set -euo pipefail
cd "$(dirname "$0")/../.."
fn=${1:-cedem::forces::four::chunk}
rank=${2:-2}
bin=${3:-target/release/cedem}
command -v valgrind > /dev/null || { sudo -n apt-get install -y valgrind || apt-get install -y valgrind; } > /dev/null
mca=$(command -v llvm-mca || ls /usr/bin/llvm-mca-* 2> /dev/null | head -1 || true)
if [ -z "$mca" ]; then
    { sudo -n apt-get install -y llvm || apt-get install -y llvm; } > /dev/null
    mca=$(command -v llvm-mca || ls /usr/bin/llvm-mca-* | head -1)
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# The function's address range (checked first), then each of its instructions'
# execution counts.
read -r start size < <(nm -S -C "$bin" | awk -v f="$fn" '{n=$0; sub(/^[^ ]+ [^ ]+ [^ ]+ /, "", n)} n == f {print $1, $2; exit}') || true
[ -n "${start:-}" ] || { echo "no function $fn in $bin (nm -C lists the names)" >&2; exit 1; }
CEDEM_FETCH=loads valgrind --tool=callgrind --dump-instr=yes --callgrind-out-file="$work/cg" \
    "$bin" bench --beads "${BEADS:-10000}" --steps 40 --threads 1 \
    --scenario "${SCENARIO:-bench/lammps/no-adhesion.toml}" --quiet > /dev/null 2>&1
objdump -d --no-show-raw-insn --start-address=0x"$start" \
    --stop-address=$(printf '0x%x' $((0x$start + 0x$size))) "$bin" > "$work/dis"
python3 - "$work/cg" "$fn" "$work/dis" "$rank" > "$work/block.s" <<'PY'
import collections, re, sys
cg, fn, dis, rank = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
counts, names, addr, cur, skip = collections.Counter(), {}, 0, None, False
for line in open(cg):
    m = re.match(r"c?fn=\((\d+)\)\s*(.*)", line.strip())
    if m:
        if m.group(2):
            names[m.group(1)] = m.group(2)
        if line.startswith("fn="):
            cur = names[m.group(1)]
        continue
    if line.startswith("calls="):
        skip = True
        continue
    if not line or not (line[0].isdigit() or line[0] in "+-*"):
        continue
    p = line.split()
    a = p[0]
    if a.startswith("0x"):
        addr = int(a, 16)
    elif a[0] in "+-":
        addr += int(a)
    if skip:
        skip = False
        continue
    if len(p) >= 3 and cur == fn:
        counts[addr] += int(p[2])
path = sorted(set(counts.values()), reverse=True)[rank - 1]
for line in open(dis):
    m = re.match(r"\s+([0-9a-f]+):\s+(.*)", line)
    if m and counts.get(int(m.group(1), 16)) == path:
        ins = re.sub(r"<[^>]*>|#.*", "", m.group(2)).strip()
        if not re.match(r"(j[a-z]+|call|nop|xchg)\b", ins):
            print(ins)
PY
echo "$fn, path $rank: $(wc -l < "$work/block.s") instructions"
"$mca" -mcpu=znver3 -iterations=100 "$work/block.s" > "$work/mca" 2>&1
grep -E "Total Cycles|Block RThroughput" "$work/mca" | sed 's/^/  /'
python3 - "$work/mca" <<'PY'
import collections, sys
# The pressure table's columns: [9] is Zn3FPP1, [10] Zn3FPP2 (see its Resources list).
lines = open(sys.argv[1]).read().split("Resource pressure by instruction:")[1].splitlines()
fp1, fp2 = collections.Counter(), collections.Counter()
for line in lines:
    p = line.split()
    if len(p) < 24 or p[0].startswith("["):
        continue
    v = lambda x: 0.0 if x == "-" else float(x)
    fp1[p[23]] += v(p[9])
    fp2[p[23]] += v(p[10])
print("  FP1 %.1f, FP2 %.1f cycles per pass; by instruction (FP1, FP2):" % (sum(fp1.values()), sum(fp2.values())))
for k, c in fp1.most_common(10):
    print("    %6.2f %6.2f  %s" % (c, fp2[k], k))
PY
