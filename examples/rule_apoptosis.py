#!/usr/bin/env python3
"""Apoptosis: cells whose contact force stays above a threshold are removed.

    python examples/rule_apoptosis.py out/apoptosis            # scenarios/mixture.toml
    python examples/rule_apoptosis.py out/apoptosis --small    # a small tissue, a short run

At every division check a rule reads each cell's contact force ``F_c``
(``sim.cells()["contact_force"]``, the sum over its beads of the contact force
from other cells) and removes the cells above ``--threshold`` for longer than
``--duration`` (their time above it kept in ``sim.cell_data["above_since"]``,
so a resumed run removes the same cells). Prints the removals.
"""

import argparse
from pathlib import Path

import numpy as np

import cedem

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "mixture.toml"
SMALL = {"initial.count": 16, "domain.size": [8, 8], "run.duration": 0.3, "run.output_interval": 0.03}


def apoptosis(threshold, duration):
    """The rule: remove cells with ``F_c > threshold`` for ``duration``."""

    def remove_crushed(sim):
        c = sim.cells()
        above = c["contact_force"] > threshold
        since = sim.cell_data["above_since"] if "above_since" in sim.cell_data else np.full(len(above), np.nan)
        since = np.where(above, np.where(np.isnan(since), sim.time, since), np.nan)
        sim.cell_data["above_since"] = since
        dead = above & (sim.time - since >= duration - 1e-12)
        if dead.any():
            sim.remove_cells(c["id"][dead])

    return remove_crushed


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", help="output directory")
    p.add_argument("--threshold", type=float, default=40.0, help="contact force threshold [force] (default 40)")
    p.add_argument("--duration", type=float, default=0.06, help="time above it before removal [time] (default 0.06)")
    p.add_argument("--small", action="store_true", help="a small tissue and a short run")
    args = p.parse_args(argv)
    overrides = dict(SMALL) if args.small else {}
    s = cedem.run(SCENARIO, args.out, overrides=overrides, force=True,
                  rules=[apoptosis(args.threshold, args.duration)])
    print(f"{s['deaths']} cells removed, {s['cells']['total']} left at t = {s['time']:g} ({args.out})")


if __name__ == "__main__":
    main()
