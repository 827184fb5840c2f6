"""examples/tutorial.ipynb runs top to bottom (shortened) in a fresh Jupyter kernel."""

import importlib
import os
import pathlib

import pytest


def _require(module_name: str):
    """importorskip, except under CI=true, where a missing extra is an error
    (as tests/browser.py's require_browser does for the browser)."""
    try:
        return importlib.import_module(module_name)
    except ImportError:
        message = f"optional package {module_name!r} is not installed"
        if os.environ.get("CI") == "true":
            pytest.fail(message + " (CI=true: a missing optional part is an error)", pytrace=False)
        pytest.skip(message, allow_module_level=True)


nbformat = _require("nbformat")
nbclient = _require("nbclient")

NOTEBOOK = pathlib.Path(__file__).resolve().parents[1] / "examples" / "tutorial.ipynb"
# Long enough for the first approach to reach Stage II and contact (t ~ 1.2 s).
DURATION_S = 2.0


def _outputs_text(cell) -> str:
    parts = []
    for output in cell.get("outputs", []):
        parts.append(output.get("text", ""))
        parts.extend(str(value) for value in output.get("data", {}).values())
    return "\n".join(parts)


@pytest.mark.slow
def test_tutorial_notebook_runs(tmp_path):
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    # The cell tagged "parameters" (papermill's convention) sets the duration.
    parameters = [cell for cell in notebook.cells if "parameters" in cell.metadata.get("tags", [])]
    assert len(parameters) == 1
    parameters[0].source += f"\nduration_s = {DURATION_S!r}\n"
    client = nbclient.NotebookClient(
        notebook, timeout=300, kernel_name="python3", resources={"metadata": {"path": tmp_path}}
    )
    client.execute()
    text = "\n".join(_outputs_text(cell) for cell in notebook.cells if cell.cell_type == "code")
    assert "refused:" in text  # the validation example
    assert "peak_interaction_force_N" in text
    assert "image/png" in str([cell.get("outputs") for cell in notebook.cells])  # the plot
    assert "<iframe srcdoc=" in text  # Meshcat in the page
    assert "stage_fsm" in text  # the diagram's systems are listed


def test_notebook_is_stored_without_outputs():
    """Outputs (a 2 MB replay) are not committed: the notebook is source."""
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    for cell in notebook.cells:
        if cell.cell_type == "code":
            assert not cell.outputs and cell.execution_count is None
