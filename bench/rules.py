#!/usr/bin/env python3
"""The cost of a Python rule called at every division check of the mixture.

    python bench/rules.py [--duration 0.6] [--rounds 5] [--threads 2]

Runs scenarios/mixture.toml in memory (``Simulation.run``) for ``--duration``
with no rule, with a rule that only reads ``sim.time`` (the cost of the rule
point: the recorded contact forces, the hand-over of the state, the call), and
with the built-in death rule written in Python (``sim.cells()``, a user column,
removals), alternating, and prints the median wall time of each and the
overhead over no rule.
"""

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

import cedem

SCENARIO = str(Path(__file__).resolve().parents[1] / "scenarios" / "mixture.toml")


def nothing(sim):
    sim.time


def death(sim):
    c = sim.cells()
    below = c["area"] < 0.2
    since = sim.cell_data["below_since"] if "below_since" in sim.cell_data else np.full(len(below), np.nan)
    since = np.where(below, np.where(np.isnan(since), sim.time, since), np.nan)
    sim.cell_data["below_since"] = since
    dead = below & (sim.time - since >= 0.5 - 1e-12)
    if dead.any():
        sim.remove_cells(c["id"][dead])


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=0.6)
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--threads", type=int, default=2)
    a = p.parse_args()
    times = {"no rule": [], "empty rule": [], "death rule": []}
    sums = {}
    for _ in range(a.rounds):
        for name, rule in [("no rule", None), ("empty rule", nothing), ("death rule", death)]:
            sim = cedem.Simulation.from_file(SCENARIO, overrides={"death.enabled": False}, threads=a.threads)
            if rule:
                sim.add_rule(rule)
            t0 = time.perf_counter()
            sim.run(a.duration)
            times[name].append(time.perf_counter() - t0)
            sums[name] = sim.checksum()
    base = statistics.median(times["no rule"])
    checks = round(a.duration / 0.03)
    print(f"mixture, {a.duration} time units ({checks} division checks), {a.threads} threads, "
          f"median of {a.rounds}:")
    for name, ts in times.items():
        m = statistics.median(ts)
        print(f"  {name:10s} {m:7.3f} s  ({100 * (m / base - 1):+.1f}%)  checksum {sums[name]}")


if __name__ == "__main__":
    main()
