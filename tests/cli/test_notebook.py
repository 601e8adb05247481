"""notebooks/explore-campaign.ipynb runs from top to bottom on the smoke campaign."""

import sys
from pathlib import Path

import nbclient
import nbformat

from sweep import execute
from sweep.campaign import load_campaign

REPO = Path(__file__).resolve().parents[2]
NOTEBOOK = REPO / "notebooks" / "explore-campaign.ipynb"


def test_the_notebook_runs_on_the_smoke_campaign(tmp_path, monkeypatch):
    report = execute.run_campaign(
        load_campaign(REPO / "campaigns" / "smoke.toml"), tmp_path, scheduler="synchronous"
    )
    monkeypatch.setenv("MASWEEP_CAMPAIGN", str(report.campaign_file))  # the kernel inherits it
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    notebook.cells.insert(0, nbformat.v4.new_code_cell("import sys; print(sys.prefix)"))
    client = nbclient.NotebookClient(
        notebook,
        kernel_name="python3",
        timeout=120,
        resources={"metadata": {"path": str(NOTEBOOK.parent)}},
    )
    client.execute()
    kernel_prefix = notebook.cells[0].outputs[0]["text"].strip()
    assert kernel_prefix == sys.prefix  # the kernel is this virtual environment's python
    images = [
        output
        for cell in notebook.cells
        if cell.cell_type == "code"
        for output in cell.outputs
        if "image/png" in output.get("data", {})
    ]
    assert len(images) >= 4  # one scene, two sweeps and the final-size map
    texts = [
        output.get("text", "")
        for cell in notebook.cells
        if cell.cell_type == "code"
        for output in cell.outputs
    ]
    assert "impact_velocity (along impact_velocity): 2 m/s, 3.9 m/s" in "".join(texts)
    assert not any("np.str_" in text or "array(" in text for text in texts)  # clean labels
