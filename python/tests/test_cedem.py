"""Tests of the Python package: overrides, errors, stepping, arrays, seeds,
divisions, blow-ups, and runs written by cedem.run / cedem run read back by
cedem.load. Small tissues, so that the whole file takes seconds."""

import _thread
import json
import os
import signal
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import cedem

REPO = Path(__file__).resolve().parents[2]
MIXTURE = str(REPO / "scenarios" / "mixture.toml")

# Eight cells of the mixture in a 6×6 box: they grow and divide within t = 0.05.
SMALL = {
    "initial.count": 8,
    # Near the division area, so that cells divide at the first check.
    "initial.area": 0.95,
    "domain.size": [5.0, 5.0],
    "run.duration": 0.05,
    "run.output_interval": 0.01,
}


def small(seed=1, threads=2, **extra):
    return cedem.Simulation.from_file(MIXTURE, overrides={**SMALL, **extra}, seed=seed, threads=threads)


def folded_difference(a, b, box):
    """a − b with each component folded into [−L/2, L/2]."""
    d = a - b
    return d - box * np.round(d / box)


# --- loading and overrides ---------------------------------------------------


def test_overrides_take_effect():
    sim = cedem.Simulation.from_file(
        MIXTURE,
        overrides={
            "contact.friction": 20,
            "domain.size": [7, 8.5],
            "cell_type.soft.stiffness": 300.0,
            "initial.kind": "random_mixture",
            "initial.count": 5,
            "run.stop_at_confluence": True,
            "initial.proportions": {"soft": 1.0, "stiff": 0.0},
        },
        seed=42,
    )
    p = sim.parameters()
    assert p["contact"]["friction"] == 20.0
    assert p["domain"]["size"] == [7.0, 8.5]
    assert p["run"]["seed"] == 42 and sim.seed == 42
    assert p["run"]["stop_at_confluence"] is True
    soft = [t for t in p["cell_type"] if t["name"] == "soft"][0]
    assert soft["stiffness"] == 300.0
    assert sim.n_cells == 5
    assert set(sim.cells()["type"]) == {"soft"}
    text = sim.scenario()
    assert "friction = 20.0" in text and "seed 42" in text
    # The list form is --set as it is.
    sim2 = cedem.Simulation.from_file(MIXTURE, overrides=["contact.friction=7", "initial.count=3"])
    assert sim2.parameters()["contact"]["friction"] == 7.0 and sim2.n_cells == 3


def test_numpy_values_are_overrides():
    sim = cedem.Simulation.from_file(
        MIXTURE,
        overrides={"domain.size": np.array([6.0, 7.0]), "initial.count": np.int64(4), "contact.friction": np.float32(2.5)},
    )
    p = sim.parameters()
    assert p["domain"]["size"] == [6.0, 7.0] and p["contact"]["friction"] == 2.5 and sim.n_cells == 4


def test_unknown_key_is_a_value_error_naming_the_key():
    with pytest.raises(ValueError) as e:
        cedem.Simulation.from_file(MIXTURE, overrides={"contact.frction": 20})
    msg = str(e.value)
    assert "key `contact.frction`" in msg
    assert "did you mean `contact.friction`?" in msg
    assert "--set contact.frction=20" in msg


def test_bad_value_is_a_value_error_naming_the_key():
    with pytest.raises(ValueError, match=r"key `contact.friction`.*expected f64"):
        cedem.Simulation.from_file(MIXTURE, overrides={"contact.friction": "abc"})
    with pytest.raises(ValueError, match=r"key `run.dt`: the time step dt must be a positive number"):
        cedem.Simulation.from_file(MIXTURE, overrides={"run.dt": -1})


def test_initial_state_that_does_not_fit_is_a_value_error():
    with pytest.raises(ValueError, match=r"key `initial.count`: could place only \d+ of 100000 cells"):
        cedem.Simulation.from_file(MIXTURE, overrides={"initial.count": 100000})


