#!/usr/bin/env bash
# The machine facts docs/performance.md quotes: clock rate of one core, triad bandwidth,
# the throughput of the 8-lane square root and division, and of an 8-lane gather.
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
grep -m1 'model name' /proc/cpuinfo | sed 's/^model name\s*: /cpu: /'
lscpu | grep -E '^L3 cache' || true
