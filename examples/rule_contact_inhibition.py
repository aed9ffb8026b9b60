#!/usr/bin/env python3
"""Contact inhibition: a cell with more than k neighbours does not divide.

    python examples/rule_contact_inhibition.py out/inhibition            # scenarios/mixture.toml
    python examples/rule_contact_inhibition.py out/inhibition --small    # a small tissue, a short run

Before each division check (the rule runs after every check, so its choice
acts at the next one) each cell may divide only if it shares a side with at
most ``--k`` cells (``sim.cells()["neighbours"]``). Runs with and without the
rule and prints both cell counts.
"""

import argparse
import os
from pathlib import Path

import cedem

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "mixture.toml"
SMALL = {"initial.count": 16, "domain.size": [8, 8], "run.duration": 0.3, "run.output_interval": 0.03}


def inhibition(k):
    """The rule: ``can_divide`` is ``neighbours <= k``."""

    def no_division_when_crowded(sim):
        c = sim.cells()
        sim.set_cells(c["id"], can_divide=c["neighbours"] <= k)

    return no_division_when_crowded


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", help="output directory (gets free/ and inhibited/)")
    p.add_argument("--k", type=int, default=5, help="most neighbours a dividing cell may have (default 5)")
    p.add_argument("--small", action="store_true", help="a small tissue and a short run")
    args = p.parse_args(argv)
    overrides = dict(SMALL) if args.small else {}
    free = cedem.run(SCENARIO, os.path.join(args.out, "free"), overrides=overrides, force=True)
    held = cedem.run(SCENARIO, os.path.join(args.out, "inhibited"), overrides=overrides, force=True,
                     rules=[inhibition(args.k)])
    print(f"without the rule: {free['cells']['total']} cells, {free['divisions']} divisions")
    print(f"at most {args.k} neighbours: {held['cells']['total']} cells, {held['divisions']} divisions")


if __name__ == "__main__":
    main()
