"""The example notebook runs from top to bottom (so it cannot rot).

Skipped where nbclient, ipykernel or matplotlib are missing, unless
GRANCONV_REQUIRE_NOTEBOOK is set (as .ci/run sets it)."""

import os
from pathlib import Path

import pytest

NOTEBOOK = Path(__file__).resolve().parents[2] / "examples" / "quickstart.ipynb"


def _need(module):
    if os.environ.get("GRANCONV_REQUIRE_NOTEBOOK"):
        return __import__(module)
    return pytest.importorskip(module)


def test_the_example_notebook_runs_and_its_cells_are_stripped(tmp_path):
    nbformat = _need("nbformat")
    nbclient = _need("nbclient")
    _need("ipykernel")
    _need("matplotlib")
    nb = nbformat.read(NOTEBOOK, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, "strip the outputs before committing"
    client = nbclient.NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    assert any("image/png" in o.get("data", {}) for o in outputs), "the figures are drawn"
