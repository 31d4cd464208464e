"""MJX prints "Failed to import warp" to stdout whenever its optional Warp backend is not installed: twice in every
process, a notebook's output and a command's JSON included. `install()` (done on `import mjx_khepera`, before MJX
is imported) runs the import of `mujoco.mjx.warp` with stdout captured; any other line it prints goes on to stderr,
so nothing but that notice is hidden. Standard library only: importing the package stays fast."""

from __future__ import annotations

import contextlib
import importlib.abc
import importlib.util
import io
import sys

NOTICES = ("Failed to import warp", "Failed to import mujoco_warp")
MODULE = "mujoco.mjx.warp"


class _Quiet(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name != MODULE:
            return None
        sys.meta_path.remove(self)  # find the real spec, then wrap its loader
        try:
            spec = importlib.util.find_spec(name)
        finally:
            sys.meta_path.insert(0, self)
        if spec is None or spec.loader is None:
            return spec
        run = spec.loader.exec_module

        def exec_module(module):
            with contextlib.redirect_stdout(io.StringIO()) as captured:
                run(module)
            kept = [line for line in captured.getvalue().splitlines() if not line.startswith(NOTICES)]
            if kept:
                print("\n".join(kept), file=sys.stderr)

        spec.loader.exec_module = exec_module
        return spec


def install() -> None:
    """The finder, once per process (a second call changes nothing)."""
    if not any(isinstance(finder, _Quiet) for finder in sys.meta_path):
        sys.meta_path.insert(0, _Quiet())
