"""The notebooks run headless from a clean checkout (outputs are stripped in the repository)."""

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs(path, monkeypatch, request, tmp_path):
    monkeypatch.delenv("MPLBACKEND", raising=False)  # the kernel must draw inline figures
    if path.stem == "sensitivity":  # the quick study, resumed from a copy of the README command's cache
        import shutil
        copy = tmp_path / "quick_study"
        shutil.copytree(request.getfixturevalue("quick_study_dir")[0], copy)
        monkeypatch.setenv("TMFLUTTER_STUDY_DIR", str(copy))
    nb = nbformat.read(path, as_version=4)
    assert all(not cell.get("outputs") for cell in nb.cells if cell.cell_type == "code"), "outputs not stripped"
    NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(path.parent)}}).execute()
    images = [o for cell in nb.cells if cell.cell_type == "code" for o in cell.get("outputs", [])
              if "image/png" in o.get("data", {})]
    plotting = [cell for cell in nb.cells if cell.cell_type == "code" and "plt.show()" in cell.source]
    assert len(images) >= len(plotting) > 0, "a plotting cell produced no figure"
