#!/usr/bin/env python3
"""The cost of a Python rule called at every division check of the mixture.

    python bench/rules.py [--duration 0.6] [--rounds 5] [--threads 2] [--death-area 0.2] [--death-duration 0.5]
    python bench/rules.py --instructions [--duration 2.0] [--jobs 2]

Runs scenarios/mixture.toml in memory (``Simulation.run``) for ``--duration``
with no rule, and with a rule that only reads ``sim.time`` (the cost of the
rule point: the recorded contact forces, the hand-over of the state, the
call); then with the
built-in ``[death]`` on, and with that rule written in Python instead, on
``sim.ids()`` and ``sim.areas()`` (a user column, removals) and on
``sim.cells()`` (every measure of every cell: the tessellation, the
coverage). Each Python death rule is compared with the built-in one, whose
checksum it gives.

By default the variants alternate within each round, and it prints the
median wall time of each, its overhead over the variant it is compared with,
and the median over the rounds of each round's ratio to that round's run of
that variant (which the machine's drift between rounds moves less).

``--instructions`` counts instead the instructions each variant executes on
one thread under ``valgrind --tool=callgrind`` (minutes a variant for the
whole mixture; ``--jobs`` at once), less those of loading the scenario
(a run of duration 0), which no rule changes: a count that a shared,
noisy machine does not move (with the lane loops' fetch fixed to loads,
``CEDEM_FETCH``, which the run would otherwise choose by timing). ``--only NAME`` runs one variant once, on
``--threads``, and prints its checksum and deaths (what ``--instructions``
runs).
"""

import argparse
import os
import re
import statistics
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

import cedem

SCENARIO = str(Path(__file__).resolve().parents[1] / "scenarios" / "mixture.toml")
# The mixture's parameters: the [death] threshold [length²] and duration
# [time] of the built-in rule and its copy (--death-area, --death-duration
# change both), and the division interval [time] (the rule points).
MIXTURE = cedem.Simulation.from_file(SCENARIO).parameters()
DEATH = {k: MIXTURE["death"][k] for k in ("area", "duration")}


def division_checks(duration):
    """The division checks (and rule points) of a run of `duration`."""
    return round(duration / MIXTURE["division"]["interval"])


def nothing(sim):
    sim.time


def death_rule(ids_and_areas):
    """The built-in [death] rule in Python, on the ids and areas that
    `ids_and_areas(sim)` reads: a cell below DEATH["area"] for
    DEATH["duration"] is removed, its clock in cell_data["below_since"]."""

    def death(sim):
        ids, area = ids_and_areas(sim)
        below = area < DEATH["area"]
        since = sim.cell_data["below_since"] if "below_since" in sim.cell_data else np.full(len(below), np.nan)
        since = np.where(below, np.where(np.isnan(since), sim.time, since), np.nan)
        sim.cell_data["below_since"] = since
        dead = below & (sim.time - since >= DEATH["duration"] - 1e-12)
        if dead.any():
            sim.remove_cells(ids[dead])

    return death


def measured(sim):
    """Ids and areas from sim.cells(), which measures everything."""
    c = sim.cells()
    return c["id"], c["area"]


# Each variant: its rule, whether the built-in [death] is on, and the variant
# it is compared with (the same biology: the same checksum).
VARIANTS = {
    "none": (None, False, "none"),
    "empty": (nothing, False, "none"),
    "builtin": (None, True, "builtin"),
    "death": (death_rule(lambda sim: (sim.ids(), sim.areas())), False, "builtin"),
    "cells": (death_rule(measured), False, "builtin"),
}
LABELS = {
    "none": "no rule",
    "empty": "empty rule",
    "builtin": "[death] built in",
    "death": "death rule",
    "cells": "on cells()",
}


def one(name, duration, threads):
    """Runs variant `name` for `duration`; returns (wall seconds, checksum, deaths)."""
    rule, built_in, _ = VARIANTS[name]
    overrides = {"death.enabled": built_in, "death.area": DEATH["area"], "death.duration": DEATH["duration"]}
    sim = cedem.Simulation.from_file(SCENARIO, overrides=overrides, threads=threads)
    if rule:
        sim.add_rule(rule)
    t0 = time.perf_counter()
    sim.run(duration)
    return time.perf_counter() - t0, sim.checksum(), sim.summary()["deaths"]


