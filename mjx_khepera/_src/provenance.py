"""How a result was made: the versions of everything that computes it, the project's git commit, the model code's
fingerprint (which names the code that ran where a machine's git metadata is not that of its files) and the XLA
flags the programs were compiled under (XLA:GPU's autotuning picks kernels by timing them, which can change a
result's last bits: benchmarks/NOTES.md)."""

from __future__ import annotations

import ast
import functools
import hashlib
import importlib.metadata
import io
import os
import subprocess
import tokenize
from pathlib import Path

PACKAGES = ("mjx_khepera", "jax", "jaxlib", "mujoco", "mujoco-mjx", "numpy", "optax")
# The code that decides what an episode or an evolution computes: the world, the tasks, the networks, the episode,
# the optimisers. Its files' I/O and benchmarks aside.
MODEL = (*(f"mjx_khepera/_src/{unit}" for unit in ("config", "sim", "tasks", "control", "episode", "evolution")),
         "pde")  # fmt: skip
NOT_MODEL = ("mjx_khepera/_src/evolution/checkpoint.py", "pde/benchmarks.py", "pde/benchmark_run.py",
             "pde/benchmark_pymoo.py")  # fmt: skip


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
    root = Path(__file__).resolve().parents[2]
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
    return {"versions": versions(), "git_commit": git_commit(), "model_code": model_code(), "xla_flags": xla_flags()}


def xla_flags() -> str:
    """The XLA flags in force ($XLA_FLAGS, which XLA reads when a backend starts), "" for none."""
    return " ".join(os.environ.get("XLA_FLAGS", "").split())


@functools.cache
def model_code() -> str:
    """A short fingerprint of the model's code (MODEL), its comments, docstrings and whitespace aside, the same
    under every Python version: results stored under another fingerprint (a notebook's outputs, a checkpoint
    written on another machine) may differ from what the code computes now."""
    root = Path(__file__).resolve().parents[2]
    files = sorted(p for folder in MODEL for p in (root / folder).rglob("*.py"))
    digest = hashlib.sha256()
    for path in files:
        name = path.relative_to(root).as_posix()
        if name not in NOT_MODEL:
            digest.update(f"{name}\n{_code(path)}\n".encode())
    return digest.hexdigest()[:12]


def _code(path: Path) -> str:
    """A module's source without its comments and docstrings (those on lines of their own), its whitespace
    collapsed: what it does, not how it is written or explained. Source text, not `ast.dump`, whose output
    changes between Python versions (3.12 added fields), so that a GPU machine's Python and this one agree."""
    source = path.read_text(encoding="utf-8")
    lines = source.splitlines()
    for token in tokenize.generate_tokens(io.StringIO(source).readline):
        if token.type == tokenize.COMMENT:  # runs to the end of its line
            row, col = token.start
            lines[row - 1] = lines[row - 1][:col]
    for first, last in _docstring_lines(ast.parse(source), lines):
        lines[first:last] = [""] * (last - first)
    return " ".join(" ".join(lines).split())


def _docstring_lines(tree: ast.Module, lines: list[str]) -> list[tuple[int, int]]:
    """The [first, last) line ranges of the docstrings that have their lines to themselves."""
    ranges = []
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and _is_docstring(body[0]):
            doc, first, last = body[0], body[0].lineno - 1, body[0].end_lineno
            alone = (
                not lines[first][: doc.col_offset].strip()
                and len(lines[last - 1].rstrip().encode()) == doc.end_col_offset
            )
            ranges += [(first, last)] if alone else []
    return ranges


def _is_docstring(statement: ast.stmt) -> bool:
    return (
        isinstance(statement, ast.Expr)
        and isinstance(statement.value, ast.Constant)
        and isinstance(statement.value.value, str)
    )


def about() -> str:
    """One line naming what computes here: this package's version and model code, JAX's version and device."""
    import jax  # noqa: PLC0415 (a moment: only when asked)

    from mjx_khepera import __version__  # noqa: PLC0415

    device = jax.devices()[0].device_kind
    return f"mjx_khepera {__version__} (model code {model_code()}), jax {jax.__version__} on {device}"
