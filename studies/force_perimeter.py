#!/usr/bin/env python3
"""Claim 2's numbers beyond its criterion (docs/growth-study.md, "What fails, and
why"): how the stiff cells' contact force compares with the soft cells' when
read per unit length of membrane, over time, and with each ring's contact with
itself counted. For runs of the stiff/soft mixture, e.g. those of `cedem
figures` (the study's point `bending300` with death on, as the study sets it):

    for s in $(seq 1 20); do
      cedem run scenarios/mixture.toml --out out/mixture-$s --seed $s --set death.enabled=true
    done
    python3 studies/force_perimeter.py out/mixture-{1..20} [--every 4] [--self-contact]

Per run, at its first confluent frame (coverage at least the scenario's
`measure.confluence_threshold`, else the last; the frame claims 1 and 2 read),
from `cell_frames.csv`: the stiff/soft ratio of the mean `F_c` (claim 2's
criterion), of the mean `F_c / L` per cell (the load per unit length of
membrane), and of the mean perimeter `L`. `--every K`: the `F_c` and perimeter
ratios at every K-th frame. `--self-contact`: the mean stiff `F_c` again with
each bead's repulsion from the beads of its own ring more than 2 apart along it
(docs/model.md §2.3) added to its contact force before the magnitude is taken, and
the number of stiff rings that touch themselves; reads `trajectory.gsd` (needs
the `gsd` package). Needs pandas.
"""

import argparse
import os
import sys
import tomllib

import numpy as np
import pandas as pd


def scenario(run):
    with open(os.path.join(run, "scenario.toml"), "rb") as f:
        return tomllib.load(f)


def first_confluent(run, sc):
    """The time of the first frame with coverage ≥ the confluence threshold, else
    of the last frame."""
    ts = pd.read_csv(os.path.join(run, "timeseries.csv"))
    hit = ts[ts["coverage"] >= sc["measure"]["confluence_threshold"]]
    return float((hit if len(hit) else ts).iloc[0 if len(hit) else -1]["time"])


def ratios(cells):
    """Stiff/soft ratios of the mean F_c, of the mean F_c / L and of the mean L."""
    cells = cells.assign(per_length=cells["contact_force"] / cells["perimeter"])
    m = cells.groupby("type")[["contact_force", "per_length", "perimeter"]].mean()
    return m.loc["stiff"] / m.loc["soft"]


def ring_self_contact(x, box, k_r, r_r):
    """The repulsion on each bead of one ring from the beads of the same ring
    more than 2 apart along it, closer than `r_r` (docs/model.md §2.3), and whether
    any pair is that close. `x`: the ring's bead positions in order, (n, 2);
    `box`: the periodic box's side lengths (Lx, Ly), separations taken as
    their minimum image, as the engine takes them (None: an open plane)."""
    d = x[:, None, :] - x[None, :, :]
    if box is not None:
        box = np.asarray(box, dtype=float)
        d -= box * np.round(d / box)
    r = np.linalg.norm(d, axis=2)
    n = len(x)
    sep = np.abs(np.arange(n)[:, None] - np.arange(n)[None, :])
    sep = np.minimum(sep, n - sep)
    near = (sep > 2) & (r < r_r)
    mag = np.where(near, k_r * (r_r - r), 0.0) / np.where(near, r, 1.0)
    return (mag[:, :, None] * d).sum(axis=1), bool(near.any())


def self_contact(run, sc, time):
    """(mean stiff F_c, the same with self-contact, stiff rings touching
    themselves, stiff rings) at the frame at `time`."""
    import gsd.hoomd

    k_r, r_r = sc["contact"]["repulsion_stiffness"], sc["contact"]["repulsion_range"]
    box = sc["domain"]["size"] if sc["domain"].get("kind", "periodic") == "periodic" else None
    with gsd.hoomd.open(os.path.join(run, "trajectory.gsd"), "r") as t:
        f = next(f for f in t if abs(float(f.log["time"][0]) - time) < 1e-9)
    pos = f.particles.position[:, :2].astype(float)
    force = f.log["particles/contact_force"][:, :2].astype(float)
    cell_of = f.log["particles/cell_id"]
    stiff = {i for i, ty in zip(f.log["cells/id"], f.log["cells/type_id"])
             if f.particles.types[ty] == "stiff"}
    plain, with_self, touching = [], [], 0
    for c in stiff:
        idx = np.flatnonzero(cell_of == c)
        f_self, touches = ring_self_contact(pos[idx], box, k_r, r_r)
        plain.append(np.linalg.norm(force[idx], axis=1).sum())
        with_self.append(np.linalg.norm(force[idx] + f_self, axis=1).sum())
        touching += touches
    return np.mean(plain), np.mean(with_self), touching, len(stiff)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", help="run directories of the stiff/soft mixture")
    ap.add_argument("--every", type=int, default=0, help="also the ratios at every K-th frame")
    ap.add_argument("--self-contact", action="store_true", help="also F_c with self-contact (needs gsd)")
    args = ap.parse_args()
    print("| run | first confluent frame, t | F_c stiff/soft | F_c / L stiff/soft | L stiff/soft |")
    print("|---|---|---|---|---|")
    per_length = []
    for run in args.runs:
        path = os.path.join(run, "cell_frames.csv")
        if not os.path.exists(path):
            sys.exit(f"error: {path} not found: not a cedem run directory")
        sc = scenario(run)
        frames = pd.read_csv(path)
        t = first_confluent(run, sc)
        r = ratios(frames[np.isclose(frames["time"], t)])
        per_length.append(r["per_length"])
        print(f"| {run} | {t:.2f} | {r['contact_force']:.3f} | {r['per_length']:.3f} | {r['perimeter']:.3f} |")
        if args.every:
            times = sorted(frames["time"].unique())[:: args.every]
            series = [(u, ratios(frames[frames["time"] == u])) for u in times[1:]]
            print("|  | over time: " + ", ".join(
                f"t = {u:.2f}: {q['contact_force']:.2f} (L {q['perimeter']:.2f})" for u, q in series) + " | | | |")
        if args.self_contact:
            plain, with_self, touching, n = self_contact(run, sc, t)
            print(f"|  | stiff F_c {plain:.1f}, with self-contact {with_self:.1f}; "
                  f"{touching} of {n} stiff rings touch themselves | | | |")
    p = np.array(per_length)
    print(f"\nF_c / L stiff/soft: {p.min():.2f}–{p.max():.2f}, above 1 on {(p > 1).sum()} of {len(p)} runs")


if __name__ == "__main__":
    main()