def instructions(name, duration):
    """The instructions of `--only name` on one thread under callgrind, and its checksum."""
    cmd = ["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null",
           sys.executable, __file__, "--only", name, "--duration", str(duration), "--threads", "1",
           "--death-area", str(DEATH["area"]), "--death-duration", str(DEATH["duration"])]
    # numpy's BLAS threads start with the interpreter; one is enough here.
    # The lane loops' fetch is otherwise chosen by timing (the same bits
    # either way), which under callgrind would pick one or the other.
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", CEDEM_FETCH="loads")
    p = subprocess.run(cmd, capture_output=True, text=True, env=env)
    refs = re.search(r"I\s+refs:\s+([\d,]+)", p.stderr)
    if p.returncode != 0 or not refs:
        sys.exit(f"{' '.join(cmd)} failed:\n{p.stderr[-2000:]}")
    checksum, deaths = p.stdout.split()[-2:]
    return int(refs.group(1).replace(",", "")), checksum, int(deaths)


def count(a):
    checks = division_checks(a.duration)
    jobs = {"load": ("none", 0.0), **{name: (name, a.duration) for name in VARIANTS}}
    with ThreadPoolExecutor(a.jobs) as pool:
        done = dict(zip(jobs, pool.map(lambda j: instructions(*j), jobs.values())))
    load = done["load"][0]
    print(f"mixture, {a.duration} time units ({checks} division checks), 1 thread, "
          f"instructions under callgrind, less {load:.3e} to load the scenario:")
    for name, (_, _, against) in VARIANTS.items():
        n, checksum, deaths = done[name]
        base = done[against][0] - load
        print(f"  {LABELS[name]:16s} {n - load:.4e}  ({100 * ((n - load) / base - 1):+.2f}% over "
              f"{LABELS[against]})  checksum {checksum}  deaths {deaths}")


def timed(a):
    times = {name: [] for name in VARIANTS}
    sums, deaths = {}, {}
    for _ in range(a.rounds):
        for name in VARIANTS:
            t, sums[name], deaths[name] = one(name, a.duration, a.threads)
            times[name].append(t)
    checks = division_checks(a.duration)
    print(f"mixture, {a.duration} time units ({checks} division checks), {a.threads} threads, "
          f"median of {a.rounds}:")
    for name, ts in times.items():
        against = VARIANTS[name][2]
        m, base = statistics.median(ts), statistics.median(times[against])
        ratios = [t / b for t, b in zip(ts, times[against])]
        r = statistics.median(ratios)
        spread = f"{100 * (min(ratios) - 1):+.0f}% to {100 * (max(ratios) - 1):+.0f}%"
        print(f"  {LABELS[name]:16s} {m:7.3f} s  ({100 * (m / base - 1):+.1f}% over {LABELS[against]}; "
              f"per round {100 * (r - 1):+.1f}%, {spread})  checksum {sums[name]}  deaths {deaths[name]}")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=None,
                   help="simulated time [time] (default 0.6; 2.0, the whole mixture, with --instructions)")
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--instructions", action="store_true", help="count instructions under callgrind")
    p.add_argument("--jobs", type=int, default=2, help="callgrind runs at once (--instructions)")
    p.add_argument("--only", choices=sorted(VARIANTS), help="run one variant once; print its checksum and deaths")
    p.add_argument("--death-area", type=float, default=DEATH["area"], help="death.area [length²]")
    p.add_argument("--death-duration", type=float, default=DEATH["duration"], help="death.duration [time]")
    a = p.parse_args()
    DEATH.update(area=a.death_area, duration=a.death_duration)
    if a.duration is None:
        a.duration = 2.0 if a.instructions else 0.6
    if a.only:
        _, checksum, deaths = one(a.only, a.duration, a.threads)
        print(checksum, deaths)
    elif a.instructions:
        count(a)
    else:
        timed(a)


if __name__ == "__main__":
    main()
