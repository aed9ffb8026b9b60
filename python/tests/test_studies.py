"""Smoke tests of studies/: each script runs on tiny tissues (a few cells, a
few hundredths of a time unit) with the binary of this build (CEDEM_BIN), and
what it writes is checked against the numbers of the files it read, so that a
change in cedem's outputs breaks a test here, not a study. Needs pandas (and
gsd for force_perimeter.py's self-contact); skipped without them, unless
CEDEM_REQUIRE_PYTHON=1, where their absence fails."""

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
STUDIES = REPO / "studies"

try:
    import pandas as pd
    import gsd.hoomd  # noqa: F401
except ImportError:
    if os.environ.get("CEDEM_REQUIRE_PYTHON") == "1":
        raise
    pytest.skip("pandas or gsd is not installed (pip install pandas gsd)", allow_module_level=True)

CEDEM = os.environ.get("CEDEM_BIN", str(REPO / "target" / "debug" / "cedem"))
if not os.path.isfile(CEDEM):
    pytest.skip(f"no cedem binary at {CEDEM} (cargo build, or set CEDEM_BIN)", allow_module_level=True)

# Every stiff/soft run of `cedem figures --claims-only` on a tiny tissue: a box
# of side 4, 6 cells (the inclusion: a disc of radius 1), 0.02 time units, a
# division check every 0.002 (so the 10-cycle runs end at 0.02 too).
TINY = {
    "domain.size": [4.0, 4.0],
    "initial.count": 6,
    "initial.inclusion_radius": 1.0,
    "run.duration": 0.02,
    "run.output_interval": 0.01,
    "division.interval": 0.002,
}


def sets():
    return [f"{k}={json.dumps(v)}" for k, v in TINY.items()]


