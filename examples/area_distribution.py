#!/usr/bin/env python3
"""Plot the cell-area distribution, by cell type, of a finished cedem run.

    cedem run scenarios/mixture.toml --out out/mixture      # or cedem.run(...)
    python examples/area_distribution.py out/mixture        # -> out/mixture/area_distribution.png

Reads the run with ``cedem.load`` (the package in ``python/``: ``pip install ./python``),
takes one frame (the last by default) and draws one histogram of cell area
[length², units of A_div] per cell type, in the scenario's type colours.
"""

import argparse
import os
import sys

import numpy as np

import cedem


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("dir", help="the run's output directory (holds trajectory.gsd)")
    p.add_argument("--frame", type=int, default=-1, help="frame index, negative from the end (default: -1, the last)")
    p.add_argument("--bins", type=int, default=30, help="histogram bins (default: 30)")
    p.add_argument("--out", help="PNG to write (default: DIR/area_distribution.png)")
    args = p.parse_args(argv)

    import matplotlib.pyplot as plt

    run = cedem.load(args.dir)
    frame = run[args.frame]
    area = frame.cells["area"]
    colours = {t["name"]: t["colour"] for t in run.parameters["cell_type"]}
    edges = np.linspace(0.0, max(float(area.max()), 1e-9) * 1.05, args.bins + 1)

    fig, ax = plt.subplots(figsize=(6, 4))
    for k, name in enumerate(run.types):
        a = area[frame.cells["type_id"] == k]
        if len(a) == 0:
            continue
        ax.hist(a, bins=edges, alpha=0.6, color=colours.get(name), label=f"{name} (n = {len(a)}, mean {a.mean():.3f})")
    ax.set_xlabel("cell area [A_div]")
    ax.set_ylabel("cells")
    ax.set_title(f"{os.path.basename(os.path.normpath(args.dir))}: frame {frame.index}, t = {frame.time:g}")
    ax.legend()
    fig.tight_layout()
    out = args.out or os.path.join(args.dir, "area_distribution.png")
    fig.savefig(out, dpi=120)
    print(f"{frame.n_cells} cells at t = {frame.time:g}: area distribution written to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
