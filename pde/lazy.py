"""Public names that load on first use, for the packages whose modules import JAX (`pde`, `mjx_khepera`,
`mjx_khepera._src.cpu`): importing the package, and so every command's --help, stays fast (JAX takes seconds to import).
Each package also imports the same names under `typing.TYPE_CHECKING`, so editors and type checkers see them as plain
imports."""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable
from typing import Any


def attach(
    package: str, exports: dict[str, str], modules: dict[str, str] | None = None
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The module-level `__getattr__` and `__dir__` for `package`. `exports` maps a public name to
    "module" (the same name there) or "module:attribute"; `modules` maps a public name to a module, which that
    name is."""
    modules = modules or {}

    def getattr_(name: str) -> Any:
        if name in modules:
            value = importlib.import_module(modules[name])
        elif name in exports:
            module, _, attribute = exports[name].partition(":")
            value = getattr(importlib.import_module(module), attribute or name)
        else:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        setattr(sys.modules[package], name, value)  # the next lookup is a plain attribute
        return value

    def dir_() -> list[str]:
        return sorted({*exports, *modules})

    return getattr_, dir_
