#!/usr/bin/env python3
"""The growth-law study (docs/growth-study.md): the paper's claims 1-6 measured
over seeds for each point of a study file, with the integrity of every run.

    python3 studies/growth_study.py studies/growth-laws.toml --out out/growth-study [--jobs 2]

A study file names the seeds, the scale (``full``: the scenarios as they are;
``quick``: ``cedem figures --quick``'s smaller tissues), overrides common to
every point (``[set]``) and the points (``[[point]]``, each a ``name`` and its
own ``set``). Every point × seed is one ``cedem figures --claims-only`` into
``OUT/<point>/seed-<N>/``, which reuses the runs it finds finished there, so the
same command again goes on where it stopped. Written into OUT:

- ``study.csv``: one row per point and seed: each claim (1 holds, 0 does not,
  empty: cannot tell), ``clean`` (every run of the point without crossing
  membranes and opened bonds, docs/growth-study.md), the largest crossings per
  cell and bond over the runs, and the deaths in the inclusion at both μ, in
  all and by type (the numbers from each claim's parts in ``claims.json``);
- ``summary.csv`` and ``summary.md``: one row per point: for each claim the
  fraction of seeds on which it holds and the run is clean, the fraction of
  clean seeds, and the mean fraction of each claim's judged parts that
  hold; where the study names the seeds its numbers were tuned on
  (``tuned = [...]``), the same again over the other seeds alone;
  ``summary.md`` ends with friction's effects per point, seed by seed (the
  cell count and porosity of claim 3, the tumour's growth of claim 5, whose
  numbers ``study.csv`` also holds).

Needs pandas. ``--cedem`` names the binary (default: target/release/cedem, built
by ``cargo build --release``).
"""

import argparse
import json
import os
import subprocess
import sys
import tomllib
from concurrent.futures import ThreadPoolExecutor

import pandas as pd

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
CLAIMS = ["1", "2", "3", "4", "5", "6a", "6b"]


def toml_value(v):
    """A value as `--set KEY=VALUE` takes it (TOML)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ",".join(toml_value(x) for x in v) + "]"
    return repr(v)


def load(path):
    with open(path, "rb") as f:
        spec = tomllib.load(f)
    unknown = set(spec) - {"seeds", "tuned", "scale", "set", "point", "scenarios"}
    if unknown:
        sys.exit(f"error: {path}: unknown key(s) {sorted(unknown)}; the keys are seeds, tuned, scale, scenarios, set, point")
    if set(spec.get("tuned", [])) - set(spec.get("seeds", [])):
        sys.exit(f"error: {path}: `tuned` must list seeds of `seeds`, got {spec['tuned']}")
    if not spec.get("seeds"):
        sys.exit(f"error: {path}: `seeds` must list at least one seed")
    if spec.get("scale", "full") not in ("full", "quick"):
        sys.exit(f"error: {path}: `scale` is `full` or `quick`, got {spec['scale']!r}")
    points = spec.get("point", [])
    if not points:
        sys.exit(f"error: {path}: give at least one [[point]] with a name and its set")
    names = [p.get("name", "") for p in points]
    for p in points:
        if not p.get("name") or set(p) - {"name", "set"}:
            sys.exit(f"error: {path}: each [[point]] has a `name` and a `set` table only, got {sorted(p)}")
    if len(set(names)) != len(names):
        sys.exit(f"error: {path}: point names must differ, got {names}")
    return spec


def overrides(spec, point):
    out = []
    for table in (spec.get("set", {}), point.get("set", {})):
        for k, v in table.items():
            out += ["--set", f"{k}={toml_value(v)}"]
    return out


def run_point(cedem, spec, point, seed, out, scenarios):
    d = os.path.join(out, point["name"], f"seed-{seed}")
    cmd = [cedem, "figures", "--claims-only", "--quiet", "--threads", "1", "--out", d,
           "--scenarios", scenarios, "--seed", str(seed)] + overrides(spec, point)
    if spec.get("scale", "full") == "quick":
        cmd.append("--quick")
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, "study.log"), "w") as log:
        r = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT)
    return d, r.returncode


# (claim, part, {column: measured key}): the numbers of claim 3's and claim 5's
# parts that friction's effects are read from (claims.json's `parts`).
FRICTION = [
    ("3", "count", {"cells_mu0": "mu0", "cells_mu20": "mu20"}),
    ("3", "porosity", {"porosity_mu0": "mu0", "porosity_mu20": "mu20"}),
    ("5", "growth", {"growth_mu0": "mu0", "growth_mu20": "mu20"}),
]


def part(claims, claim, name):
    """The part `name` of claim `claim` in claims.json's claims, or None."""
    for c in claims:
        if c["id"] == claim:
            return next((p for p in c["parts"] if p["name"] == name), None)
    return None


