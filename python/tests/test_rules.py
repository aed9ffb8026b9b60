"""Rules written in Python: the rule points against the built-in death rule,
resume after kill -9 with rules, refused edits, the run directory's record of
its rules, a rule that raises, and the four examples of examples/rule_*.py."""

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import cedem

REPO = Path(__file__).resolve().parents[2]
INCLUSION = str(REPO / "scenarios" / "inclusion.toml")
MIXTURE = str(REPO / "scenarios" / "mixture.toml")

# A small inclusion whose cells die: the threshold is above the rest area of
# a ring (≈ 0.46), so that the cells that do not grow past it in time go.
DYING = {
    "domain.size": [7, 7],
    "initial.inclusion_radius": 1.5,
    "run.duration": 0.4,
    "run.output_interval": 0.04,
    "run.checkpoint_interval": 0.04,
    "death.area": 0.5,
    "death.duration": 0.06,
}


def death_rule(area, duration):
    """The built-in [death] rule, in Python: a cell whose area stayed below
    ``area`` for ``duration`` is removed; the time it fell below is kept in
    ``cell_data["below_since"]``."""

    def death(sim):
        c = sim.cells()
        below = c["area"] < area
        since = sim.cell_data["below_since"] if "below_since" in sim.cell_data else np.full(len(below), np.nan)
        since = np.where(below, np.where(np.isnan(since), sim.time, since), np.nan)
        sim.cell_data["below_since"] = since
        dead = below & (sim.time - since >= duration - 1e-12)
        if dead.any():
            sim.remove_cells(c["id"][dead])

    return death


def test_a_python_death_rule_gives_the_bits_of_the_built_in_one(tmp_path):
    built_in = cedem.run(INCLUSION, tmp_path / "built_in", overrides=DYING)
    assert built_in["deaths"] > 0, built_in
    rule = death_rule(DYING["death.area"], DYING["death.duration"])
    ruled = cedem.run(
        INCLUSION, tmp_path / "rule", overrides={**DYING, "death.enabled": False}, rules=[rule]
    )
    assert ruled["deaths"] == built_in["deaths"]
    assert ruled["checksum"] == built_in["checksum"]
    # In memory, with add_rule, the same.
    sim = cedem.Simulation.from_file(INCLUSION, overrides={**DYING, "death.enabled": False})
    sim.add_rule(rule)
    sim.run()
    assert sim.summary()["checksum"] == built_in["checksum"]
    # The run directory names its rule, and its cells.csv has the column.
    record = json.loads((tmp_path / "rule" / "rules.json").read_text())
    assert [r["name"] for r in record] == ["death_rule.<locals>.death"]
    assert len(record[0]["source_sha256"]) == 64
    header = (tmp_path / "rule" / "cells.csv").read_text().splitlines()[0]
    assert header.endswith(",pressure_factor,stiffness_factor,user_below_since")


def test_a_rule_reads_the_forces_of_the_cells_the_check_just_made():
    # The list and forces of new cells wait for the first read that needs
    # them: forces(), contact_forces() and cells() must see every ring.
    seen = []

    def look(sim):
        before = sim.n_cells
        forces = sim.forces()
        seen.append((before, int(np.sum(np.all(forces == 0.0, axis=1)))))
        assert len(forces) == sim.n_beads
        assert len(sim.cells()["id"]) == before
        assert len(sim.contact_forces()) == sim.n_beads

    sim = cedem.Simulation.from_file(INCLUSION, overrides={"domain.size": [7, 7], "initial.inclusion_radius": 1.5})
    sim.add_rule(look)
    sim.run(0.2)
    counts = [n for n, _ in seen]
    assert counts[-1] > counts[0], "cells divided at the checks"
    # A new bead's force is 0 until the list and forces are computed for it.
    assert all(zero == 0 for _, zero in seen), seen
    # Reading forces in a rule changes no bit.
    plain = cedem.Simulation.from_file(INCLUSION, overrides={"domain.size": [7, 7], "initial.inclusion_radius": 1.5})
    plain.run(0.2)
    assert plain.checksum() == sim.checksum()


