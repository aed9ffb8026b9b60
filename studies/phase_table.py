#!/usr/bin/env python3
"""The phase diagram of vein formation over seeds (docs/growth-study.md, "Phase
diagram of vein formation"), from a sweep of studies/phase-diagram.toml:

    cedem sweep studies/phase-diagram.toml --out out/phase-diagram --jobs 2
    python3 studies/phase_table.py out/phase-diagram

For each run, at its last frame (``cells.csv``): the stiff cells' mean area (in
units of their ``A_div``) and mean circularity; over its frames
(``timeseries.csv``): whether it stayed clean (fewer than 0.05 crossing membrane
segments per cell at every frame and no bond longer than ``2 r_R``, the rule of
``cedem figures``). A run has veins when it is clean, its mean stiff area is
below 0.5 ``A_div`` and its mean stiff circularity below 0.7 (claim 1's
thresholds). Writes ``phase.csv`` (one row per run) and ``phase.md`` (per point:
mean ± sd over the seeds, seeds with veins, clean seeds) into the sweep
directory, and prints the table. Needs pandas.
"""

import argparse
import os
import sys
import tomllib

import pandas as pd

STIFF_KEY = "cell_type.soft.stiffness"
FRICTION_KEY = "contact.friction"
MAX_CROSSINGS_PER_CELL = 0.05
VEIN_AREA = 0.5
VEIN_CIRCULARITY = 0.7


def run_row(sweep_dir, row):
    """The measures of one finished run of the sweep."""
    run = os.path.join(sweep_dir, row["dir"])
    with open(os.path.join(run, "scenario.toml"), "rb") as f:
        scenario = tomllib.load(f)
    types = {t["name"]: t for t in scenario["cell_type"]}
    stiff = types["stiff"]
    cells = pd.read_csv(os.path.join(run, "cells.csv"))
    cells = cells[cells["type"] == "stiff"]
    series = pd.read_csv(os.path.join(run, "timeseries.csv"))
    per_cell = (series["crossings"] / series["cells"].clip(lower=1)).max()
    bond_limit = 2.0 * scenario["contact"]["repulsion_range"]
    clean = bool(per_cell < MAX_CROSSINGS_PER_CELL and series["max_bond"].max() <= bond_limit)
    area = cells["area"].mean() / stiff["division_area"]
    circularity = cells["circularity"].mean()
    return {
        "ratio": row[STIFF_KEY] / stiff["stiffness"],
        "friction": row[FRICTION_KEY],
        "seed": row["seed"],
        "stiff_area": area,
        "stiff_circularity": circularity,
        "clean": clean,
        "veins": clean and area < VEIN_AREA and circularity < VEIN_CIRCULARITY,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sweep", help="the sweep directory (cedem sweep --out)")
    args = ap.parse_args()
    table = os.path.join(args.sweep, "sweep.csv")
    if not os.path.exists(table):
        sys.exit(f"error: {table} not found: run `cedem sweep studies/phase-diagram.toml --out {args.sweep}` first")
    sweep = pd.read_csv(table)
    for key in (STIFF_KEY, FRICTION_KEY):
        if key not in sweep.columns:
            sys.exit(f"error: {table} has no column `{key}`: not a sweep of studies/phase-diagram.toml")
    done = sweep[sweep["status"] == "completed"]
    if len(done) < len(sweep):
        print(f"warning: {len(sweep) - len(done)} of {len(sweep)} runs not completed; left out", file=sys.stderr)
    runs = pd.DataFrame([run_row(args.sweep, r) for _, r in done.iterrows()])
    runs.sort_values(["friction", "ratio", "seed"]).to_csv(os.path.join(args.sweep, "phase.csv"), index=False)
    lines = [
        "| μ | K_soft/K_stiff | seeds | mean stiff A [A_div] | mean stiff circularity | veins | clean |",
        "|---|---|---|---|---|---|---|",
    ]
    for (mu, ratio), g in runs.groupby(["friction", "ratio"]):
        n = len(g)
        lines.append(
            f"| {mu:g} | {ratio:g} | {n} | {g.stiff_area.mean():.2f} ± {g.stiff_area.std(ddof=1) if n > 1 else 0:.2f}"
            f" | {g.stiff_circularity.mean():.2f} ± {g.stiff_circularity.std(ddof=1) if n > 1 else 0:.2f}"
            f" | {int(g.veins.sum())}/{n} | {int(g.clean.sum())}/{n} |"
        )
    text = "\n".join(lines) + "\n"
    with open(os.path.join(args.sweep, "phase.md"), "w") as f:
        f.write(text)
    print(text, end="")


if __name__ == "__main__":
    main()