def row(point, seed, d, code):
    r = {"point": point, "seed": seed, "exit": code}
    try:
        with open(os.path.join(d, "claims.json")) as f:
            j = json.load(f)
    except (OSError, ValueError):
        return r
    for c in j["claims"]:
        r[f"claim_{c['id']}"] = {True: 1, False: 0}.get(c["holds"])
        judged = [p["holds"] for p in c["parts"] if not p["note"] and p["holds"] is not None]
        r[f"parts_{c['id']}"] = sum(judged) / len(judged) if judged else None
    r["clean"] = int(j["clean"])
    runs = {i["run"]: i for i in j["integrity"]}
    r["max_crossings_per_cell"] = max(i["crossings_per_cell"] for i in j["integrity"])
    r["max_bond"] = max(i["max_bond"] for i in j["integrity"])
    r["bond_limit"] = min(i["bond_limit"] for i in j["integrity"])
    r["deaths_inclusion_mu0"] = runs.get("inclusion", {}).get("deaths")
    r["deaths_inclusion_mu20"] = runs.get("inclusion-friction", {}).get("deaths")
    for run, mu in (("inclusion", "mu0"), ("inclusion-friction", "mu20")):
        by_type = dict(runs.get(run, {}).get("deaths_by_type", []))
        for t in ("soft", "stiff"):
            r[f"deaths_{t}_inclusion_{mu}"] = by_type.get(t, 0)
    # Friction's effects, μ = 20 against μ = 0, from claims 3 and 5's parts.
    for claim, name, columns in FRICTION:
        p = part(j["claims"], claim, name)
        if p is not None:
            for column, key in columns.items():
                r[column] = p["measured"].get(key)
    m = {c["id"]: c["measured"] for c in j["claims"]}
    r["measured_1"] = m.get("1", "")
    r["measured_2"] = m.get("2", "")
    return r


def summarise(df, which="all"):
    rows = []
    for point, g in df.groupby("point", sort=False):
        s = {"point": point, "which": which, "seeds": len(g), "clean": g["clean"].fillna(0).mean()}
        for c in CLAIMS:
            col = f"claim_{c}"
            held = (g.get(col, pd.Series(dtype=float)).fillna(0) * g["clean"].fillna(0))
            s[f"claim_{c}"] = held.mean()
            s[f"parts_{c}"] = g.get(f"parts_{c}", pd.Series(dtype=float)).mean()
        s["held_all"] = ((g[[f"claim_{c}" for c in CLAIMS if f"claim_{c}" in g]].fillna(0).min(axis=1))
                         * g["clean"].fillna(0)).mean()
        rows.append(s)
    return pd.DataFrame(rows)


