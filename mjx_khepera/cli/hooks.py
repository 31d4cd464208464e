"""The process-wide hooks every command installs before it imports MJX (`install`), never done on `import`:

- MJX prints "Failed to import warp" to stdout whenever its optional Warp backend is not installed, which breaks
  the JSON that commands print. The import of `mujoco.mjx.warp` runs with stdout captured; any other line it prints
  is passed on to stderr, so nothing but that notice is hidden.
- MuJoCo's warnings go to stderr, not to a MUJOCO_LOG.TXT in the working directory.
- Under a locale that cannot spell every character the reports use (LANG=C: ASCII), stdout and stderr write what
  they cannot spell as escapes (\u2014) instead of failing: files are always UTF-8 (`mjx_khepera.files`), the
  terminal gets what its locale allows.
"""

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


def mujoco_warning(message: str) -> None:
    print(f"MuJoCo warning: {message}", file=sys.stderr)


def spell_anything() -> None:
    """stdout and stderr escape what their encoding cannot spell (an ASCII locale), where they are text files."""
    for stream in (sys.stdout, sys.stderr):
        encoding = (getattr(stream, "encoding", None) or "").lower().replace("-", "").replace("_", "")
        if encoding not in ("utf8", "utf16", "utf32") and hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="backslashreplace")


def install() -> None:
    """The hooks, once per process (a second call changes nothing). Importing `mujoco` itself prints nothing."""
    spell_anything()
    if not any(isinstance(finder, _Quiet) for finder in sys.meta_path):
        sys.meta_path.insert(0, _Quiet())
    import mujoco  # noqa: PLC0415 (the C library alone: a few milliseconds, no JAX)

    mujoco.set_mju_user_warning(mujoco_warning)
