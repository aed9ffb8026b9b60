"""Smoke tests of examples/: each script runs on a small tissue and writes
what it says. Needs matplotlib: skipped without it, unless
CEDEM_REQUIRE_PYTHON=1, where its absence fails."""

import csv
import os
import subprocess
import sys
from pathlib import Path

import pytest

import cedem

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"

try:
    import matplotlib  # noqa: F401
except ImportError:
    if os.environ.get("CEDEM_REQUIRE_PYTHON") == "1":
        raise
    pytest.skip("matplotlib is not installed (pip install matplotlib)", allow_module_level=True)


def script(name, *args, cwd):
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run(
        [sys.executable, str(EXAMPLES / name), *map(str, args)],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )


def is_png(path):
    return path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_area_distribution(tmp_path):
    run_dir = tmp_path / "run"
    cedem.run(
        REPO / "scenarios" / "mixture.toml",
        run_dir,
        overrides={"initial.count": 8, "domain.size": [6, 6], "run.duration": 0.03, "run.output_interval": 0.01},
    )
    r = script("area_distribution.py", run_dir, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    png = run_dir / "area_distribution.png"
    assert is_png(png)
    assert str(png) in r.stdout
    n = cedem.load(run_dir)[-1].n_cells
    assert r.stdout.startswith(f"{n} cells at t = 0.03")
    # Another frame, another file.
    r = script("area_distribution.py", run_dir, "--frame", "0", "--out", tmp_path / "first.png", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert is_png(tmp_path / "first.png") and r.stdout.startswith("8 cells at t = 0:")
    # No run there: a clear error, no picture.
    r = script("area_distribution.py", tmp_path / "nothing", cwd=tmp_path)
    assert r.returncode != 0
    assert "scenario.toml" in r.stderr or "trajectory.gsd" in r.stderr
    assert not (tmp_path / "nothing" / "area_distribution.png").exists()


def test_friction_sweep(tmp_path):
    out = tmp_path / "sweep"
    r = script("friction_sweep.py", "--quick", "--mu", "0,10", "--out", out, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert is_png(out / "friction_sweep.png")
    # The runs are cedem.sweep's: a run directory per μ and the sweep's table.
    assert "contact.friction" in (out / "friction_sweep.toml").read_text()
    with open(out / "sweep" / "sweep.csv") as f:
        rows = list(csv.DictReader(f))
    assert [float(row["contact.friction"]) for row in rows] == [0.0, 10.0]
    assert [row["dir"] for row in rows] == ["runs/contact.friction=0__seed=1", "runs/contact.friction=10__seed=1"]
    for row in rows:
        assert row["status"] == "completed"
        assert float(row["time"]) == pytest.approx(0.1)
        assert int(row["cells.total"]) > 8, "the quick tissue divides"
        assert int(row["cells.stiff"]) + int(row["cells.soft"]) == int(row["cells.total"])
    assert f"mu = 10, seed 1: completed, {rows[1]['cells.total']} cells at t = 0.1" in r.stdout
    # The μ = 0 point is the in-memory run of the same overrides.
    sim = cedem.Simulation.from_file(
        REPO / "scenarios" / "mixture.toml",
        overrides={"initial.count": 8, "domain.size": [6.0, 6.0], "run.duration": 0.1, "contact.friction": 0.0},
        seed=1,
    )
    sim.run()
    assert int(rows[0]["cells.total"]) == sim.n_cells
    assert rows[0]["checksum"] == sim.checksum()