def test_error_in_the_file_names_file_and_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(Path(MIXTURE).read_text().replace("friction = 0.0", "frction = 0.0"))
    with pytest.raises(ValueError) as e:
        cedem.Simulation.from_file(bad)
    line = next(k for k, l in enumerate(bad.read_text().splitlines(), 1) if l.startswith("frction"))
    assert f"bad.toml:{line}: key `contact.frction`: unknown key" in str(e.value)


def test_missing_file_and_bad_override_types():
    with pytest.raises(ValueError, match="cannot read the scenario file"):
        cedem.Simulation.from_file("no/such/scenario.toml")
    with pytest.raises(TypeError):
        cedem.Simulation.from_file(MIXTURE, overrides={"contact.friction": object()})
    with pytest.raises(TypeError):
        cedem.Simulation.from_file(MIXTURE, overrides="contact.friction=1")


# --- stepping and the state ----------------------------------------------------


def test_step_moves_beads_and_advances_time():
    sim = small()
    assert sim.time == 0.0 and sim.step_count == 0
    x0 = sim.positions()
    sim.step()
    assert sim.step_count == 1
    sim.step(99)
    assert sim.step_count == 100
    assert sim.time == pytest.approx(100 * sim.dt, rel=1e-12)
    x1 = sim.positions()
    assert x1.shape == x0.shape
    assert np.abs(x1 - x0).max() > 1e-6, "growing cells move"
    assert np.isfinite(x1).all()
    # The arrays are copies.
    x1[:] = 0.0
    assert np.abs(sim.positions()).max() > 0.0


def test_arrays_are_consistent():
    sim = small()
    sim.step(300)
    n = sim.n_beads
    for a in (sim.positions(), sim.velocities(), sim.forces(), sim.contact_forces()):
        assert a.shape == (n, 2) and a.dtype == np.float64
    bc = sim.bead_cell()
    assert bc.shape == (n,) and bc.dtype == np.int64
    cells = sim.cells()
    nc = sim.n_cells
    for key, a in cells.items():
        assert len(a) == nc, key
    assert cells["centroid"].shape == (nc, 2)
    beads_per_cell = np.bincount(bc, minlength=nc)
    assert beads_per_cell.sum() == n
    assert (beads_per_cell == sim.parameters()["mechanics"]["beads_per_cell"]).all()
    # Beads of a cell are contiguous.
    assert (np.diff(bc) >= 0).all()
    assert list(cells["type"]) == [sim.types[t] for t in cells["type_id"]]
    assert (cells["area"] > 0).all() and (cells["circularity"] <= 1.0).all()
    # The centroid of each ring, folded into the box, is the measured one.
    box = np.array(sim.parameters()["domain"]["size"])
    x = sim.positions()
    for c in range(nc):
        ring = x[bc == c]
        xs, ys = ring[:, 0], ring[:, 1]
        cross = xs * np.roll(ys, -1) - np.roll(xs, -1) * ys
        area = cross.sum() / 2
        cen = np.array([((xs + np.roll(xs, -1)) * cross).sum(), ((ys + np.roll(ys, -1)) * cross).sum()]) / (6 * area)
        assert area == pytest.approx(cells["area"][c], rel=1e-9)
        assert np.abs(folded_difference(cen, cells["centroid"][c], box)).max() < 1e-9
    s = sim.summary()
    assert s["beads"] == n and s["cells"]["total"] == nc
    assert s["cells"]["stiff"] + s["cells"]["soft"] == nc
    assert s["steps"] == 300 and s["time"] == pytest.approx(sim.time)
    assert 0.0 < s["coverage"] < 1.0 and s["porosity"] == pytest.approx(1 - s["coverage"])


