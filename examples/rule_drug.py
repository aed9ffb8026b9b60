#!/usr/bin/env python3
"""A drug that softens the inclusion's tumour cells at t = 1: tumour growth with and without it.

    python examples/rule_drug.py out/drug            # -> out/drug/tumour_growth.png
    python examples/rule_drug.py out/drug --small    # a small tissue, a short run (seconds)

Runs scenarios/inclusion.toml twice with ``cedem.run``: once as it is, once
with a rule that, from ``--at`` on, halves the bond stiffness of every
tumour (``soft``) cell (``stiffness_factor = --factor``; daughters inherit
it). Plots the number of tumour cells over time of both runs.
"""

import argparse
import os
from pathlib import Path

import numpy as np

import cedem

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "inclusion.toml"
SMALL = {"domain.size": [8, 8], "initial.inclusion_radius": 1.5, "run.duration": 0.3, "run.output_interval": 0.03}


def drug(at, factor):
    """The rule: from time ``at``, tumour cells have ``factor`` times their type's stiffness."""

    def soften_tumour(sim):
        if sim.time < at - 1e-12:
            return
        c = sim.cells()
        tumour = (c["type"] == "soft") & (c["stiffness_factor"] == 1.0)
        if tumour.any():
            sim.set_cells(c["id"][tumour], stiffness_factor=factor)

    return soften_tumour


def tumour_curve(run_dir):
    run = cedem.load(run_dir)
    soft = run.types.index("soft")
    return run.times, np.array([int(np.sum(f.cells["type_id"] == soft)) for f in run])


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", help="output directory (gets control/, drug/ and tumour_growth.png)")
    p.add_argument("--at", type=float, default=1.0, help="time the drug acts [time] (default 1)")
    p.add_argument("--factor", type=float, default=0.5, help="stiffness factor of treated cells (default 0.5)")
    p.add_argument("--small", action="store_true", help="a small tissue and a short run, the drug at 0.1")
    args = p.parse_args(argv)
    overrides = dict(SMALL) if args.small else {}
    at = 0.1 if args.small else args.at

    import matplotlib.pyplot as plt

    os.makedirs(args.out, exist_ok=True)
    control, treated = os.path.join(args.out, "control"), os.path.join(args.out, "drug")
    cedem.run(SCENARIO, control, overrides=overrides, force=True)
    cedem.run(SCENARIO, treated, overrides=overrides, force=True, rules=[drug(at, args.factor)])
    fig, ax = plt.subplots(figsize=(6, 4))
    for d, label in [(control, "without the drug"), (treated, f"stiffness × {args.factor} from t = {at}")]:
        t, n = tumour_curve(d)
        ax.plot(t, n, label=label)
        print(f"{label}: {n[0]} -> {n[-1]} tumour cells at t = {t[-1]:g}")
    ax.axvline(at, color="grey", lw=0.8, ls="--")
    ax.set_xlabel("time")
    ax.set_ylabel("tumour (soft) cells")
    ax.legend()
    png = os.path.join(args.out, "tumour_growth.png")
    fig.savefig(png, dpi=120, bbox_inches="tight")
    print(png)


if __name__ == "__main__":
    main()
