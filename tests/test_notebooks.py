"""Every notebook in notebooks/ runs top to bottom in a fresh python3 kernel without a cell error.

Each runs as a copy in a temporary folder (its working directory), so the committed notebook and its outputs are
never rewritten and files a notebook writes land there; notebooks find the project's files through the package,
not by relative path. New notebooks are picked up by the glob.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

from tests.conftest import USER_XLA_FLAGS_VAR

NOTEBOOKS = sorted((Path(__file__).resolve().parent.parent / "notebooks").glob("*.ipynb"))
CELL_TIMEOUT_S = 600


@pytest.mark.slow
@pytest.mark.parametrize("notebook", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_runs_without_errors(notebook: Path, tmp_path: Path, monkeypatch) -> None:
    # The kernel as a user starts it: XLA's default optimisation (a notebook's minutes are run time, not compiles).
    monkeypatch.setenv("XLA_FLAGS", os.environ[USER_XLA_FLAGS_VAR])
    copy = Path(shutil.copy(notebook, tmp_path / notebook.name))
    nb = nbformat.read(copy, as_version=4)
    client = NotebookClient(
        nb, kernel_name="python3", timeout=CELL_TIMEOUT_S, resources={"metadata": {"path": str(tmp_path)}}
    )
    try:
        client.execute()  # raises CellExecutionError, naming the cell, on the first error
    finally:
        nbformat.write(nb, copy)  # the executed copy, for a look after a failure
    errors = [o for cell in nb.cells if cell.cell_type == "code" for o in cell.outputs if o.output_type == "error"]
    assert not errors, errors
