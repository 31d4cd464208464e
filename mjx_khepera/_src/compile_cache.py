"""JAX's persistent compilation cache, as every command and `run_experiment` use it: a second run of the same
shapes loads its programs instead of compiling them."""

from __future__ import annotations

import os
import sys


def enable_compilation_cache() -> str | None:
    """JAX's persistent compilation cache in a user cache folder ($MJX_KHEPERA_CACHE, else
    ~/.cache/mjx_khepera/jax): a second run of the same shapes loads its programs instead of compiling them. A
    folder that cannot be written is said in one note, and the run compiles without it (None)."""

    import jax  # noqa: PLC0415

    from mjx_khepera._src.files import unwritable_ancestor  # noqa: PLC0415

    folder = cache_folder()
    blocked = unwritable_ancestor(folder)
    if blocked is not None:
        print(f"note: the compilation cache {folder} cannot be written (in {blocked}); compiling without it "
              "(set MJX_KHEPERA_CACHE to a writable folder, or pass --no-cache)", file=sys.stderr)  # fmt: skip
        return None
    jax.config.update("jax_compilation_cache_dir", folder)
    # Every program, small ones too: a smoke run compiles 320, and at JAX's 1 s floor (or 0.5 s) only the 6 large
    # ones were kept, the other 314 costing 8 s again on every run (2 CPU cores; 14 s cached instead of 21 s,
    # benchmarks/NOTES.md). The cache holds 3 MB for the smoke run.
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    return folder


def cache_folder() -> str:
    """The commands' compilation cache: $MJX_KHEPERA_CACHE, else ~/.cache/mjx_khepera/jax."""
    return os.environ.get("MJX_KHEPERA_CACHE") or os.path.join(os.path.expanduser("~"), ".cache", "mjx_khepera", "jax")
