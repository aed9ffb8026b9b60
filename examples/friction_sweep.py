#!/usr/bin/env python3
"""Sweep the inter-membrane friction μ and plot the final cell count against it.

    python examples/friction_sweep.py                 # μ = 0, 5, 10, 20 on scenarios/mixture.toml
    python examples/friction_sweep.py --quick         # a small tissue, seconds
    python examples/friction_sweep.py --mu 0,10,20 --seeds 3 --duration 1.0

Each point is ``cedem.Simulation.from_file(SCENARIO, overrides={"contact.friction": μ},
seed=s)`` run to its duration (the package in ``python/``: ``pip install ./python``).
Writes ``friction_sweep.csv`` (one row per μ and seed: cells in total and per type,
coverage) and ``friction_sweep.png`` (mean cell count against μ, with the spread of the
seeds) into ``--out``. μ is in force·time/length; mind the stability limit
``dt·(γ + 4μ)/m < 1`` (with the mixture's dt = 1e-4, m = 0.02: μ < 50).
"""

import argparse
import csv
import os
import sys

import numpy as np

import cedem

HERE = os.path.dirname(os.path.abspath(__file__))
SCENARIO = os.path.join(HERE, os.pardir, "scenarios", "mixture.toml")

# A small tissue that grows and divides within a short time.
QUICK = {"initial.count": 8, "domain.size": [6.0, 6.0], "run.duration": 0.1}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default=SCENARIO, help="scenario file (default: scenarios/mixture.toml)")
    p.add_argument("--mu", default=None, help="comma-separated friction values (default: 0,5,10,20; --quick: 0,20)")
    p.add_argument("--seeds", type=int, default=1, help="seeds per value, 1..N (default: 1)")
    p.add_argument("--duration", type=float, default=None, help="simulated time of each run (default: the scenario's run.duration)")
    p.add_argument("--threads", type=int, default=0, help="worker threads (default: all cores)")
    p.add_argument("--quick", action="store_true", help="8 cells in a 6×6 box for t = 0.1: a smoke test")
    p.add_argument("--out", default=os.path.join("out", "friction_sweep"), help="output directory")
    args = p.parse_args(argv)

    import matplotlib.pyplot as plt

    mus = [float(m) for m in (args.mu or ("0,20" if args.quick else "0,5,10,20")).split(",")]
    overrides = dict(QUICK) if args.quick else {}
    if args.duration is not None:
        overrides["run.duration"] = args.duration

    os.makedirs(args.out, exist_ok=True)
    rows = []
    for mu in mus:
        for seed in range(1, args.seeds + 1):
            sim = cedem.Simulation.from_file(
                args.scenario, overrides={**overrides, "contact.friction": mu}, seed=seed, threads=args.threads
            )
            sim.run()
            s = sim.summary()
            row = {"mu": mu, "seed": seed, "time": s["time"], "cells": s["cells"]["total"]}
            row.update({name: s["cells"][name] for name in sim.types})
            row["coverage"] = s["coverage"]
            rows.append(row)
            print(f"mu = {mu:g}, seed {seed}: {row['cells']} cells at t = {s['time']:g}")

    csv_path = os.path.join(args.out, "friction_sweep.csv")
    with open(csv_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)

    counts = np.array([[r["cells"] for r in rows if r["mu"] == mu] for mu in mus], dtype=float)
    fig, ax = plt.subplots(figsize=(5, 4))
    ax.errorbar(mus, counts.mean(axis=1), yerr=counts.std(axis=1), marker="o", capsize=3)
    ax.set_xlabel("friction μ [force·time/length]")
    ax.set_ylabel(f"cells at t = {rows[0]['time']:g}")
    ax.set_title(f"{os.path.basename(args.scenario)}, {args.seeds} seed(s) per μ")
    fig.tight_layout()
    png_path = os.path.join(args.out, "friction_sweep.png")
    fig.savefig(png_path, dpi=120)
    print(f"written {csv_path} and {png_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
