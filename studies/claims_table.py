#!/usr/bin/env python3
"""The claims table of README.md: the paper's claims 1-6 over seeds, each with
the paper's words, on how many seeds it holds in a clean run, and why it fails
where it does.

    cargo build --release
    python3 studies/claims_table.py out/claims --seeds 1-20 --jobs 2

Each seed is one ``cedem figures --claims-only --seed N`` into ``OUT/seed-N/``
(the five stiff/soft runs at full scale, or at ``--quick``'s size, and claims
1-6 by the criteria of src/analysis/claims.rs), which reuses the runs it finds
finished there, so the same command again goes on where it stopped. ``--set
KEY=VALUE`` passes overrides to every seed. The table is built from each
seed's ``claims.json`` alone: a claim counts on a seed when it holds and every
run of the seed is clean (``integrity``); for a claim that fails on some seeds,
the parts that failed (their names in ``claims.json``) and on which seeds; for
the claims this model does not reproduce, the reason ``claims.json`` gives
(``not_reproduced``). Writes ``OUT/claims-table.md`` and prints it. No
dependency beyond Python 3.11.
"""

import argparse
import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def seeds_of(text):
    """`1-20` or `1,3,5` (or both, `1-5,9`) as a list of seeds."""
    out = []
    for piece in text.split(","):
        lo, _, hi = piece.partition("-")
        try:
            out += list(range(int(lo), int(hi or lo) + 1))
        except ValueError:
            sys.exit(f"error: --seeds takes a list such as 1-20 or 1,3,5; got {text!r}")
    if not out:
        sys.exit("error: --seeds names no seed")
    return out


def run_seed(args, seed):
    """`cedem figures --claims-only` for one seed; returns its claims.json."""
    d = os.path.join(args.out, f"seed-{seed}")
    os.makedirs(d, exist_ok=True)
    cmd = [args.cedem, "figures", "--claims-only", "--quiet", "--threads", "1", "--out", d,
           "--seed", str(seed), "--scenarios", args.scenarios]
    for s in args.set:
        cmd += ["--set", s]
    if args.quick:
        cmd.append("--quick")
    with open(os.path.join(d, "claims-table.log"), "w") as log:
        r = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT)
    if r.returncode != 0:
        sys.exit(f"error: seed {seed}: {' '.join(cmd)} exited {r.returncode}; see {log.name}")
    with open(os.path.join(d, "claims.json")) as f:
        return json.load(f)


def commits(out, seeds):
    """The commits that ran the runs (their summary.json) and judged the
    claims (claims.json), each a sorted list."""
    ran, judged = set(), set()
    for s in seeds:
        d = os.path.join(out, f"seed-{s}")
        with open(os.path.join(d, "claims.json")) as f:
            judged.add(json.load(f).get("commit", "?"))
        runs = os.path.join(d, "runs")
        for run in sorted(os.listdir(runs)):
            with open(os.path.join(runs, run, "summary.json")) as f:
                ran.add(json.load(f).get("commit", "?"))
    return sorted(ran), sorted(judged)


def span(seeds):
    """Seeds as ranges: 1–3, 7."""
    seeds, out, k = sorted(seeds), [], 0
    while k < len(seeds):
        j = k
        while j + 1 < len(seeds) and seeds[j + 1] == seeds[j] + 1:
            j += 1
        out.append(str(seeds[k]) if j == k else f"{seeds[k]}–{seeds[j]}")
        k = j + 1
    return ", ".join(out)


def table(docs, seeds, scale, ran, judged):
    """The Markdown table of the claims over the seeds' claims.json."""
    n = len(seeds)
    first = docs[seeds[0]]["claims"]
    lines = [
        f"Claims 1–6 over seeds {span(seeds)} ({n} seeds), scale {scale}: runs by commit "
        f"{', '.join(ran)}, claims judged by commit {', '.join(judged)} "
        f"(`python3 studies/claims_table.py`). A claim counts on a seed when it holds and every run of "
        f"the seed is clean.",
        "",
        "| # | the paper | holds on | where it fails |",
        "|---|---|---|---|",
    ]
    clean = [s for s in seeds if docs[s]["clean"]]
    for c in first:
        cid = c["id"]
        by_seed = {s: next(x for x in docs[s]["claims"] if x["id"] == cid) for s in seeds}
        held = [s for s in seeds if by_seed[s]["holds"] is True and docs[s]["clean"]]
        if c.get("not_reproduced"):
            why = f"not reproduced: {c['not_reproduced']}"
        else:
            failed = {}
            for s in seeds:
                if s in held:
                    continue
                parts = [p["name"] for p in by_seed[s]["parts"] if not p["note"] and p["holds"] is not True]
                if not docs[s]["clean"]:
                    parts.append("runs not clean")
                for p in parts:
                    failed.setdefault(p, []).append(s)
            why = "; ".join(f"`{p}` on seed{'s' if len(v) > 1 else ''} {span(v)}"
                            for p, v in failed.items()) or "—"
        statement = c["statement"].replace("|", "\\|")
        lines.append(f"| {cid} | {statement} | {len(held)} of {n} seeds | {why} |")
    lines += ["", f"Every run clean on {len(clean)} of {n} seeds."]
    return "\n".join(lines) + "\n"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", help="output directory (one seed-N/ per seed)")
    p.add_argument("--seeds", default="1-20", help="seeds: 1-20, 1,3,5 (default 1-20)")
    p.add_argument("--jobs", type=int, default=max(1, os.cpu_count() or 1), help="seeds at once (one thread each)")
    p.add_argument("--quick", action="store_true", help="`cedem figures --quick`'s smaller tissues")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="an override for every run")
    p.add_argument("--scenarios", default=os.path.join(ROOT, "scenarios"), help="the scenario files")
    p.add_argument("--cedem", default=os.path.join(ROOT, "target", "release", "cedem"), help="the cedem binary")
    args = p.parse_args(argv)
    if not os.path.isfile(args.cedem):
        sys.exit(f"error: no cedem binary at {args.cedem}; run `cargo build --release` or give --cedem")
    seeds = seeds_of(args.seeds)
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        docs = dict(zip(seeds, pool.map(lambda s: run_seed(args, s), seeds)))
    scale = "quick (`--quick`)" if args.quick else "full"
    if args.set:
        scale += ", with " + " ".join(f"`--set {s}`" for s in args.set)
    ran, judged = commits(args.out, seeds)
    text = table(docs, seeds, scale, ran, judged)
    tmp = os.path.join(args.out, "claims-table.md.tmp")
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, os.path.join(args.out, "claims-table.md"))
    print(text, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
