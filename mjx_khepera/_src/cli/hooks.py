"""The process-wide hooks every command installs before it imports MJX (`install`), never done on `import`:

- MJX's notice that its optional Warp backend is absent stays off stdout (`mjx_khepera._src.quiet`, which `import
  mjx_khepera` installs too);
- MuJoCo's warnings go to stderr, not to a MUJOCO_LOG.TXT in the working directory.
- Under a locale that cannot spell every character the reports use (LANG=C: ASCII), stdout and stderr write what
  they cannot spell as escapes (\u2014) instead of failing: files are always UTF-8 (`mjx_khepera._src.files`), the
  terminal gets what its locale allows.
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable

from mjx_khepera._src import quiet
from mjx_khepera._src.config.checks import COMMAND_WORDS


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
    quiet.install()
    import mujoco  # noqa: PLC0415 (the C library alone: a few milliseconds, no JAX)

    mujoco.set_mju_user_warning(mujoco_warning)


def command(main: Callable[..., int]) -> Callable[..., int]:
    """A command's `main`: while it runs, a ConfigError reads in the command line's words (--set, --overwrite),
    not in the Python API's (overrides, overwrite=True), which it reads in everywhere else."""

    @functools.wraps(main)
    def in_command_words(argv: list[str] | None = None) -> int:
        token = COMMAND_WORDS.set(True)
        try:
            return main(argv)
        finally:
            COMMAND_WORDS.reset(token)

    return in_command_words


def say_device() -> None:
    """One line on stderr, before the command computes: the JAX version, its backend and the devices it found
    (a GPU only where JAX's CUDA build is installed)."""
    import jax  # noqa: PLC0415

    devices = jax.devices()
    count = f"{len(devices)} device{'s' if len(devices) > 1 else ''}"
    print(f"jax {jax.__version__} on {devices[0].device_kind} ({jax.default_backend()} backend, {count})",
          file=sys.stderr, flush=True)  # fmt: skip
