"""examples/tutorial.ipynb: stored without outputs, and every cell runs (nbclient, the
kernel of this interpreter) on a fresh output folder. Needs nbclient, nbformat, ipykernel,
matplotlib and pandas (pip install './python[test]'): skipped without them, which
CEDEM_REQUIRE_PYTHON=1 (CI) turns into a failure of tests/python.rs."""

import json
import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
NOTEBOOK = REPO / "examples" / "tutorial.ipynb"


def test_the_notebook_is_stored_without_outputs():
    nb = json.loads(NOTEBOOK.read_text(encoding="utf-8"))
    code = [c for c in nb["cells"] if c["cell_type"] == "code"]
    assert code
    for c in code:
        assert c["outputs"] == [] and c["execution_count"] is None, "".join(c["source"])[:80]


def test_the_notebook_runs(tmp_path, monkeypatch):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    pytest.importorskip("ipykernel")
    pytest.importorskip("matplotlib")
    pytest.importorskip("pandas")
    out = tmp_path / "tutorial"
    monkeypatch.setenv("CEDEM_TUTORIAL_OUT", str(out))
    # The kernel's own backend (inline: the figures become outputs), not CI's Agg.
    monkeypatch.delenv("MPLBACKEND", raising=False)
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(
        nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(NOTEBOOK.parent)}}
    )
    client.execute()
    # What the notebook says it makes.
    assert (out / "mixture" / "final.png").is_file()
    assert (out / "friction" / "sweep.csv").is_file()
    images = [
        o for c in nb.cells if c.cell_type == "code" for o in c.outputs if "image/png" in o.get("data", {})
    ]
    assert len(images) >= 5, f"{len(images)} pictures"
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs if o.get("output_type") == "error"]
    assert not errors
