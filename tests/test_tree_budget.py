"""The tracked tree stays small enough to travel: a GPU machine takes the tree and the MuJoCo wheels (about 12 MiB)
in one copy of at most 64 MiB, so the tree keeps within 30 MiB, and plots only where a reader looks."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TREE_BUDGET_MIB = 30.0
# The folders whose plots a reader meets (results/README.md); every other run folder keeps its data, and
# `mjx-khepera replay FOLDER` draws its plots.
PLOTTED = ("results/phototaxis/", "results/rf_localization/", "results/paper/", "results/heldout/")


def tracked() -> list[str]:
    if not (ROOT / ".git").exists():
        pytest.skip("not a git checkout: no tracked tree to measure")
    out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    return [name for name in out.decode().split("\0") if name and (ROOT / name).is_file()]


def test_tracked_tree_within_budget():
    sizes = {name: (ROOT / name).stat().st_size for name in tracked()}
    total = sum(sizes.values()) / 2**20
    largest = sorted(sizes, key=sizes.get, reverse=True)[:5]
    assert total <= TREE_BUDGET_MIB, f"tracked tree {total:.1f} MiB > {TREE_BUDGET_MIB} MiB; largest: {largest}"


def test_plots_only_in_the_headline_folders():
    strays = [n for n in tracked() if n.startswith("results/") and n.endswith((".png", ".gif"))]
    strays = [n for n in strays if not n.startswith(PLOTTED)]
    assert not strays, f"plots outside {PLOTTED} (replay draws them): {strays[:5]}"
