#!/usr/bin/env bash
# cedem against LAMMPS (docs/performance.md, Figures): exports the benchmark tissue, checks the forces of
# step 0 against LAMMPS's, and times both on the same tissue with the same physics
# (pressure and friction off, k_A = 0: see bench/lammps/no-adhesion.toml).
#
#   bench/lammps/run.sh [BEADS ...]          (default: 10000 100000)
#   STEPS=200 OUT=out/lammps TABLE=200000 bench/lammps/run.sh 10000
#   ROUNDS=5 bench/lammps/run.sh 100000      (5 rounds of the four timed runs, alternating:
#                                            medians, and the median and range of the
#                                            per-round ratios; a shared machine's speed
#                                            drifts between runs, a round's pair less so)
set -euo pipefail
cd "$(dirname "$0")/../.."
sizes=("$@")
[ ${#sizes[@]} -gt 0 ] || sizes=(10000 100000)
STEPS=${STEPS:-200}
OUT=${OUT:-out/lammps}
TABLE=${TABLE:-200000}
ROUNDS=${ROUNDS:-1}
SCEN=bench/lammps/no-adhesion.toml

LMP=$(command -v lmp || command -v lmp_serial || true)
if [ -z "$LMP" ]; then
    apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y lammps
    LMP=$(dpkg -L lammps | grep -E '/bin/lmp(_serial|_mpi)?$' | head -1)
fi
# Debian's lmp is built with Open MPI (lmp -h: "MPI v3.1: Open MPI").
MPIRUN=$(command -v mpirun || true)
CEDEM=${CEDEM:-target/release/cedem}
[ -x "$CEDEM" ] || cargo build --release
echo "lammps: $LMP ($("$LMP" -h | grep -m1 'Large-scale' | sed 's/.*Simulator - //'))"

for n in "${sizes[@]}"; do
    d=$OUT/$n
    "$CEDEM" export --lammps "$d" --beads "$n" --steps "$STEPS" --table-intervals "$TABLE" --scenario "$SCEN"
    rm -f "$d"/bench.*.json "$d"/log.*
    # Each timing of cedem right before LAMMPS's with as many threads / ranks.
    for k in $(seq "$ROUNDS"); do
        "$CEDEM" bench --beads "$n" --steps "$STEPS" --threads 1 --scenario "$SCEN" > "$d/bench.1.$k.json"
        (cd "$d" && "$LMP" -in in.cedem -log "log.1.$k" -screen none && mv forces.dump forces.1.dump)
        "$CEDEM" bench --beads "$n" --steps "$STEPS" --threads 2 --scenario "$SCEN" > "$d/bench.2.$k.json"
        if [ -n "$MPIRUN" ]; then
            (cd "$d" && "$MPIRUN" --allow-run-as-root --oversubscribe -np 2 "$LMP" -in in.cedem -log "log.2.$k" -screen none \
                && mv forces.dump forces.2.dump)
        else
            echo "no mpirun: LAMMPS with 2 ranks skipped"
        fi
    done
done

python3 - "$OUT" "$ROUNDS" "${sizes[@]}" <<'PY'
import json, math, os, re, statistics, sys
out, rounds, sizes = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
def forces(path, dump=False):
    text = open(path).read()
    if dump:
        text = text.split("ITEM: ATOMS id fx fy\n")[1]
    f = {}
    for l in text.splitlines():
        if l.strip() and not l.startswith("#"):
            i, x, y = l.split()[:3]
            f[int(i)] = (float(x), float(y))
    return f
def loop(path):
    m = re.findall(r"Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms", open(path).read())
    t, p, s, n = m[-1]
    return int(p), float(t), int(s) * int(n) / float(t)
ok = True
rows = []
for n in sizes:
    d = os.path.join(out, n)
    c = forces(os.path.join(d, "forces.cedem"))
    fmax = max(math.hypot(*v) for v in c.values())
    for r in (1, 2):
        p = os.path.join(d, f"forces.{r}.dump")
        if not os.path.exists(p):
            continue
        l = forces(p, dump=True)
        assert sorted(l) == sorted(c), "same ids"
        diff = {i: math.hypot(c[i][0] - l[i][0], c[i][1] - l[i][1]) for i in c}
        big = [diff[i] / math.hypot(*c[i]) for i in c if math.hypot(*c[i]) >= 1e-3 * fmax]
        rel, ab = max(big), max(diff.values()) / fmax
        good = rel < 1e-9 and ab < 1e-9
        ok &= good
        print(f"forces {n} beads, {r} rank(s): max |dF|/|F| = {rel:.2e} over the {len(big)} of {len(c)} beads "
              f"with |F| >= 1e-3 max|F|; max |dF|/max|F| = {ab:.2e} ({'ok' if good else 'FAIL: > 1e-9'})")
    for t in (1, 2):
        ced, lam = [], []
        for k in range(1, rounds + 1):
            b = json.load(open(os.path.join(d, f"bench.{t}.{k}.json")))
            ced.append(b["without_friction_pressure"]["bead_steps_per_second"])
            log = os.path.join(d, f"log.{t}.{k}")
            lam.append(loop(log)[2] if os.path.exists(log) else float("nan"))
        ratios = [c / l for c, l in zip(ced, lam)]
        rows.append((b["beads"], t, statistics.median(ced), statistics.median(lam), ratios))
print()
if rounds == 1:
    print("| beads | threads / ranks | cedem bead-steps/s | LAMMPS atom-steps/s | cedem / LAMMPS |")
    print("|---:|---:|---:|---:|---:|")
    for b, t, c, l, r in rows:
        print(f"| {b} | {t} | {c:.3e} | {l:.3e} | {r[0]:.2f} |")
else:
    print(f"medians of {rounds} rounds; each round's cedem and LAMMPS runs one after the other")
    print("| beads | threads / ranks | cedem bead-steps/s | LAMMPS atom-steps/s | ratio of the medians | median of the rounds' ratios | rounds' ratios |")
    print("|---:|---:|---:|---:|---:|---:|---|")
    for b, t, c, l, r in rows:
        each = ", ".join(f"{x:.2f}" for x in r)
        print(f"| {b} | {t} | {c:.3e} | {l:.3e} | {c / l:.2f} | {statistics.median(r):.2f} | {each} |")
sys.exit(0 if ok else 1)
PY
