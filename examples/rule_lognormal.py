#!/usr/bin/env python3
"""Cell-to-cell variability: each cell draws its pressure factor from a log-normal law at birth.

    python examples/rule_lognormal.py out/lognormal            # scenarios/mixture.toml
    python examples/rule_lognormal.py out/lognormal --small    # a small tissue, a short run

After every division check a rule finds the cells born since the last one
(daughters copy their mother's ``sim.cell_data``, so a cell whose recorded
``"born_as"`` is not its own id is new) and gives each a pressure factor
``exp(N(0, σ²))`` from ``sim.rng("birth")``, keyed by the run's seed and the
step: the same factors on every run and on resume. Prints their spread.
"""

import argparse
from pathlib import Path

import numpy as np

import cedem

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "mixture.toml"
SMALL = {"initial.count": 16, "domain.size": [8, 8], "run.duration": 0.3, "run.output_interval": 0.03}


def lognormal_at_birth(sigma):
    """The rule: newborn cells get a log-normal pressure factor of log-width ``sigma``."""

    def pressure_at_birth(sim):
        c = sim.cells()
        ids = c["id"].astype(float)
        born_as = sim.cell_data["born_as"] if "born_as" in sim.cell_data else np.full(len(ids), np.nan)
        new = born_as != ids
        if new.any():
            factors = sim.rng("birth").lognormal(0.0, sigma, int(new.sum()))
            sim.set_cells(c["id"][new], pressure_factor=factors)
            sim.cell_data["born_as"] = ids

    return pressure_at_birth


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", help="output directory")
    p.add_argument("--sigma", type=float, default=0.2, help="σ of log(factor) (default 0.2)")
    p.add_argument("--small", action="store_true", help="a small tissue and a short run")
    args = p.parse_args(argv)
    overrides = dict(SMALL) if args.small else {}
    s = cedem.run(SCENARIO, args.out, overrides=overrides, force=True, rules=[lognormal_at_birth(args.sigma)])
    import csv

    with open(Path(args.out) / "cells.csv", newline="") as f:
        factors = np.array([float(r["pressure_factor"]) for r in csv.DictReader(f)])
    print(f"{s['cells']['total']} cells at t = {s['time']:g}: pressure factors "
          f"{factors.min():.3f} to {factors.max():.3f}, geometric mean {np.exp(np.log(factors).mean()):.3f}")


if __name__ == "__main__":
    main()
