#!/usr/bin/env python3
"""The fluid-solid transition of the motile monolayer (docs/beyond.md, "Active
migration"), from a sweep of studies/migration.toml:

    cedem sweep studies/migration.toml --out out/migration --jobs 2
    python3 studies/migration_table.py out/migration

Runs ``cedem analyze`` on each finished run of the sweep (into RUN/analysis, kept
when it is there already) and reads the ``motion`` section of its analysis.json:
the effective diffusion D_s / D_0 (D_s the slope of the centroid MSD over 4t in the
later half of the lags, relative to the tissue's centre of mass; D_0 = v0^2 / (2 D_r)
a free cell's) and the mean shape index q of the last frame. The target shape index
is p0 = N_b l0 / sqrt(A), A the box area per cell. A point is fluid when the mean
D_s / D_0 over its seeds is at least FLUID (Bi et al. 2016 use 1e-3 on runs far
longer than these; see the doc for what that changes). Writes ``migration.csv`` (one
row per run) and ``migration.md`` (per point: mean and standard deviation over the
seeds) into the sweep directory and prints the table. Only the standard library.
"""

import argparse
import csv
import json
import math
import os
import subprocess
import sys
import tomllib

PUSH_KEY = "cell_type.cell.motility.push"
REST_KEY = "cell_type.cell.rest_length"
FLUID = 0.01


def analysed(cedem, run):
    """The analysis.json of a run, made with `cedem analyze` where missing."""
    out = os.path.join(run, "analysis")
    path = os.path.join(out, "analysis.json")
    if not os.path.exists(path):
        subprocess.run([cedem, "analyze", run, "--out", out, "--quiet"], check=True)
    with open(path) as f:
        return json.load(f)


def run_row(cedem, sweep_dir, row):
    """The measures of one finished run of the sweep."""
    run = os.path.join(sweep_dir, row["dir"])
    with open(os.path.join(run, "scenario.toml"), "rb") as f:
        scenario = tomllib.load(f)
    lx, ly = scenario["domain"]["size"]
    motion = analysed(cedem, run)["motion"]
    cells = sum(t["cells"] for t in analysed(cedem, run)["types"].values())
    nb = scenario["mechanics"]["beads_per_cell"]
    p0 = nb * float(row[REST_KEY]) / math.sqrt(lx * ly / cells)
    return {
        "push": float(row[PUSH_KEY]),
        "rest_length": float(row[REST_KEY]),
        "p0": p0,
        "seed": int(row["seed"]),
        "d_eff": motion["effective_diffusion"],
        "q": motion["mean_shape_index"],
        "sisf_last": motion["sisf_last"],
    }


def mean_sd(xs):
    xs = [x for x in xs if x is not None]
    if not xs:
        return float("nan"), float("nan")
    m = sum(xs) / len(xs)
    sd = math.sqrt(sum((x - m) ** 2 for x in xs) / (len(xs) - 1)) if len(xs) > 1 else 0.0
    return m, sd


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sweep", help="the sweep directory of studies/migration.toml")
    ap.add_argument("--cedem", default="cedem", help="the cedem binary (default: on PATH)")
    a = ap.parse_args()
    with open(os.path.join(a.sweep, "sweep.csv")) as f:
        rows = [r for r in csv.DictReader(f) if r["status"] == "done"]
    if not rows:
        sys.exit(f"{a.sweep}: no finished runs in sweep.csv")
    runs = [run_row(a.cedem, a.sweep, r) for r in rows]
    runs.sort(key=lambda r: (r["push"], r["p0"], r["seed"]))
    with open(os.path.join(a.sweep, "migration.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(runs[0]))
        w.writeheader()
        w.writerows(runs)
    points = {}
    for r in runs:
        points.setdefault((r["push"], r["p0"]), []).append(r)
    lines = [
        "| v0 = push | p0 | seeds | D_s/D_0 (mean ± sd) | q (mean ± sd) | F_s at the last lag | phase |",
        "|---|---|---|---|---|---|---|",
    ]
    for (push, p0), rs in sorted(points.items()):
        d, dsd = mean_sd([r["d_eff"] for r in rs])
        q, qsd = mean_sd([r["q"] for r in rs])
        fs, _ = mean_sd([r["sisf_last"] for r in rs])
        phase = "fluid" if d >= FLUID else "solid"
        lines.append(
            f"| {push:g} | {p0:.2f} | {len(rs)} | {d:.4f} ± {dsd:.4f} | {q:.3f} ± {qsd:.3f} | {fs:.2f} | {phase} |"
        )
    table = "\n".join(lines) + "\n"
    with open(os.path.join(a.sweep, "migration.md"), "w") as f:
        f.write(table)
    print(table, end="")


if __name__ == "__main__":
    main()
