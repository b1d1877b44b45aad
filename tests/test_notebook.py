"""docs/notebooks/tour.ipynb runs headless (nbclient, an IPython kernel on this very
interpreter) and shows what a notebook user expects: the run's summary as an HTML
table, a one-line repr, a picture, a comparison table."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOK = ROOT / "docs" / "notebooks" / "tour.ipynb"

pytestmark = pytest.mark.slow


def _outputs(cell) -> dict[str, str]:
    """Every mime type a cell produced (streams as text/plain), joined."""
    found: dict[str, str] = {}
    for out in cell.outputs:
        if out.output_type == "stream":
            found["text/plain"] = found.get("text/plain", "") + out.text
        for mime, value in out.get("data", {}).items():
            found[mime] = found.get(mime, "") + (value if isinstance(value, str) else "")
    return found


@pytest.fixture(scope="module")
def executed():
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    pytest.importorskip("ipykernel")
    from jupyter_client.manager import KernelManager

    nb = nbformat.read(NOTEBOOK, as_version=4)
    nb.cells.insert(0, nbformat.v4.new_code_cell("import sys\nprint(sys.executable)"))
    # The kernel runs this interpreter (not whatever `python` is first on PATH).
    km = KernelManager(kernel_name="python3")
    km.kernel_spec.argv[0] = sys.executable
    client = nbclient.NotebookClient(
        nb, km=km, timeout=600, resources={"metadata": {"path": str(NOTEBOOK.parent)}}
    )
    client.execute()
    return nb


def cell_of(nb, start: str):
    return next(c for c in nb.cells if c.cell_type == "code" and c.source.startswith(start))


def test_the_kernel_is_this_interpreter(executed):
    assert _outputs(executed.cells[0])["text/plain"].strip() == sys.executable


def test_a_run_shows_its_summary_table_and_a_short_repr(executed):
    out = _outputs(cell_of(executed, "result = roombactl.run("))
    html = out["text/html"]
    assert '<table class="roombactl-summary">' in html
    for state in ("MoveForward", "MoveInSpiral", "GoBack", "Rotate"):
        assert f"<td>{state}</td>" in html
    text = out["text/plain"]
    assert text.startswith("<RunResult roomba-lab-fsm (fsm), world lab, seed 1, 600 s")
    assert len(text) < 200 and "\n" not in text.strip()


def test_plot_shows_a_picture_and_compare_a_table(executed):
    picture = _outputs(cell_of(executed, "roombactl.plot("))
    assert picture.get("image/png"), "the figure did not display as a PNG"
    table = _outputs(cell_of(executed, "comparison = roombactl.compare("))
    assert "roomba-lab-fsm" in table["text/html"] and "roomba-lab-bt" in table["text/html"]
    assert table["text/plain"].startswith("<Comparison of roomba-lab-fsm, roomba-lab-bt")


def test_no_cell_failed_and_the_controller_drove_the_robot(executed):
    assert not [o for c in executed.cells for o in c.get("outputs", []) if o.output_type == "error"]
    drive = _outputs(cell_of(executed, "class MyRobot:"))["text/plain"]
    assert drive.splitlines() == ["MoveForward (0.3, 0.0)", "GoBack (-0.1, 0.0)"]