def test_the_rule_benchmark_runs_and_each_python_death_rule_gives_the_built_in_bits():
    r = subprocess.run(
        [sys.executable, str(REPO / "bench" / "rules.py"), "--rounds", "1", "--duration", "0.3",
         "--death-area", "0.5", "--death-duration", "0.06"],
        capture_output=True, text=True,
    )
    assert r.returncode == 0, r.stderr
    # "  <variant>  <seconds> s  (...)  checksum <hex>  deaths <n>"
    rows = {re.match(r"\s*(.+?)\s+[\d.]+ s\s", line).group(1): line for line in r.stdout.splitlines()[1:]}
    checksum = {k: v.split("checksum ")[1].split()[0] for k, v in rows.items()}
    deaths = {k: int(v.split("deaths ")[1]) for k, v in rows.items()}
    assert deaths["[death] built in"] > 0, r.stdout
    assert checksum["empty rule"] == checksum["no rule"], r.stdout
    for rule in ("death rule", "on cells()"):
        assert checksum[rule] == checksum["[death] built in"], r.stdout
        assert deaths[rule] == deaths["[death] built in"], r.stdout


def lognormal(sim):
    """Newborn cells draw a log-normal pressure factor (a stateful rule with
    randomness: ``cell_data`` and ``sim.rng``)."""
    c = sim.cells()
    ids = c["id"].astype(float)
    born_as = sim.cell_data["born_as"] if "born_as" in sim.cell_data else np.full(len(ids), np.nan)
    new = born_as != ids
    if new.any():
        sim.set_cells(c["id"][new], pressure_factor=sim.rng("birth").lognormal(0.0, 0.3, int(new.sum())))
        sim.cell_data["born_as"] = ids


def test_kill_9_then_resume_with_the_same_rules_gives_the_bits_of_one_run(tmp_path):
    scenario = {**DYING, "run.duration": 0.6, "run.checkpoint_interval": 0.03}
    whole = cedem.run(INCLUSION, tmp_path / "whole", overrides=scenario, rules=[lognormal])
    factors = column(tmp_path / "whole" / "cells.csv", "pressure_factor")
    assert np.ptp(factors) > 0.1, "the rule drew factors"
    script = tmp_path / "go.py"
    script.write_text(
        "import sys\n"
        f"sys.path.insert(0, {str(Path(__file__).parent)!r})\n"
        "import cedem\n"
        "from test_rules import lognormal, INCLUSION\n"
        f"cedem.run(INCLUSION, sys.argv[1], overrides={scenario!r}, rules=[lognormal])\n"
    )
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, str(script), str(out)])
    series = out / "timeseries.csv"
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        if series.exists() and len(series.read_text().splitlines()) >= 6:
            break
        time.sleep(0.02)
    assert proc.poll() is None, "the run ended before it could be killed"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (out / "summary.json").exists()
    # Without its rules, the command line refuses it, naming the rule.
    exe = os.environ.get("CEDEM_BIN")
    if exe:
        r = subprocess.run([exe, "resume", str(out)], capture_output=True, text=True)
        assert r.returncode != 0
        assert "lognormal" in r.stderr and "cedem.resume" in r.stderr, r.stderr
    with pytest.raises(ValueError, match="without rules|rules"):
        cedem.resume(out, rules=[death_rule(0.5, 0.06)])
    resumed = cedem.resume(out, rules=[lognormal])
    assert resumed["checksum"] == whole["checksum"]
    assert (out / "cells.csv").read_text() == (tmp_path / "whole" / "cells.csv").read_text()
    # The per-frame table with the rule's column, rebuilt on resume.
    frames = (out / "cell_frames.csv").read_text()
    assert frames == (tmp_path / "whole" / "cell_frames.csv").read_text()
    assert frames.splitlines()[0].endswith(",can_divide,user_born_as")


def mark(sim):
    """Sets every per-cell field a rule can set, as functions of the id."""
    ids = sim.ids()
    sim.set_cells(ids, pressure_factor=1 + 0.25 * (ids % 3), stiffness_factor=1 + 0.5 * (ids % 2),
                  can_divide=ids % 4 != 1)
    sim.cell_data["mark"] = 0.5 * ids