def script(name, *args, cwd):
    r = subprocess.run([sys.executable, str(STUDIES / name), *map(str, args)], cwd=cwd,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, f"{name} exited {r.returncode}:\n{r.stdout}\n{r.stderr}"
    return r


def cedem(*args):
    r = subprocess.run([CEDEM, *map(str, args)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return r.stdout


def part(claim, name):
    return next(p for p in claim["parts"] if p["name"] == name)


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    """studies/claims_table.py over seeds 1 and 2 of the tiny tissues."""
    out = tmp_path_factory.mktemp("claims")
    args = ["--seeds", "1-2", "--jobs", "2", "--cedem", CEDEM]
    for s in sets():
        args += ["--set", s]
    r = script("claims_table.py", out, *args, cwd=out)
    return out, r.stdout


def test_claims_table_counts_the_seeds_claims_json(table):
    out, text = table
    assert (out / "claims-table.md").read_text() == text
    docs = {s: json.loads((out / f"seed-{s}" / "claims.json").read_text()) for s in (1, 2)}
    rows = {line.split(" | ")[0].strip("| "): line for line in text.splitlines() if line.startswith("| ")}
    for c in docs[1]["claims"]:
        held = sum(1 for s in (1, 2) if docs[s]["clean"]
                   and next(x for x in docs[s]["claims"] if x["id"] == c["id"])["holds"] is True)
        row = rows[c["id"]]
        assert f"| {held} of 2 seeds |" in row, row
        if c["not_reproduced"]:
            assert f"not reproduced: {c['not_reproduced']}" in row
        elif held < 2:
            # The parts that failed are named, with their seeds.
            failed = [p["name"] for p in c["parts"] if not p["note"] and p["holds"] is not True]
            assert all(f"`{p}`" in row for p in failed), row
    assert {"2", "4", "6a", "6b"} == {c["id"] for c in docs[1]["claims"] if c["not_reproduced"]}
    # The commits are named, and the same command again reuses every run.
    commit = docs[1]["commit"]
    assert f"claims judged by commit {commit}" in text
    before = (out / "seed-1" / "runs" / "mixture" / "summary.json").stat().st_mtime_ns
    args = ["--seeds", "1-2", "--jobs", "1", "--cedem", CEDEM] + [a for s in sets() for a in ("--set", s)]
    assert script("claims_table.py", out, *args, cwd=out).stdout == text
    assert (out / "seed-1" / "runs" / "mixture" / "summary.json").stat().st_mtime_ns == before


def test_growth_study_reads_the_claims_parts(tmp_path):
    spec = tmp_path / "tiny.toml"
    lines = ["seeds = [1]", 'scale = "full"', "", "[set]"]
    lines += [f'"{k}" = {json.dumps(v)}' for k, v in TINY.items()]
    lines += ["", "[[point]]", 'name = "tiny"', "set = {}", "", "[[point]]", 'name = "tiny-mu5"',
              'set = { "contact.friction" = 5.0 }']
    spec.write_text("\n".join(lines) + "\n")
    out = tmp_path / "out"
    script("growth_study.py", spec, "--out", out, "--jobs", "2", "--cedem", CEDEM, cwd=tmp_path)
    study = pd.read_csv(out / "study.csv")
    assert list(study["point"]) == ["tiny", "tiny-mu5"]
    for _, row in study.iterrows():
        j = json.loads((out / row["point"] / "seed-1" / "claims.json").read_text())
        claims = {c["id"]: c for c in j["claims"]}
        for cid, c in claims.items():
            expect = {True: 1, False: 0}.get(c["holds"])
            got = row[f"claim_{cid}"]
            assert (pd.isna(got) and expect is None) or got == expect, (cid, got, c["holds"])
        # Friction's numbers come from the parts of claims 3 and 5.
        assert row["cells_mu0"] == part(claims["3"], "count")["measured"]["mu0"]
        assert row["cells_mu20"] == part(claims["3"], "count")["measured"]["mu20"]
        assert row["porosity_mu20"] == pytest.approx(part(claims["3"], "porosity")["measured"]["mu20"])
        assert row["clean"] == int(j["clean"])
        assert row["max_bond"] == max(i["max_bond"] for i in j["integrity"])
    summary = (out / "summary.md").read_text()
    assert "| `tiny` | all |" in summary and "| `tiny-mu5` | all |" in summary


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    """A tiny mixture swept over μ = 0, 20 at one soft stiffness, seeds 1 and 2."""
    d = tmp_path_factory.mktemp("sweep")
    spec = d / "sweep.toml"
    lines = [f'scenario = "{REPO / "scenarios" / "mixture.toml"}"', "seeds = [1, 2]", "", "[set]"]
    lines += [f'"{k}" = {json.dumps(v)}' for k, v in TINY.items() if k != "initial.inclusion_radius"]
    lines += ["", "[grid]", '"cell_type.soft.stiffness" = [250.0]', '"contact.friction" = [0.0, 20.0]']
    spec.write_text("\n".join(lines) + "\n")
    out = d / "out"
    cedem("sweep", spec, "--out", out, "--jobs", "2", "--quiet")
    return out


def test_phase_table_counts_veins_by_claim_1(sweep):
    r = script("phase_table.py", sweep, "--cedem", CEDEM, cwd=sweep)
    phase = pd.read_csv(sweep / "phase.csv")
    assert len(phase) == 4
    rows = pd.read_csv(sweep / "sweep.csv")
    for _, run in rows.iterrows():
        d = sweep / run["dir"]
        c1 = json.loads(cedem("claims", "--json", d))[0]
        clean = json.loads((d / "summary.json").read_text())["integrity"]["clean"]
        got = phase[(phase["seed"] == run["seed"]) & (phase["friction"] == run["contact.friction"])].iloc[0]
        assert got["stiff_area"] == pytest.approx(part(c1, "stiff_area")["value"])
        assert got["stiff_circularity"] == pytest.approx(part(c1, "stiff_circularity")["value"])
        assert bool(got["veins"]) == (clean and part(c1, "stiff_area")["holds"] is True
                                      and part(c1, "stiff_circularity")["holds"] is True)
        assert bool(got["clean"]) == clean
    assert r.stdout == (sweep / "phase.md").read_text()
    assert "| 0 | 0.25 | 2 |" in r.stdout and "| 20 | 0.25 | 2 |" in r.stdout


def test_friction_pairs_reads_compare_parts(sweep):
    r = script("friction_pairs.py", sweep, "--cedem", CEDEM, cwd=sweep)
    rows = pd.read_csv(sweep / "sweep.csv")
    held = np.zeros(4, dtype=int)
    for seed in (1, 2):
        d = {mu: sweep / rows[(rows["seed"] == seed) & (rows["contact.friction"] == mu)]["dir"].iloc[0]
             for mu in (0.0, 20.0)}
        c6 = next(c for c in json.loads(cedem("compare", "--json", d[0.0], d[20.0])) if c["id"] == "6")
        tails = [all(p["holds"] is True for p in c6["parts"] if p["name"].startswith("tail_")
                     and p["name"].endswith(mu)) for mu in ("_mu0", "_mu20")]
        held += np.array(tails + [part(c6, "high_force")["holds"] is True, part(c6, "max_force")["holds"] is True])
    table = [line for line in r.stdout.splitlines() if "cell_type.soft.stiffness=250" in line]
    assert len(table) == 3, r.stdout
    assert table[1].split(" | ")[1:5] == [f"{k}/2" for k in held], table[1]


def test_force_perimeter_on_runs(tmp_path):
    # Eight cells in a box of side 3: they touch from the start.
    runs = [tmp_path / f"mixture-{seed}" for seed in (1, 2)]
    for seed, d in zip((1, 2), runs):
        cedem("run", REPO / "scenarios" / "mixture.toml", "--out", d, "--quiet", "--seed", seed,
              "--set", "domain.size=[3.0, 3.0]", "--set", "initial.count=8",
              "--set", "run.duration=0.04", "--set", "run.output_interval=0.01")
    r = script("force_perimeter.py", *runs, "--every", "1", "--self-contact", cwd=tmp_path)
    for d in runs:
        lines = [line for line in r.stdout.splitlines() if line.startswith(f"| {d} |")]
        assert len(lines) == 1, r.stdout
        # The stiff/soft ratios at the frame it names (none is confluent:
        # the last), from cell_frames.csv.
        row = [c.strip() for c in lines[0].strip().strip("|").split("|")]
        cells = pd.read_csv(d / "cell_frames.csv")
        t = float(row[1])
        assert t == pytest.approx(cells["time"].max())
        at = cells[np.isclose(cells["time"], t)].assign(per=lambda c: c["contact_force"] / c["perimeter"])
        m = at.groupby("type")[["contact_force", "per", "perimeter"]].mean()
        got = [float(x) for x in row[2:5]]
        want = list(m.loc["stiff"] / m.loc["soft"])
        assert got == pytest.approx(want, abs=5e-4), (got, want)
    assert r.stdout.count("stiff rings touch themselves") == 2
    assert r.stdout.rstrip().splitlines()[-1].startswith("F_c / L stiff/soft:")


def load_force_perimeter():
    spec = importlib.util.spec_from_file_location("force_perimeter", STUDIES / "force_perimeter.py")
    m = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(m)
    return m


def test_self_contact_takes_the_minimum_image():
    """A hairpin ring whose two arms lie 0.1 apart (under r_R = 0.12), one on
    either side of the periodic edge y = ±2 of a box of side 4: folded into the
    box, its arms sit almost a box apart, yet they touch."""
    m = load_force_perimeter()
    # Two arms along x at y = ±0.05, 12 beads each, joined at the ends.
    xs = np.linspace(-0.6, 0.6, 12)
    ring = np.concatenate([np.stack([xs, np.full(12, -0.05)], 1), np.stack([xs[::-1], np.full(12, 0.05)], 1)])
    f_open, touches = m.ring_self_contact(ring, None, 1e4, 0.12)
    assert touches
    # The same ring about the box's edge y = ±2, folded back into the box.
    box = np.array([4.0, 4.0])
    moved = ring + np.array([0.0, 2.0])
    folded = moved - box * np.round(moved / box)
    assert folded[:, 1].max() - folded[:, 1].min() > 3.0
    f_periodic, touches = m.ring_self_contact(folded, box, 1e4, 0.12)
    assert touches
    np.testing.assert_allclose(f_periodic, f_open, atol=1e-9)
    # Without the minimum image, the beads across the edge would not count.
    f_naive, _ = m.ring_self_contact(folded, None, 1e4, 0.12)
    assert np.abs(f_naive - f_open).max() > 1.0
    # Newton's third law: the ring's own repulsion sums to zero.
    np.testing.assert_allclose(f_periodic.sum(axis=0), 0.0, atol=1e-9)