def test_same_seed_same_bits_different_seed_differs():
    # Same seed, other thread count and other cuts of the steps: same bits.
    a, b, c = small(seed=7), small(seed=7, threads=1), small(seed=8)
    a.step(200)
    b.step(50)  # how the steps are cut does not matter
    b.step(150)
    c.step(200)
    assert np.array_equal(a.positions(), b.positions())
    assert np.array_equal(a.velocities(), b.velocities())
    assert a.checksum() == b.checksum()
    assert a.positions().shape != c.positions().shape or not np.array_equal(a.positions(), c.positions())
    assert a.checksum() != c.checksum()


def test_contact_forces_and_velocities_whatever_the_cut_of_the_steps():
    # The steps inside one call skip the contact forces and, with friction,
    # leave their closing kick to the next step; what Python sees after the
    # call has the bits of one step at a time.
    for friction in (0.0, 20.0):
        a, b = small(seed=3, **{"contact.friction": friction}), small(seed=3, **{"contact.friction": friction})
        a.step(120)
        for _ in range(120):
            b.step(1)
        assert np.any(a.contact_forces() != 0.0)
        for what in ("positions", "velocities", "forces", "contact_forces"):
            assert np.array_equal(getattr(a, what)(), getattr(b, what)()), (friction, what)


def test_run_goes_to_the_duration_and_on():
    sim = small()
    assert sim.run() == "completed"
    assert sim.step_count == round(SMALL["run.duration"] / sim.dt)
    assert sim.time == pytest.approx(SMALL["run.duration"])
    sim.run()  # already there: nothing
    assert sim.step_count == 500
    sim.run(duration=0.01)
    assert sim.step_count == 600
    with pytest.raises(ValueError):
        sim.run(duration=-1.0)
    with pytest.raises(ValueError):
        sim.run(duration=float("nan"))


def test_cells_divide_in_a_growing_tissue():
    sim = small()
    before = sim.cells()
    assert (before["generation"] == 0).all() and (before["parent"] == -1).all()
    sim.run(duration=0.05)
    after = sim.cells()
    assert sim.n_cells > 8
    s = sim.summary()
    assert s["divisions"] > 0 and s["cells"]["total"] == sim.n_cells
    daughters = after["parent"] >= 0
    assert daughters.any()
    assert set(after["parent"][daughters]) <= set(before["id"])
    assert (after["generation"][daughters] == 1).all()
    assert len(set(after["id"])) == sim.n_cells


def test_blow_up_raises_and_keeps_the_last_good_state():
    sim = small(**{"run.dt": 0.003, "division.interval": 0.03, "run.output_interval": 0.03})
    with pytest.raises(cedem.BlowUp) as e:
        sim.run(duration=1.0)
    assert isinstance(e.value, RuntimeError)
    assert "Reduce run.dt" in str(e.value)
    assert 0 < sim.step_count < round(1.0 / 0.003)
    assert np.isfinite(sim.positions()).all()


def test_stop_at_confluence_as_the_command_line(tmp_path):
    over = {
        "initial.count": 6,
        "domain.size": [3.2, 3.2],
        "run.duration": 0.5,
        "run.output_interval": 0.01,
        "run.stop_at_confluence": True,
        "measure.confluence_threshold": 0.9,
    }
    sim = cedem.Simulation.from_file(MIXTURE, overrides=over, seed=2)
    assert sim.run() == "confluent"
    assert sim.step_count < 5000 and sim.step_count % 100 == 0
    assert sim.summary()["coverage"] >= 0.9
    summary = cedem.run(MIXTURE, tmp_path / "run", overrides=over, seed=2)
    assert summary["status"] == "confluent"
    assert summary["steps"] == sim.step_count
    assert summary["checksum"] == sim.checksum()


def interrupt_after(seconds):
    """Ctrl-C for the main thread after `seconds`, as a signal would."""
    # Started from a parent that ignores SIGINT (a shell's background job),
    # Python leaves SIGINT ignored and `interrupt_main` does nothing: install
    # the handler an interactive interpreter has.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    t = threading.Timer(seconds, _thread.interrupt_main)
    t.start()
    return t


