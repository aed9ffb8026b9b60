#!/usr/bin/env python3
"""Sweep the inter-membrane friction μ with cedem.sweep and plot the final cell count against it.

    python examples/friction_sweep.py                 # μ = 0, 5, 10, 20 on scenarios/mixture.toml
    python examples/friction_sweep.py --quick         # a small tissue, seconds
    python examples/friction_sweep.py --mu 0,10,20 --seeds 3 --duration 1.0
    python examples/friction_sweep.py --scheduler tcp://HOST:8786   # the runs on a Dask cluster

Writes the sweep's spec ``OUT/friction_sweep.toml`` (μ in ``[grid]``, seeds 1..N) and runs it
with ``cedem.sweep`` into ``OUT/sweep/``: a run directory per μ and seed, ``sweep.csv`` (a row
per run), ``aggregate.csv`` and ``plots/`` (docs/ensembles.md). Then ``OUT/friction_sweep.png``:
the mean cell count against μ with the standard deviation over the seeds. The same command
again goes on where it stopped (finished runs are kept). μ is in force·time/length; mind the
stability limit ``dt·(γ + 4μ)/m < 1`` (with the mixture's dt = 1e-4, m = 0.02: μ < 50).
"""

import argparse
import json
import os
import sys

import cedem

HERE = os.path.dirname(os.path.abspath(__file__))
SCENARIO = os.path.join(HERE, os.pardir, "scenarios", "mixture.toml")

# A small tissue that grows and divides within a short time.
QUICK = {"initial.count": 8, "domain.size": [6.0, 6.0], "run.duration": 0.1}


def spec_text(scenario, mus, seeds, overrides):
    """The sweep spec (TOML) of friction values ``mus`` and seeds 1..``seeds``."""
    lines = [f"scenario = {json.dumps(os.path.abspath(scenario))}", f"seeds = {list(range(1, seeds + 1))}", "[set]"]
    lines += [f"{json.dumps(k)} = {json.dumps(v)}" for k, v in overrides.items()]
    lines += ["[grid]", f'"contact.friction" = {json.dumps(mus)}']
    return "\n".join(lines) + "\n"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default=SCENARIO, help="scenario file (default: scenarios/mixture.toml)")
    p.add_argument("--mu", default=None, help="comma-separated friction values (default: 0,5,10,20; --quick: 0,20)")
    p.add_argument("--seeds", type=int, default=1, help="seeds per value, 1..N (default: 1)")
    p.add_argument("--duration", type=float, default=None, help="simulated time of each run (default: the scenario's run.duration)")
    p.add_argument("--jobs", type=int, default=0, help="runs at once without --scheduler (default: one per core)")
    p.add_argument("--scheduler", default=None, help="address of a Dask scheduler to run the runs on")
    p.add_argument("--quick", action="store_true", help="8 cells in a 6×6 box for t = 0.1: a smoke test")
    p.add_argument("--out", default=os.path.join("out", "friction_sweep"), help="output directory")
    args = p.parse_args(argv)

    import matplotlib.pyplot as plt

    mus = [float(m) for m in (args.mu or ("0,20" if args.quick else "0,5,10,20")).split(",")]
    overrides = dict(QUICK) if args.quick else {}
    if args.duration is not None:
        overrides["run.duration"] = args.duration

    os.makedirs(args.out, exist_ok=True)
    spec = os.path.join(args.out, "friction_sweep.toml")
    with open(spec, "w") as f:
        f.write(spec_text(args.scenario, mus, args.seeds, overrides))
    client = None
    if args.scheduler:
        from distributed import Client

        client = Client(args.scheduler)
    table = cedem.sweep(spec, os.path.join(args.out, "sweep"), client=client, jobs=args.jobs)
    for _, row in table.iterrows():
        print(f"mu = {row['contact.friction']:g}, seed {row['seed']}: {row['status']}, "
              f"{row['cells.total']} cells at t = {row['time']:g}")

    done = table[table["status"].isin(["completed", "confluent"])]
    counts = done.groupby("contact.friction")["cells.total"].agg(["mean", "std"]).fillna(0.0)
    fig, ax = plt.subplots(figsize=(5, 4))
    ax.errorbar(counts.index, counts["mean"], yerr=counts["std"], marker="o", capsize=3)
    ax.set_xlabel("friction μ [force·time/length]")
    ax.set_ylabel(f"cells at t = {done['time'].max():g}")
    ax.set_title(f"{os.path.basename(args.scenario)}, {args.seeds} seed(s) per μ")
    fig.tight_layout()
    png_path = os.path.join(args.out, "friction_sweep.png")
    fig.savefig(png_path, dpi=120)
    print(f"written {os.path.join(args.out, 'sweep', 'sweep.csv')} and {png_path}")
    return 0 if len(done) == len(table) else 1


if __name__ == "__main__":
    sys.exit(main())