def friction_table(df):
    """Per point, friction's effects seed by seed (mean ± sd over the seeds):
    the cell count at 10 cycles, its change at μ = 20 and on how many seeds it is
    lower, the change in porosity and on how many seeds it is larger, and the
    tumour's growth factor at each μ and on how many seeds it is larger at μ = 0."""
    if "cells_mu0" not in df:
        return []
    lines = ["Friction's effects, μ = 20 against μ = 0 seed by seed (mean ± sd over the seeds):", "",
             "| point | seeds | cells at μ = 0 | porosity at μ = 0 | count at μ = 20 [%] | fewer | "
             "porosity, μ = 20 − μ = 0 | more porous | tumour ×, μ = 0 / μ = 20 | faster at μ = 0 |",
             "|" + "---|" * 10]
    for point, g in df.groupby("point", sort=False):
        g = g.dropna(subset=["cells_mu0", "cells_mu20", "porosity_mu0", "porosity_mu20", "growth_mu0", "growth_mu20"])
        if g.empty:
            continue
        dn = 100.0 * (g["cells_mu20"] / g["cells_mu0"] - 1.0)
        dp = g["porosity_mu20"] - g["porosity_mu0"]
        k = len(g)
        lines.append(f"| `{point}` | {k} | {g['cells_mu0'].mean():.0f} | {g['porosity_mu0'].mean():.3f} | "
                     f"{dn.mean():+.2f} ± {dn.std():.2f} | {(dn < 0).sum()}/{k} | {dp.mean():+.3f} ± {dp.std():.3f} | "
                     f"{(dp > 0).sum()}/{k} | {g['growth_mu0'].mean():.2f} / {g['growth_mu20'].mean():.2f} | "
                     f"{(g['growth_mu0'] > g['growth_mu20']).sum()}/{k} |")
    return lines + [""]


def markdown(summary, spec_path, spec, df):
    head = ["point", "seeds", "clean"] + [f"claim {c}" for c in CLAIMS]
    tuned = spec.get("tuned", [])
    note = f" (`all`: seeds {spec['seeds']}; `held out`: all but the tuned {tuned})" if tuned else ""
    lines = [f"Study `{os.path.relpath(os.path.abspath(spec_path), ROOT)}`, scale {spec.get('scale', 'full')}{note}.", ""]
    for key, what in (("claim", "the fraction of seeds on which each claim holds in clean runs"),
                      ("parts", "the mean fraction of each claim's parts that hold (clean or not)")):
        lines += [f"{what[0].upper()}{what[1:]}:", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for _, s in summary.iterrows():
            seeds = "all" if s["which"] == "all" else "held out"
            cells = [f"`{s['point']}`", seeds, f"{s['clean']:.1f}"] + [
                "–" if pd.isna(s[f"{key}_{c}"]) else f"{s[f'{key}_{c}']:.2f}" for c in CLAIMS]
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    lines += friction_table(df)
    return "\n".join(lines)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("spec", help="the study file (TOML)")
    p.add_argument("--out", default=os.path.join("out", "growth-study"), help="output directory")
    p.add_argument("--jobs", type=int, default=max(1, (os.cpu_count() or 1)), help="points × seeds at once (one thread each)")
    p.add_argument("--cedem", default=os.path.join(ROOT, "target", "release", "cedem"), help="the cedem binary")
    args = p.parse_args(argv)
    spec = load(args.spec)
    if not os.path.isfile(args.cedem):
        sys.exit(f"error: no cedem binary at {args.cedem}; run `cargo build --release` or give --cedem")
    scenarios = os.path.join(os.path.dirname(os.path.abspath(args.spec)), spec.get("scenarios", os.path.join(ROOT, "scenarios")))
    os.makedirs(args.out, exist_ok=True)
    jobs = [(pt, s) for pt in spec["point"] for s in spec["seeds"]]
    rows = []
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        futures = [(pt["name"], s, pool.submit(run_point, args.cedem, spec, pt, s, args.out, scenarios)) for pt, s in jobs]
        for k, (name, seed, fut) in enumerate(futures):
            d, code = fut.result()
            rows.append(row(name, seed, d, code))
            print(f"[{k + 1}/{len(futures)}] {name} seed {seed}: exit {code}", flush=True)
    df = pd.DataFrame(rows)
    df.to_csv(os.path.join(args.out, "study.csv"), index=False)
    summary = summarise(df)
    held_out = df[~df["seed"].isin(spec.get("tuned", []))]
    if spec.get("tuned") and len(held_out):
        summary = pd.concat([summary, summarise(held_out, "held out")]).sort_values(
            "point", key=lambda c: c.map({p["name"]: i for i, p in enumerate(spec["point"])}), kind="stable")
    summary.to_csv(os.path.join(args.out, "summary.csv"), index=False)
    text = markdown(summary, args.spec, spec, df)
    with open(os.path.join(args.out, "summary.md"), "w") as f:
        f.write(text)
    print(text)
    return 0 if (df["exit"] == 0).all() else 1


if __name__ == "__main__":
    sys.exit(main())