def test_ctrl_c_stops_stepping_promptly():
    sim = small()
    # 50 time units of this tissue take far longer than the bound below.
    timer = interrupt_after(0.3)
    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        sim.run(duration=50.0)
    elapsed = time.monotonic() - start
    timer.join()
    assert elapsed < 3.0, f"KeyboardInterrupt came after {elapsed:.1f} s"
    assert 0 < sim.step_count < 500_000
    # The state is the one after the last whole step, and steps on.
    n = sim.step_count
    sim.step(10)
    assert sim.step_count == n + 10 and np.isfinite(sim.positions()).all()


def test_ctrl_c_stops_a_run_into_a_directory_with_its_outputs(tmp_path):
    out = tmp_path / "run"
    timer = interrupt_after(0.5)
    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        cedem.run(MIXTURE, out, overrides={**SMALL, "run.duration": 50.0, "run.output_interval": 0.1})
    elapsed = time.monotonic() - start
    timer.join()
    assert elapsed < 5.0, f"KeyboardInterrupt came after {elapsed:.1f} s"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted"
    assert (out / "checkpoint.ckpt").exists()
    assert cedem.load(out)[-1].step == summary["steps"]


# --- runs in a directory ---------------------------------------------------------


def test_run_and_load_round_trip(tmp_path):
    out = tmp_path / "run"
    summary = cedem.run(MIXTURE, out, overrides=SMALL, seed=3, threads=2)
    for f in ("scenario.toml", "summary.json", "timeseries.csv", "cells.csv", "trajectory.gsd", "final.png"):
        assert (out / f).exists(), f
    assert summary["status"] == "completed"
    assert summary == json.loads((out / "summary.json").read_text())

    run = cedem.load(out)
    assert len(run) == 6  # t = 0, 0.01, …, 0.05
    assert np.all(np.diff(run.times) > 0)
    assert run.times[0] == 0.0 and run.times[-1] == pytest.approx(0.05)
    assert run.types == ["stiff", "soft"] and list(run.box) == SMALL["domain.size"]
    assert run.summary["checksum"] == summary["checksum"]
    assert run.parameters["run"]["seed"] == 3
    assert run.scenario == (out / "scenario.toml").read_text()
    frames = list(run)
    assert [f.index for f in frames] == list(range(6))
    assert [f.step for f in frames] == [0, 100, 200, 300, 400, 500]
    assert run[-1].step == run[5].step and run[-6].step == 0
    assert len(run[1:3]) == 2
    with pytest.raises(IndexError):
        run[6]
    with pytest.raises(IndexError):
        run[-7]
    assert frames[0].n_cells == 8 and frames[-1].n_cells == summary["cells"]["total"]
    assert frames[-1].count_by_type() == {t: summary["cells"][t] for t in run.types}

    # The same scenario and seed in memory ends in the state of the last frame.
    sim = small(seed=3)
    sim.run()
    assert sim.checksum() == summary["checksum"]
    last = run[-1]
    assert last.positions.shape == (sim.n_beads, 2)
    assert np.array_equal(last.bead_cell, sim.bead_cell())
    # Positions are stored in single precision, centred on the box.
    assert np.abs(folded_difference(last.positions, sim.positions(), run.box)).max() < 1e-5
    assert np.array_equal(last.velocities, sim.velocities())
    assert np.array_equal(last.contact_forces, sim.contact_forces())
    cells = sim.cells()
    for key in ("id", "type_id", "generation", "parent", "lineage", "area", "perimeter", "circularity", "neighbours", "contacts", "contact_force", "stress", "stress_pressure", "stress_shear"):
        assert np.array_equal(last.cells[key], cells[key]), key
    # The stress of the cells in contact is that of their beads' contact forces.
    assert cells["stress"].shape == (last.n_cells, 3)
    assert np.allclose(cells["stress_pressure"], -0.5 * (cells["stress"][:, 0] + cells["stress"][:, 2]))
    assert np.any(cells["stress_pressure"] > 0.0)
    assert np.abs(last.cells["centroid"] - cells["centroid"]).max() < 1e-12
    assert np.array_equal(last.bead_cell_id, cells["id"][sim.bead_cell()])

    # The topology of a frame: its polygon classes are the sides of its cells.
    topo = run.topology()
    assert sum(topo["polygons"]) == last.n_cells
    assert [sum(1 for n in last.cells["neighbours"] if n == k) for k in range(len(topo["polygons"]))] == topo["polygons"]
    assert topo["mean_sides"] == pytest.approx(np.mean(last.cells["neighbours"]))
    ex = run.exchanges()
    assert len(ex) == len(run) and ex[0]["t1"] is None
    assert all(e["t1"] is not None and e["removed"] == 0 for e in ex[1:])
    assert sum(e["divisions"] for e in ex[1:]) == summary["divisions"]


