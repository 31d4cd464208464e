"""The API reference builds from the docstrings (pdoc, in the dev extra): every public name of mjx_khepera and pde
has its entry, and pdoc finds nothing it cannot read but the forward references of NamedTuples' generated
constructors. Built as a check, not hosted: `python3 -m pdoc mjx_khepera pde` serves it locally."""

from __future__ import annotations

import inspect
import re
import subprocess
import sys
from pathlib import Path

import pytest

import mjx_khepera
import pde

ROOT = Path(__file__).parents[1]
# The package pages, the modules the face exports as modules (`mjx_khepera.plots`, ...), and two more read there.
MODULES = ("mjx_khepera", "mjx_khepera._src.config", "mjx_khepera._src.control.braitenberg",
           "mjx_khepera._src.reporting.plots", "mjx_khepera._src.reporting.report",
           "mjx_khepera._src.reporting.published", "mjx_khepera._src.experiment.retest", "mjx_khepera._src.sim.sensors",
           "mjx_khepera._src.episode.trace", "pde", "pde.algorithm")  # fmt: skip


@pytest.mark.slow
def test_the_api_reference_builds_with_every_public_name(tmp_path):
    pytest.importorskip("pdoc")
    done = subprocess.run([sys.executable, "-m", "pdoc", "-o", str(tmp_path), *MODULES], capture_output=True,
                          text=True, cwd=ROOT, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    unread = [line for line in done.stderr.splitlines() if "Warn" in line and "__init__" not in line]
    assert not unread, unread
    for package in (mjx_khepera, pde):
        page = (tmp_path / f"{package.__name__}.html").read_text(encoding="utf-8")
        entries = set(re.findall(r'id="([A-Za-z_][\w.]*)"', page))
        names = [name for name in package.__all__ if not name.startswith("__")]
        modules = [getattr(package, n).__name__ for n in names if inspect.ismodule(getattr(package, n))]
        missing = [n for n in names if n not in entries and not inspect.ismodule(getattr(package, n))]
        assert not missing, f"{package.__name__}: no entry for {missing}"
        assert set(modules) <= set(MODULES), f"{package.__name__}: exported modules without a page: {modules}"
    for module in MODULES[1:]:
        assert (tmp_path / (module.replace(".", "/") + ".html")).is_file(), module
