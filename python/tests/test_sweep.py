"""cedem.sweep: in this process and on a dask.distributed LocalCluster of two
worker processes, the table of `cedem sweep`; a run whose worker is killed
resumes from its checkpoint on the restarted worker; a bad spec is a
ValueError that writes nothing. Needs pandas and dask.distributed: skipped
without them, unless CEDEM_REQUIRE_PYTHON=1, where their absence fails."""

import glob
import json
import os
import signal
import subprocess
import threading
import time
from pathlib import Path

import pytest

import cedem

try:
    import pandas as pd
    from distributed import Client, LocalCluster
except ImportError:
    if os.environ.get("CEDEM_REQUIRE_PYTHON") == "1":
        raise
    pytest.skip("pandas or dask.distributed is not installed (pip install pandas 'dask[distributed]')",
                allow_module_level=True)

REPO = Path(__file__).resolve().parents[2]
MIXTURE = REPO / "scenarios" / "mixture.toml"

# 2 × 2 grid points × 2 seeds of eight cells in a 6×6 box for t = 0.05.
SPEC = f"""scenario = "{MIXTURE}"
seeds = [1, 2]
[set]
"run.duration" = 0.05
"initial.count" = 8
"domain.size" = [6, 6]
[grid]
"contact.friction" = [0.0, 20.0]
"cell_type.soft.stiffness" = [100.0, 250.0]
"""

WALL = ["wall_seconds", "bead_steps_per_second"]


def write_spec(dir, text=SPEC):
    dir.mkdir(parents=True, exist_ok=True)
    path = dir / "spec.toml"
    path.write_text(text)
    return path


def assert_same_table(a, b):
    pd.testing.assert_frame_equal(a.drop(columns=WALL), b.drop(columns=WALL))


@pytest.fixture(scope="module")
def cli_table(tmp_path_factory):
    exe = os.environ.get("CEDEM_BIN")
    if not exe:
        pytest.skip("CEDEM_BIN (the cedem binary) is not set; `cargo test --test python` sets it")
    d = tmp_path_factory.mktemp("cli")
    out = d / "out"
    subprocess.run([exe, "sweep", str(write_spec(d)), "--out", str(out), "--quiet"], check=True,
                   capture_output=True)
    return pd.read_csv(out / "sweep.csv")


def cluster(n):
    return LocalCluster(n_workers=n, processes=True, threads_per_worker=1, dashboard_address=None)


def test_in_this_process_the_table_of_the_command_line(tmp_path, cli_table):
    table = cedem.sweep(write_spec(tmp_path), tmp_path / "out", jobs=2)
    assert len(table) == 8 and (table["status"] == "completed").all()
    assert_same_table(table, cli_table)
    assert (tmp_path / "out" / "aggregate.csv").is_file()
    # Again: nothing to run, the same table.
    assert_same_table(cedem.sweep(write_spec(tmp_path), tmp_path / "out"), cli_table)


def test_a_local_cluster_of_two_workers_gives_the_table_of_the_command_line(tmp_path, cli_table):
    with cluster(2) as c, Client(c) as client:
        table = cedem.sweep(write_spec(tmp_path), tmp_path / "out", client=client)
    assert list(table["dir"]) == list(cli_table["dir"])
    assert (table["status"] == "completed").all()
    assert_same_table(table, cli_table)
    agg = pd.read_csv(tmp_path / "out" / "aggregate.csv")
    assert list(agg["runs"]) == [2, 2, 2, 2]
    means = table.groupby(["contact.friction", "cell_type.soft.stiffness"], sort=False)["coverage"].mean()
    assert list(agg["coverage.mean"]) == pytest.approx(list(means), rel=1e-12)


def test_a_killed_worker_loses_only_its_run_since_the_checkpoint(tmp_path):
    # One run of 5000 steps with a checkpoint every 0.1 (1000 steps).
    spec = write_spec(tmp_path, SPEC.replace("seeds = [1, 2]", "seeds = [3]")
                      .replace('"run.duration" = 0.05', '"run.duration" = 0.5\n"run.checkpoint_interval" = 0.1')
                      .replace("[0.0, 20.0]", "[20.0]").replace("[100.0, 250.0]", "[100.0]"))
    out = tmp_path / "out"
    with cluster(1) as c, Client(c) as client:
        pid = next(iter(client.run(os.getpid).values()))
        result = {}
        sweeping = threading.Thread(target=lambda: result.update(table=cedem.sweep(spec, out, client=client)))
        sweeping.start()
        t = time.time()
        # Killed once the run has started (its first checkpoint is written
        # at step 0) and before it ends.
        while not glob.glob(str(out / "runs" / "*" / "checkpoint.ckpt")):
            assert time.time() - t < 60, "the run did not start"
            time.sleep(0.002)
        assert not glob.glob(str(out / "runs" / "*" / "summary.json")), "the run ended before the kill"
        os.kill(pid, signal.SIGKILL)
        sweeping.join(timeout=120)
        assert not sweeping.is_alive()
    table = result["table"]
    assert list(table["status"]) == ["completed"]
    summary = json.loads((out / table["dir"][0] / "summary.json").read_text())
    assert summary["resumed_from_step"] is not None, "the run started again instead of resuming"
    alone = cedem.run(MIXTURE, tmp_path / "alone", seed=3, overrides={
        "run.duration": 0.5, "run.checkpoint_interval": 0.1, "initial.count": 8, "domain.size": [6, 6],
        "contact.friction": 20.0, "cell_type.soft.stiffness": 100.0})
    assert table["checksum"][0] == alone["checksum"]


def test_a_bad_spec_is_a_value_error_and_writes_nothing(tmp_path):
    spec = write_spec(tmp_path, SPEC.replace('"contact.friction"', '"contact.fricton"'))
    with pytest.raises(ValueError, match=r"spec.toml:8: key `contact.fricton`: unknown key"):
        cedem.sweep(spec, tmp_path / "out")
    assert not (tmp_path / "out").exists()