def test_run_refuses_a_used_directory_unless_forced(tmp_path):
    out = tmp_path / "run"
    over = {**SMALL, "run.duration": 0.01}
    cedem.run(MIXTURE, out, overrides=over)
    with pytest.raises(FileExistsError, match="already holds a run"):
        cedem.run(MIXTURE, out, overrides=over)
    s = cedem.run(MIXTURE, out, overrides={**over, "run.duration": 0.02}, force=True)
    assert s["steps"] == 200 and len(cedem.load(out)) == 3
    with pytest.raises(ValueError, match="contact.frction"):
        cedem.run(MIXTURE, tmp_path / "bad", overrides={"contact.frction": 1})
    assert not (tmp_path / "bad").exists(), "a bad scenario writes nothing"
    with pytest.raises(OSError):
        cedem.load(tmp_path / "nothing")


def test_load_reads_the_whole_frames_of_a_cut_trajectory(tmp_path):
    out = tmp_path / "run"
    cedem.run(MIXTURE, out, overrides={**SMALL, "run.output_interval": 0.002})
    whole = cedem.load(out)
    assert len(whole) == 26 and whole.skipped is None
    path = out / "trajectory.gsd"
    data = path.read_bytes()
    path.write_bytes(data[: len(data) * 6 // 10])  # a full disk, a copy cut short
    with pytest.warns(UserWarning, match=r"read \d+ frames, skipped"):
        run = cedem.load(out)
    assert 5 < len(run) < len(whole)
    frames, reason = run.skipped
    assert frames >= 1 and "cut short" in reason
    # The frames read are those written.
    last = run[-1]
    same = whole[len(run) - 1]
    assert last.step == same.step
    assert np.array_equal(last.positions, same.positions)
    assert np.array_equal(last.cells["area"], same.cells["area"])


def test_same_bits_as_the_command_line(tmp_path):
    exe = os.environ.get("CEDEM_BIN")
    if not exe:
        pytest.skip("CEDEM_BIN (the cedem binary) is not set; `cargo test --test python` sets it")
    out = tmp_path / "cli"
    args = [exe, "run", MIXTURE, "--out", str(out), "--seed", "11", "--threads", "1", "--quiet"]
    for k, v in SMALL.items():
        args += ["--set", f"{k}={json.dumps(v)}"]
    subprocess.run(args, check=True, capture_output=True)
    cli = json.loads((out / "summary.json").read_text())
    sim = small(seed=11)
    sim.run()
    assert sim.checksum() == cli["checksum"]
    # The last frame's contact forces (stored as float64), which both sides
    # record only on the steps whose state is seen.
    last = cedem.load(out)[-1]
    assert last.step == cli["steps"]
    assert np.any(last.contact_forces != 0.0)
    assert np.array_equal(last.contact_forces, sim.contact_forces())
    mine = sim.summary()
    for key in ("steps", "beads", "cells", "mean_area", "coverage", "divisions", "crossings", "max_bond"):
        assert mine[key] == cli[key], key
