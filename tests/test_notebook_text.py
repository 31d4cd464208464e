"""The notebooks as committed, read without running them (tests/test_notebooks.py runs them, in the slow tier):

- their stored outputs were made by the model's code as it is now: each notebook prints `mjx_khepera.about()`
  first, with the fingerprint of the code that decides what an episode or an evolution computes
  (`provenance.model_code`), so outputs from older code, whose numbers may differ, fail here;
- every code cell ran, in order, without an error;
- every function, class or module their text names in `code` exists, and every file it names or links to is there.
"""

from __future__ import annotations

import ast
import dataclasses
import importlib
import json
import re
from pathlib import Path

import pytest

from mjx_khepera._src.provenance import model_code

ROOT = Path(__file__).parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
STAMP = re.compile(r"\(model code ([0-9a-f]{12})\)")
NAME = re.compile(r"`([A-Za-z_]\w*(?:\.[A-Za-z_]\w*)+)(?:\([^`]*\))?`")
FILE = re.compile(r"`((?:[\w.-]+/)+[\w.-]+\.\w+)`|\]\(([^)#\s]+)\)")
ROOTS = ("mjx_khepera", "pde")
NOT_NAMES = (".json", ".md", ".png", ".gif", ".csv", ".npz", ".yaml", ".txt", ".py", ".ipynb")


def cells(path: Path, kind: str) -> list[dict]:
    return [c for c in json.loads(path.read_text(encoding="utf-8"))["cells"] if c["cell_type"] == kind]


def text_of(cell: dict) -> str:
    return "".join(cell["source"])


def outputs_text(cell: dict) -> str:
    parts = [o.get("text", "") for o in cell.get("outputs", [])]
    parts += [o.get("data", {}).get("text/plain", "") for o in cell.get("outputs", [])]
    return "".join("".join(p) if isinstance(p, list) else p for p in parts)


def aliases(path: Path) -> dict[str, str]:
    """name -> dotted path, for every `import` of the notebook's code (the names its text may use)."""
    found = {}
    for cell in cells(path, "code"):
        source = "\n".join(line for line in text_of(cell).splitlines() if not line.lstrip().startswith(("%", "!")))
        for node in ast.walk(ast.parse(source)):
            if isinstance(node, ast.Import):
                found |= {(a.asname or a.name.split(".")[0]): (a.name if a.asname else a.name.split(".")[0])
                          for a in node.names}  # fmt: skip
            elif isinstance(node, ast.ImportFrom) and node.module:
                found |= {(a.asname or a.name): f"{node.module}.{a.name}" for a in node.names}
    return found


def resolves(dotted: str) -> bool:
    """Whether `a.b.c` is a module, or an attribute of one, that exists."""
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            value = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        for attribute in parts[cut:]:
            if dataclasses.is_dataclass(value) and attribute in {f.name for f in dataclasses.fields(value)}:
                return True  # a config field (a default factory's has no class attribute)
            if not hasattr(value, attribute):
                return False
            value = getattr(value, attribute)
        return True
    return False


def named(path: Path, text: str) -> list[str]:
    """The dotted names `text` gives in code font that must exist: through the notebook's imports, from mjx_khepera
    or pde, or (three parts or more) from one of mjx_khepera's subpackages. Config keys and file names aside."""
    known, wanted = aliases(path), []
    subpackages = {p.name for p in (ROOT / "mjx_khepera").iterdir() if (p / "__init__.py").is_file()}
    for name in NAME.findall(text):
        first, _, rest = name.partition(".")
        if name.endswith(NOT_NAMES):
            continue
        if first in known:
            wanted.append(f"{known[first]}.{rest}")
        elif first in ROOTS:
            wanted.append(name)
        elif first in subpackages and name.count(".") >= 2:
            wanted.append(f"mjx_khepera.{name}")
    return wanted


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_the_stored_outputs_come_from_the_code_as_it_is(path):
    code = cells(path, "code")
    stamps = STAMP.findall("".join(outputs_text(c) for c in code[:2]))
    assert stamps, f"{path.name}: its first cell must print mjx_khepera.about() (the model code it ran)"
    assert stamps[0] == model_code(), (
        f"{path.name}: its outputs come from other model code ({stamps[0]}, now {model_code()}); run it again: "
        f"jupyter execute --inplace notebooks/{path.name}"
    )
    counts = [c.get("execution_count") for c in code]
    assert counts == list(range(1, len(code) + 1)), f"{path.name}: not run top to bottom in one go: {counts}"
    errors = [o for c in code for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors, f"{path.name}: a cell's stored output is an error: {errors[0].get('ename')}"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_every_name_and_file_the_text_gives_exists(path):
    texts = [text_of(c) for c in cells(path, "markdown")]
    texts += ["\n".join(line for line in text_of(c).splitlines() if "#" in line) for c in cells(path, "code")]
    missing = [name for name in named(path, "\n".join(texts)) if not resolves(name)]
    assert not missing, f"{path.name}: its text names what does not exist: {missing}"
    files = [a or b for a, b in FILE.findall("\n".join(texts[: len(cells(path, "markdown"))]))]
    absent = [f for f in files if "://" not in f and not ((path.parent / f).exists() or (ROOT / f).exists())]
    assert not absent, f"{path.name}: its text names files that are not there: {absent}"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_a_notebook_imports_only_the_public_face(path):
    """The notebooks are the user's docs: what they import from the toolkit is `mjx_khepera`'s and `pde`'s top
    level (each name in its `__all__`), never the inside under `mjx_khepera._src`."""
    import mjx_khepera
    import pde

    public = {"mjx_khepera": set(mjx_khepera.__all__), "pde": set(pde.__all__)}
    inside = []
    for cell in cells(path, "code"):
        source = "\n".join(line for line in text_of(cell).splitlines() if not line.lstrip().startswith(("%", "!")))
        inside += ["_src"] if "_src" in source else []
        for node in ast.walk(ast.parse(source)):
            if isinstance(node, ast.Import):
                inside += [a.name for a in node.names if a.name.split(".")[0] in ROOTS and a.name not in ROOTS]
            elif isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] in ROOTS:
                names = [a.name for a in node.names]
                inside += [f"{node.module}.{n}" for n in names if n not in public.get(node.module, ())]
    assert not inside, f"{path.name} reaches past the public face: {sorted(set(inside))}"
