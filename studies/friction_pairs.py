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
- claim 6a: on how many seeds each part of its criterion holds (src/analysis/claims.rs:
  all cells' F_c in 25 bins from 0 to the largest of both runs; the least-squares
  line of ln(count) over the non-empty bins from the fullest on, R² ≥ 0.9 over ≥ 5
  bins with a decay; a smaller fraction of cells above the 90th percentile of μ = 0
  at μ = 20; a larger largest F_c at μ = 20) and the whole claim. On the five
  `mixture-10cycles` pairs of studies/division-interval.toml at T_div = 0.03 this
  gives report.md's numbers (R², bins, fractions, maxima);
- claim 5's friction part: the soft cells' growth factor N_soft(end)/N_soft(0) at
  each μ (mean ± sd), their difference, and on how many seeds it is larger at μ = 0.

The forces are those of each run's cells.csv. Needs pandas.
"""

import os
import sys

import numpy as np
import pandas as pd

FORCE_BINS = 25
MIN_R2 = 0.9
MIN_TAIL_BINS = 5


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
    return [(name + " " + " ".join(f"{k}={v}" for k, v in zip(keys, vals if isinstance(vals, tuple) else (vals,))), g)
            for vals, g in t.groupby(keys if len(keys) > 1 else keys[0], sort=True)]


def tail_fit(forces, largest):
    """(R², bins, decay) of claim 6's exponential tail fit."""
    width = largest * (1.0 + 1e-9) / FORCE_BINS
    counts = np.bincount(np.floor(forces / width).astype(int), minlength=FORCE_BINS)[:FORCE_BINS]
    mode = int(np.argmax(counts))
    k = [i for i in range(mode, FORCE_BINS) if counts[i] > 0]
    if len(k) < 3:
        return float("nan"), len(k), float("nan")
    x = (np.array(k) + 0.5) * width
    y = np.log(counts[k])
    slope, icept = np.polyfit(x, y, 1)
    r2 = 1.0 - ((y - (icept + slope * x)) ** 2).sum() / ((y - y.mean()) ** 2).sum()
    return r2, len(k), -slope


def claim6a(out, t):
    """Per seed: whether each part of claim 6a holds."""
    rows = []
    for seed in sorted(t["seed"].unique()):
        f = {}
        for mu in (0.0, 20.0):
            d = t[(t["seed"] == seed) & (t["contact.friction"] == mu)]["dir"].iloc[0]
            f[mu] = pd.read_csv(os.path.join(out, d, "cells.csv"))["contact_force"].to_numpy()
        largest = max(f[0.0].max(), f[20.0].max())
        tails = []
        for mu in (0.0, 20.0):
            r2, bins, decay = tail_fit(f[mu], largest)
            tails.append(bool(r2 >= MIN_R2 and bins >= MIN_TAIL_BINS and decay > 0))
        q = np.quantile(f[0.0], 0.9)
        fewer = (f[20.0] > q).mean() < (f[0.0] > q).mean()
        larger = f[20.0].max() > f[0.0].max()
        rows.append(tails + [bool(fewer), bool(larger)])
    return np.array(rows)


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    outs = sys.argv[1:]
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
        r = claim6a(out, t)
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