def test_every_frame_output_carries_the_factors_can_divide_and_user_columns(tmp_path):
    out = tmp_path / "marked"
    overrides = {"initial.count": 6, "domain.size": [6, 6], "run.duration": 0.12,
                 "run.output_interval": 0.03, "division.interval": 0.03}
    cedem.run(MIXTURE, out, overrides=overrides, rules=[mark])
    run = cedem.load(out)
    # A frame is written before the rules of its step: frame 0 and 1 come
    # before the first rule, the frames after it carry what it set.
    assert "mark" not in run[1].cell_data
    assert (run[0].cells["pressure_factor"] == 1).all() and run[0].cells["can_divide"].all()
    for frame in list(run)[2:]:
        ids = frame.cells["id"]
        assert frame.cells["pressure_factor"].tolist() == (1 + 0.25 * (ids % 3)).tolist()
        assert frame.cells["stiffness_factor"].tolist() == (1 + 0.5 * (ids % 2)).tolist()
        assert frame.cells["can_divide"].tolist() == (ids % 4 != 1).tolist()
        assert frame.cell_data["mark"].tolist() == (0.5 * ids).tolist()
    pd = pytest.importorskip("pandas")
    df = pd.read_csv(out / "cell_frames.csv")
    later = df[df.frame >= 2]
    assert (later.user_mark == 0.5 * later.id).all()
    assert (later.pressure_factor == 1 + 0.25 * (later.id % 3)).all()
    assert (later.can_divide == (later.id % 4 != 1)).all()
    assert df[df.frame < 2].user_mark.isna().all()


