"""notebooks/calibrate-and-predict.ipynb runs from top to bottom (at 128 particles)."""

from pathlib import Path

import nbclient
import nbformat

REPO = Path(__file__).resolve().parents[2]
NOTEBOOK = REPO / "notebooks" / "calibrate-and-predict.ipynb"


def test_the_calibration_notebook_calibrates_and_predicts(tmp_path, monkeypatch):
    monkeypatch.setenv("MASWEEP_NOTEBOOK_PARTICLES", "128")
    monkeypatch.setenv("MASWEEP_NOTEBOOK_OUT", str(tmp_path))
    monkeypatch.setenv("MASWEEP_NOTEBOOK_SCHEDULER", "synchronous")
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(
        notebook,
        kernel_name="python3",
        timeout=300,
        resources={"metadata": {"path": str(NOTEBOOK.parent)}},
    )
    client.execute()
    outputs = [out for cell in notebook.cells if cell.cell_type == "code" for out in cell.outputs]
    images = [out for out in outputs if "image/png" in out.get("data", {})]
    assert len(images) == 2  # the calibration and the prediction
    assert (tmp_path / "cu-notebook" / "calibration" / "calibrated.toml").exists()
    text = "".join(out.get("text", "") for out in outputs)
    assert "final d50 at 875 cycles a minute: calibrated" in text
