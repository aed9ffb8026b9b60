#!/usr/bin/env bash
# The machine facts docs/performance.md quotes: clock rate of one core, triad bandwidth,
# the throughput of the 8-lane square root and division, and of an 8-lane gather (AVX-512
# machines), and of the 4-lane and scalar square root and division (AVX2 machines).
set -euo pipefail
cd "$(dirname "$0")"
d=$(mktemp -d)
gcc -O1 clock.c -o "$d/clock" && "$d/clock"
gcc -O2 -fopenmp triad.c -o "$d/triad" && "$d/triad"
# The two probes below are AVX-512 code; a CPU without it (AVX2 only: cedem runs its
# four-lane loop there) would stop them with an illegal instruction.
if grep -qw avx512f /proc/cpuinfo; then
    gcc -O2 -mavx512f divider.c -o "$d/divider" && "$d/divider"
    gcc -O2 -mavx512f -mavx512dq gather.c -o "$d/gather" && "$d/gather"
else
    echo "no AVX-512: the 8-lane divider and gather probes skipped"
fi
if grep -qw avx2 /proc/cpuinfo; then
    # (no auto-vectorising: the scalar chains must stay scalar)
    gcc -O2 -fno-tree-vectorize -mavx2 divider4.c -o "$d/divider4" && "$d/divider4"
fi
grep -m1 'model name' /proc/cpuinfo | sed 's/^model name\s*: /cpu: /'
lscpu | grep -E '^L3 cache' || true
