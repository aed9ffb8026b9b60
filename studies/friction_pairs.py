#!/usr/bin/env python3
"""Claims 3, 5 and 6a seed by seed (docs/growth-study.md, "Friction and tissue size"):
for each sweep over `contact.friction` = 0 and 20 (studies/friction-size-*.toml,
studies/inclusion-pairs.toml), the μ = 20 run against the μ = 0 run of the same seed,
at their last frame. A sweep with other grid keys (`mechanics.bending` in
studies/friction-size-*.toml) gives one row per value of them.

    python3 studies/friction_pairs.py out/friction-size-16 out/friction-size-32 out/friction-size-64
    python3 studies/friction_pairs.py out/inclusion-pairs

Prints three Markdown tables, one row per sweep:

- claim 3: the mean cell count at μ = 0, the change in the count at μ = 20 (mean ±
  sd over seeds, percent) and on how many seeds it is fewer, the change in porosity
  and on how many seeds it is larger, on how many both, and the longest bond;
- claim 6a: on how many seeds each part of its criterion holds and the whole
  claim, as `cedem compare` judges the pair (src/analysis/claims.rs: all cells'
  F_c in 25 bins from 0 to the largest of both runs; an exponential tail at each
  μ; a smaller fraction of cells above the 90th percentile of μ = 0 at μ = 20; a
  larger largest F_c at μ = 20);
- claim 5's friction part: the soft cells' growth factor N_soft(end)/N_soft(0) at
  each μ (mean ± sd), their difference, and on how many seeds it is larger at μ = 0.

`--cedem` names the binary (default: target/release/cedem). Needs pandas.
"""

import argparse
import json
import os
import subprocess
import sys

import numpy as np
import pandas as pd

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def pairs(out):
    """The sweep's tables, one per value of its grid keys other than
    `contact.friction` (the columns of sweep.csv before `seed`), as
    `(label, table)`: the label is the sweep's directory name, followed by the
    other keys' values where there are any."""
    t = pd.read_csv(os.path.join(out, "sweep.csv"))
    if not (t["status"] == "completed").all():
        sys.exit(f"error: {out}: not every run is completed; run the sweep again to finish it")
    name = os.path.basename(os.path.normpath(out))
    keys = [c for c in t.columns[: list(t.columns).index("seed")] if c != "contact.friction"]
    if not keys:
        return [(name, t)]
    # Grouped by a list, pandas gives each group's values as a tuple.
    return [(name + " " + " ".join(f"{k}={v}" for k, v in zip(keys, vals)), g)
            for vals, g in t.groupby(keys, sort=True)]


def held(claim, name):
    """Whether the part `name` of a claim (cedem compare --json) holds."""
    parts = [p for p in claim["parts"] if p["name"] == name]
    if len(parts) != 1:
        sys.exit(f"error: claim {claim['id']} has no part `{name}`: {[p['name'] for p in claim['parts']]}")
    return parts[0]["holds"] is True


def tail(claim, mu):
    """Whether claim 6's exponential-tail parts at `mu` (mu0, mu20) all hold."""
    parts = [p for p in claim["parts"] if p["name"].startswith("tail_") and p["name"].endswith("_" + mu)]
    if not parts:
        sys.exit(f"error: claim {claim['id']} has no tail parts at {mu}")
    return all(p["holds"] is True for p in parts)


def claim6a(cedem, out, t):
    """Per seed: whether each part of claim 6a holds, as `cedem compare` judges
    the μ = 0 run against the μ = 20 run (its claim 6: both tails, the fraction
    of high-force cells, the largest force)."""
    rows = []
    for seed in sorted(t["seed"].unique()):
        d = {mu: os.path.join(out, t[(t["seed"] == seed) & (t["contact.friction"] == mu)]["dir"].iloc[0])
             for mu in (0.0, 20.0)}
        r = subprocess.run([cedem, "compare", "--json", "--quiet", d[0.0], d[20.0]],
                           capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit(f"error: cedem compare {d[0.0]} {d[20.0]}: {r.stderr.strip()}")
        c = next(c for c in json.loads(r.stdout) if c["id"] == "6")
        rows.append([tail(c, "mu0"), tail(c, "mu20"), held(c, "high_force"), held(c, "max_force")])
    return np.array(rows)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("sweeps", nargs="+", help="cedem sweep output directories")
    p.add_argument("--cedem", default=os.path.join(ROOT, "target", "release", "cedem"), help="the cedem binary")
    args = p.parse_args()
    if not os.path.isfile(args.cedem):
        sys.exit(f"error: no cedem binary at {args.cedem}; run `cargo build --release` or give --cedem")
    outs = args.sweeps
    tables = [(out, label, t) for out in outs for label, t in pairs(out)]
    print("| sweep | cells at μ = 0 | count at μ = 20 [%] | fewer | porosity at μ = 20 − at μ = 0 | more porous | both (claim 3) | longest bond |")
    print("|---|---|---|---|---|---|---|---|")
    for out, label, t in tables:
        p = t.pivot(index="seed", columns="contact.friction", values=["cells.total", "porosity", "max_bond"])
        n0, n20 = p["cells.total"][0.0], p["cells.total"][20.0]
        dn = 100.0 * (n20 - n0) / n0
        dp = p["porosity"][20.0] - p["porosity"][0.0]
        fewer, porous = (n20 < n0), (dp > 0)
        k = len(n0)
        print(f"| {label} | {n0.mean():.0f} | {dn.mean():+.2f} ± {dn.std():.2f} | "
              f"{fewer.sum()}/{k} | {dp.mean():+.4f} ± {dp.std():.4f} | {porous.sum()}/{k} | "
              f"{(fewer & porous).sum()}/{k} | {p['max_bond'].max().max():.3f} |")
    print()
    print("| sweep | exponential tail at μ = 0 | at μ = 20 | fewer high-force cells at μ = 20 | larger largest F_c at μ = 20 | claim 6a |")
    print("|---|---|---|---|---|---|")
    for out, label, t in tables:
        r = claim6a(args.cedem, out, t)
        k = len(r)
        cols = " | ".join(f"{int(c.sum())}/{k}" for c in r.T)
        print(f"| {label} | {cols} | {int(r.all(axis=1).sum())}/{k} |")
    print()
    print("| sweep | soft growth at μ = 0 | at μ = 20 | μ = 0 − μ = 20 | faster at μ = 0 |")
    print("|---|---|---|---|---|")
    for out, label, t in tables:
        g = {}
        for _, r in t.iterrows():
            ts = pd.read_csv(os.path.join(out, r["dir"], "timeseries.csv"))
            g[(r["seed"], r["contact.friction"])] = ts["soft"].iloc[-1] / ts["soft"].iloc[0]
        seeds = sorted(t["seed"].unique())
        g0 = np.array([g[(s, 0.0)] for s in seeds])
        g20 = np.array([g[(s, 20.0)] for s in seeds])
        d = g0 - g20
        print(f"| {label} | {g0.mean():.2f} ± {g0.std(ddof=1):.2f} | "
              f"{g20.mean():.2f} ± {g20.std(ddof=1):.2f} | {d.mean():+.2f} ± {d.std(ddof=1):.2f} | {(d > 0).sum()}/{len(d)} |")


if __name__ == "__main__":
    main()
