"""The teaching notebooks (docs/notebooks/*.py, jupytext percent format) run top to bottom.

Each is converted with jupytext and executed by nbclient, from an empty
namespace (one kernel per test process, reset before each notebook), in
quick mode (RASTERIZER_NOTEBOOK_QUICK=1: small images, few sweep points, the
NumPy path) and with matplotlib's Agg backend (MPLBACKEND=Agg; the notebooks'
`%matplotlib inline` renders with Agg too). A cell that raises fails the test
(nbclient's CellExecutionError, with the cell and its traceback). Each
notebook must also name the seed it follows by file name and show at least
one figure.

Set RASTERIZER_NOTEBOOK_OUT=DIR to keep the executed .ipynb files there (to
look at their figures).

Needs the `notebooks-run` extra (nbclient, ipykernel, jupytext, matplotlib,
ipywidgets); skipped without it, except under CI (CI=true), which installs it (.ci/run) and fails without it.
"""

from __future__ import annotations

import os
import re
import time
from pathlib import Path

import pytest

NOTEBOOKS = Path(__file__).resolve().parents[1] / "docs" / "notebooks"
SEED_NAME = re.compile(r"\b\d{3}_[0-9a-f]{16}\.txt\b")
#: A notebook that takes longer than this in quick mode is a bug in its quick mode.
TIMEOUT_S = 300

paths = sorted(NOTEBOOKS.glob("*.py"))


def test_the_notebooks_are_there():
    if not NOTEBOOKS.parent.is_dir():
        pytest.skip("not a checkout: docs/ is not here (an sdist)")
    names = {p.stem for p in paths}
    assert len(names) >= 7, f"expected the seven topic notebooks in {NOTEBOOKS}, found {sorted(names)}"


@pytest.fixture(scope="module")
def kernel():
    """One kernel per test process, shared by the notebooks it runs: each notebook starts with
    its namespace reset (`%reset -f`), so a name it does not define or import itself is an
    error, as in a fresh kernel; only the imported modules stay loaded, which saves each
    notebook the kernel start and the imports (NumPy, matplotlib, Numba, the package)."""
    import importlib

    for name in ("jupytext", "nbclient", "ipykernel", "matplotlib", "ipywidgets"):
        if os.environ.get("CI"):
            importlib.import_module(name)  # CI installs the extra: a missing package is a failure there
        else:
            pytest.importorskip(name)
    from jupyter_client.manager import start_new_kernel

    # The kernel inherits this process's environment: quick mode, a non-GUI matplotlib
    # (the notebooks' `%matplotlib inline` renders with Agg).
    env = {**os.environ, "RASTERIZER_NOTEBOOK_QUICK": "1", "MPLBACKEND": "Agg"}
    km, kc = start_new_kernel(kernel_name="python3", env=env, cwd=str(NOTEBOOKS))
    try:
        yield km, kc
    finally:
        kc.stop_channels()
        km.shutdown_kernel(now=True)


def _fresh_namespace_cell():
    import nbformat

    return nbformat.v4.new_code_cell("%reset -f\nimport matplotlib.pyplot as _plt\n_plt.close('all')\ndel _plt")


@pytest.mark.parametrize("path", paths, ids=[p.stem for p in paths])
def test_notebook_runs_top_to_bottom(path, kernel):
    import jupytext
    import nbclient

    notebook = jupytext.read(path)
    first = notebook.cells[0]
    assert first.cell_type == "markdown" and first.source.startswith("# "), "the notebook opens with its title"
    text = "\n".join(c.source for c in notebook.cells if c.cell_type == "markdown")
    assert SEED_NAME.search(text), "the narrative names the seed it follows by file name"
    assert "/work/shared" not in "\n".join(c.source for c in notebook.cells), "notebooks never read the seeds"

    km, kc = kernel
    notebook.cells.insert(0, _fresh_namespace_cell())
    client = nbclient.NotebookClient(notebook, km=km, kc=kc, timeout=TIMEOUT_S,
                                     resources={"metadata": {"path": str(NOTEBOOKS)}})
    started = time.perf_counter()
    client.execute()  # raises CellExecutionError if a cell raises
    elapsed = time.perf_counter() - started
    notebook.cells.pop(0)

    out_dir = os.environ.get("RASTERIZER_NOTEBOOK_OUT")
    if out_dir:
        import nbformat

        Path(out_dir).mkdir(parents=True, exist_ok=True)
        notebook.metadata["execution_seconds"] = round(elapsed, 2)
        nbformat.write(notebook, Path(out_dir) / f"{path.stem}.ipynb")

    outputs = [o for c in notebook.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    figures = [o for o in outputs if "image/png" in o.get("data", {})]
    assert figures, "the notebook showed no figure"


def test_a_raising_cell_fails_the_run(kernel):
    """The check above can fail: a notebook whose cell raises is a CellExecutionError."""
    import nbclient
    import nbformat

    km, kc = kernel
    notebook = nbformat.v4.new_notebook(cells=[_fresh_namespace_cell(), nbformat.v4.new_code_cell("x = 1"),
                                               nbformat.v4.new_code_cell("raise ValueError('a broken cell')")])
    client = nbclient.NotebookClient(notebook, km=km, kc=kc, timeout=60)
    with pytest.raises(nbclient.exceptions.CellExecutionError, match="a broken cell"):
        client.execute()


def test_each_notebook_starts_from_an_empty_namespace(kernel):
    """A name defined by an earlier notebook in the shared kernel is gone for the next one."""
    import nbclient
    import nbformat

    km, kc = kernel
    first = nbformat.v4.new_notebook(cells=[_fresh_namespace_cell(), nbformat.v4.new_code_cell("leftover = 1")])
    nbclient.NotebookClient(first, km=km, kc=kc, timeout=60).execute()
    second = nbformat.v4.new_notebook(cells=[_fresh_namespace_cell(), nbformat.v4.new_code_cell("leftover")])
    with pytest.raises(nbclient.exceptions.CellExecutionError, match="NameError"):
        nbclient.NotebookClient(second, km=km, kc=kc, timeout=60).execute()
