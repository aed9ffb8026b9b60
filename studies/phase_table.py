#!/usr/bin/env python3
"""The phase diagram of vein formation over seeds (docs/growth-study.md, "Phase
diagram of vein formation"), from a sweep of studies/phase-diagram.toml:

    cedem sweep studies/phase-diagram.toml --out out/phase-diagram --jobs 2
    python3 studies/phase_table.py out/phase-diagram

For each run, at its last frame, claim 1 as ``cedem claims RUN --json`` judges
it: the stiff cells' mean area (in units of their ``A_div``) and mean
circularity, and whether each is below claim 1's threshold; over its frames,
whether it stayed clean (``summary.json``'s ``integrity``, the rule of
``cedem figures``). A run has veins when it is clean and both of claim 1's shape
parts hold (the thresholds live in src/analysis/claims.rs alone). Writes
``phase.csv`` (one row per run) and ``phase.md`` (per point: mean ± sd over the
seeds, seeds with veins, clean seeds) into the sweep directory, and prints the
table. ``--cedem`` names the binary (default: target/release/cedem). Needs
pandas.
"""

import argparse
import json
import os
import subprocess
import sys
import tomllib

import pandas as pd

STIFF_KEY = "cell_type.soft.stiffness"
FRICTION_KEY = "contact.friction"
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def claim1_part(claims, name):
    """The part `name` of claim 1 in `cedem claims --json`'s output."""
    c = next(c for c in claims if c["id"] == "1")
    return next(p for p in c["parts"] if p["name"] == name)


def run_row(cedem, sweep_dir, row):
    """The measures of one finished run of the sweep."""
    run = os.path.join(sweep_dir, row["dir"])
    with open(os.path.join(run, "scenario.toml"), "rb") as f:
        scenario = tomllib.load(f)
    stiff = next(t for t in scenario["cell_type"] if t["name"] == "stiff")
    with open(os.path.join(run, "summary.json")) as f:
        integrity = json.load(f).get("integrity")
    if integrity is None:
        sys.exit(f"error: {run}/summary.json has no `integrity`: written by an older cedem; run the sweep again")
    r = subprocess.run([cedem, "claims", "--json", "--quiet", run], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"error: cedem claims {run}: {r.stderr.strip()}")
    claims = json.loads(r.stdout)
    area, circularity = claim1_part(claims, "stiff_area"), claim1_part(claims, "stiff_circularity")
    clean = bool(integrity["clean"])
    return {
        "ratio": row[STIFF_KEY] / stiff["stiffness"],
        "friction": row[FRICTION_KEY],
        "seed": row["seed"],
        "stiff_area": area["value"],
        "stiff_circularity": circularity["value"],
        "clean": clean,
        "veins": clean and area["holds"] is True and circularity["holds"] is True,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sweep", help="the sweep directory (cedem sweep --out)")
    ap.add_argument("--cedem", default=os.path.join(ROOT, "target", "release", "cedem"), help="the cedem binary")
    args = ap.parse_args()
    if not os.path.isfile(args.cedem):
        sys.exit(f"error: no cedem binary at {args.cedem}; run `cargo build --release` or give --cedem")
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
    runs = pd.DataFrame([run_row(args.cedem, args.sweep, r) for _, r in done.iterrows()])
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