def test_cedem_convert_writes_the_rules_fields_from_the_trajectory(tmp_path):
    exe = os.environ.get("CEDEM_BIN")
    if not exe:
        pytest.skip("CEDEM_BIN (the cedem binary) is not set; `cargo test --test python` sets it")
    out = tmp_path / "marked"
    overrides = {"initial.count": 6, "domain.size": [6, 6], "run.duration": 0.12,
                 "run.output_interval": 0.03, "division.interval": 0.03}
    cedem.run(MIXTURE, out, overrides=overrides, rules=[mark])
    table = (out / "cell_frames.csv").read_text()
    (out / "cell_frames.csv").unlink()
    r = subprocess.run([exe, "convert", str(out), "--vtk", "--csv"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert (out / "cell_frames.csv").read_text() == table
    vtp = (out / "vtk" / "frame_000004.vtp").read_text()
    assert all(f'Name="{n}"' in vtp for n in ["pressure_factor", "stiffness_factor", "can_divide", "user_mark"])
    assert 'Name="user_mark"' not in (out / "vtk" / "frame_000001.vtp").read_text()


def test_a_run_without_rules_refuses_a_resume_with_them(tmp_path):
    cedem.run(MIXTURE, tmp_path / "plain", overrides={"initial.count": 4, "domain.size": [5, 5], "run.duration": 0.02})
    with pytest.raises(ValueError, match="without rules"):
        cedem.resume(tmp_path / "plain", rules=[lognormal])


def small():
    return cedem.Simulation.from_file(
        MIXTURE, overrides={"initial.count": 6, "domain.size": [5, 5], "initial.area": 0.9}
    )


def test_every_bad_edit_raises_value_error_and_changes_nothing():
    sim = small()
    sim.step(20)
    ids = sim.cells()["id"]
    before, cells = sim.checksum(), sim.cells()
    bad = [
        lambda: sim.set_cells([ids[0], 10_000], pressure_factor=2.0),
        lambda: sim.set_cells([ids[0], ids[0]], pressure_factor=2.0),
        lambda: sim.set_cells(ids[:2], type="no such type"),
        lambda: sim.set_cells(ids[:2], type=7),
        lambda: sim.set_cells(ids[:2], pressure_factor=-1.0),
        lambda: sim.set_cells(ids[:2], stiffness_factor=float("nan")),
        lambda: sim.set_cells(ids[:2], stiffness_factor=[1.0, float("inf")]),
        lambda: sim.set_cells(ids[:2], pressure_factor=[1.0, 2.0, 3.0]),
        lambda: sim.set_cells(ids[:2], can_divide=[True]),
        lambda: sim.set_cells(ids[:2], type=["soft"]),
        lambda: sim.set_cells([-1], pressure_factor=2.0),
        lambda: sim.set_cells([0.5], pressure_factor=2.0),
        lambda: sim.remove_cells([ids[0], 10_000]),
        lambda: sim.divide_cells([10_000]),
        lambda: sim.divide_cells(ids[:1], angle=float("nan")),
        lambda: sim.cell_data.__setitem__("x", np.zeros(len(ids) + 1)),
        lambda: sim.cell_data.__setitem__("a,b", np.zeros(len(ids))),
        lambda: sim.add_rule(lambda s: None, every=-1.0),
    ]
    for k, edit in enumerate(bad):
        with pytest.raises(ValueError):
            edit()
        assert sim.checksum() == before, k
    after = sim.cells()
    for key in cells:
        assert np.array_equal(cells[key], after[key]), key
    assert len(sim.cell_data) == 0


def test_edits_act_and_pass_to_daughters():
    sim = small()
    ids = sim.cells()["id"]
    sim.set_cells(ids[0], type="soft", stiffness_factor=0.5, pressure_factor=1.5)
    sim.cell_data["dose"] = np.arange(len(ids), dtype=float)
    c = sim.cells()
    assert c["type"][0] == "soft" and c["stiffness_factor"][0] == 0.5 and c["pressure_factor"][0] == 1.5
    assert sim.divide_cells(ids[0], angle=45.0) == 1
    c = sim.cells()
    kids = c["parent"] == ids[0]
    assert kids.sum() == 2
    assert np.all(c["stiffness_factor"][kids] == 0.5) and np.all(c["type"][kids] == "soft")
    assert np.all(sim.cell_data["dose"][kids] == 0.0)
    n = sim.n_cells
    assert sim.remove_cells(c["id"][kids]) == 2 and sim.n_cells == n - 2
    assert sim.summary()["deaths"] == 2
    sim.step(10)  # the edited state steps on
    # The same edits, the same bits; the rng is keyed by (seed, name, step).
    assert np.array_equal(sim.rng("a").random(3), sim.rng("a").random(3))
    assert not np.array_equal(sim.rng("a").random(3), sim.rng("b").random(3))


def test_a_rule_that_raises_stops_the_run_with_a_checkpoint(tmp_path):
    class Boom(Exception):
        pass

    def explodes(sim):
        if sim.time > 0.025:
            raise Boom("at %g" % sim.time)

    out = tmp_path / "boom"
    overrides = {"initial.count": 6, "domain.size": [5, 5], "run.duration": 0.1, "run.output_interval": 0.01}
    with pytest.raises(Boom) as raised:
        cedem.run(MIXTURE, out, overrides=overrides, rules=[(explodes, 0.01)])
    assert any("explodes" in str(f.name) for f in raised.traceback)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "rule_failed" and "explodes" in summary["message"]
    assert (out / "checkpoint.ckpt").exists() and len(cedem.load(out)) >= 3
    # In memory too, and a rule may not step the simulation.
    sim = small()
    sim.add_rule(explodes, every=0.01)
    with pytest.raises(Boom):
        sim.run(0.1)
    sim = small()
    sim.add_rule(lambda s: s.step())
    with pytest.raises(RuntimeError, match="cannot step"):
        sim.run(0.05)


EXAMPLES = REPO / "examples"


def example(name, *args, cwd):
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run(
        [sys.executable, str(EXAMPLES / name), *map(str, args)],
        cwd=cwd, env=env, capture_output=True, text=True, timeout=600,
    )


def column(path, name):
    """The column `name` of a cells.csv, by its header."""
    header = path.read_text().splitlines()[0].split(",")
    return np.loadtxt(path, delimiter=",", skiprows=1, usecols=header.index(name))


def test_example_drug(tmp_path):
    pytest.importorskip("matplotlib")
    r = example("rule_drug.py", tmp_path / "drug", "--small", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "drug" / "tumour_growth.png").read_bytes()[:4] == b"\x89PNG"
    factors = column(tmp_path / "drug" / "drug" / "cells.csv", "stiffness_factor")
    assert np.any(factors == 0.5)
    assert "without the drug" in r.stdout


def test_example_apoptosis(tmp_path):
    r = example("rule_apoptosis.py", tmp_path / "a", "--small", "--threshold", "5", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    removed = int(r.stdout.split()[0])
    assert removed > 0, r.stdout


def test_example_contact_inhibition(tmp_path):
    r = example("rule_contact_inhibition.py", tmp_path / "c", "--small", "--k", "2", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    free, held = [int(line.split(":")[1].split()[0]) for line in r.stdout.splitlines()]
    assert held < free, r.stdout


def test_example_lognormal(tmp_path):
    r = example("rule_lognormal.py", tmp_path / "l", "--small", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    factors = column(tmp_path / "l" / "cells.csv", "pressure_factor")
    assert np.ptp(factors) > 0.1 and np.all(factors > 0)
