"""How a result was made: the versions of everything that computes it and the project's git commit."""

from __future__ import annotations

import functools
import importlib.metadata
import subprocess
from pathlib import Path

PACKAGES = ("mjx_khepera", "jax", "jaxlib", "mujoco", "mujoco-mjx", "numpy", "optax")


def versions() -> dict:
    """package -> version ("unknown" where its metadata is missing, e.g. a wheel unpacked onto PYTHONPATH)."""

    def version(name: str) -> str:
        try:
            return importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            return "unknown"

    return {name: version(name) for name in PACKAGES}


@functools.cache
def git_commit() -> str | None:
    """The checkout's commit (with "+dirty" where files differ from it), or None outside a git checkout. Read once,
    at the first call: the code a process runs is what it imported, whatever is committed later."""
    root = Path(__file__).resolve().parent.parent
    try:
        commit = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True)
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True)  # fmt: skip
    except OSError:
        return None
    if commit.returncode != 0:
        return None
    return commit.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")


def provenance() -> dict:
    return {"versions": versions(), "git_commit": git_commit()}
