"""The layout the README's Layout section gives is the code's: its layers in their order, each module importing
only its own layer and those below (a deferred import inside a function counts too), and no import cycle."""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).parents[1]
# Bottom up, as the README's table lists them. A module belongs to the longest unit that names it.
LAYERS = (
    ("pde",),
    ("mjx_khepera._src.config", "mjx_khepera._src.files", "mjx_khepera._src.quiet", "mjx_khepera._src.registry",
     "mjx_khepera._src.provenance", "mjx_khepera._src.compile_cache", "mjx_khepera._src.kernel_choice"),
    ("mjx_khepera._src.sim",),
    ("mjx_khepera._src.tasks",),
    ("mjx_khepera._src.control",),
    ("mjx_khepera._src.episode", "mjx_khepera._src.environment"),
    ("mjx_khepera._src.evolution", "mjx_khepera._src.cpu"),
    ("mjx_khepera._src.reporting",),
    ("mjx_khepera._src.experiment",),
    ("mjx_khepera._src.bench", "mjx_khepera._src.campaign"),
    ("mjx_khepera._src.cli",),
    ("mjx_khepera", "analysis"),  # the package's face (its __init__: the public API) and the studies
)  # fmt: skip


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def layer(name: str) -> int:
    if name == "mjx_khepera.__version__":  # the package's version, readable from anywhere
        return 0
    found = [(len(unit), i) for i, units in enumerate(LAYERS) for unit in units if name == unit or
             name.startswith(unit + ".")]  # fmt: skip
    return max(found)[1]


def entry_point(path: Path) -> bool:
    """`python -m` entry points, which only call a command's main: `mjx_khepera/__main__.py` and
    `mjx_khepera/run.py`."""
    return path.name == "__main__.py" or path == ROOT / "mjx_khepera" / "run.py"


def imports(path: Path) -> list[str]:
    """Every module of ours `path` imports, at its top or in a function (type-checking imports aside)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    typing_only = {
        id(inner)
        for node in ast.walk(tree)
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)
        for inner in ast.walk(node)
    }
    found = []
    for node in ast.walk(tree):
        if id(node) in typing_only:
            continue
        if isinstance(node, ast.Import):
            found += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [a.name for a in node.names]
            found += (
                [f"{node.module}.{n}" for n in names]
                if node.module in ("mjx_khepera", "mjx_khepera._src")
                else [node.module]
            )
    return [name for name in found if name.split(".")[0] in ("mjx_khepera", "pde")]


def library() -> list[Path]:
    paths = [*(ROOT / "mjx_khepera").rglob("*.py"), *(ROOT / "pde").rglob("*.py")]
    return sorted(p for p in paths if not entry_point(p))


def test_every_import_goes_to_its_own_layer_or_below():
    upward = [
        f"{module_name(path)} imports {name}"
        for path in library()
        for name in imports(path)
        if layer(name) > layer(module_name(path))
    ]
    assert not upward, "\n".join(upward)


def test_no_import_cycle():
    modules = {module_name(p): p for p in library()}

    def target(name: str) -> str | None:
        while name and name not in modules:
            name = name.rpartition(".")[0]
        return name or None

    graph = {m: {t for n in imports(p) if (t := target(n)) and t != m and not m.startswith(t + ".")}
             for m, p in modules.items()}  # fmt: skip
    done, path = set(), []

    def visit(module: str) -> None:
        if module in path:
            raise AssertionError("import cycle: " + " -> ".join(path[path.index(module) :] + [module]))
        if module in done:
            return
        path.append(module)
        for other in sorted(graph[module]):
            visit(other)
        path.pop()
        done.add(module)

    for module in sorted(graph):
        visit(module)


def as_path(unit: str) -> str:
    """`mjx_khepera._src.sim` -> `mjx_khepera/_src/sim/`, `mjx_khepera._src.files` -> `mjx_khepera/_src/files.py`, the
    package's face `mjx_khepera` -> `mjx_khepera/__init__.py`."""
    path = unit.replace(".", "/")
    if unit == "mjx_khepera":
        return "mjx_khepera/__init__.py"
    return path + "/" if (ROOT / path).is_dir() else path + ".py"


def test_the_readmes_layout_lists_the_layers_in_order():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## Layout", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in section.splitlines() if line.startswith("| `")]
    listed = [tuple(re.findall(r"`([\w/.]+)`", row.split(" | ")[0])) for row in rows]
    assert listed[: len(LAYERS)] == [tuple(as_path(unit) for unit in units) for units in LAYERS]
