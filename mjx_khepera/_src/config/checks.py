"""Validation helpers shared by every config section: each raises `ConfigError` naming the offending key."""

from __future__ import annotations

import contextvars
import difflib
import math
import re
from collections.abc import Iterable
from typing import Any

# Whether a command is running (`cli.hooks.command`): a ConfigError is written in the command line's words and,
# outside a command, read in the Python API's.
COMMAND_WORDS = contextvars.ContextVar("mjx_khepera_command_words", default=False)
PYTHON_WORDS = (  # (command-line words, what a Python caller passed instead), in order
    (r"leave --config out", "pass no path"),
    (r"--config and --set", "path and overrides"),
    (r"--config ", ""),
    (r"--set ", "the override "),
    (r"--devices / config\.devices", "config.devices"),
    (r"--resume and --overwrite", "resume=True and overwrite=True"),
    (r"--resume\b", "resume=True"),
    (r"--overwrite\b", "overwrite=True"),
    (r"another --out\b", "another folder"),
    (r"(^|\()--out ", r"\1"),
)


class ConfigError(ValueError):
    """A configuration value is wrong; the message names the key. Messages are written as a command says them
    (--set, --overwrite); outside a command they read as the Python API says them (overrides, overwrite=True)."""

    def __str__(self) -> str:
        text = super().__str__()
        return text if COMMAND_WORDS.get() else python_words(text)


def python_words(text: str) -> str:
    for pattern, words in PYTHON_WORDS:
        text = re.sub(pattern, words, text)
    return text


def closest(name: Any, known: Iterable[Any]) -> str | None:
    """The known name closest to a mistyped one, if any is close."""
    close = difflib.get_close_matches(str(name), [str(k) for k in known], n=1, cutoff=0.75)
    return close[0] if close else None


def did_you_mean(name: Any, known: Iterable[Any]) -> str:
    """The words " (did you mean 'x'?)" for the known name closest to a mistyped one, else nothing."""
    close = closest(name, known)
    return f" (did you mean {close!r}?)" if close else ""


# The largest float32: every setting reaches the device as float32, where a larger number is inf.
FLOAT32_MAX = 3.4028234663852886e38


def finite(value: Any) -> bool:
    """A number (not a bool) that is finite in float32."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and abs(value) <= FLOAT32_MAX


def _refuse(value: Any, path: str, words: str) -> ConfigError:
    """The error for a value that fails a check: beyond float32 said as such (1e300 is >= 0, but inf on the device)."""
    if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value):
        if abs(value) > FLOAT32_MAX:
            return ConfigError(f"{path}: at most {FLOAT32_MAX:.3g} in magnitude (float32, as the device holds it), "
                               f"got {value!r}")  # fmt: skip
    return ConfigError(f"{path}: {words}, got {value!r}")


def number(value: Any, path: str) -> None:
    if not finite(value):
        raise _refuse(value, path, "must be a finite number")


def positive(value: float, path: str) -> None:
    if not (finite(value) and value > 0):
        raise _refuse(value, path, "must be a positive number")


def non_negative(value: float, path: str) -> None:
    if not (finite(value) and value >= 0):
        raise _refuse(value, path, "must be >= 0")


def in_range(value: float, low: float, high: float, path: str) -> None:
    if not (finite(value) and low <= value <= high):
        raise _refuse(value, path, f"must be in [{low}, {high}]")


def one_of(value: str, options: tuple[str, ...], path: str) -> None:
    if value not in options:
        raise ConfigError(f"{path}: {value!r} is not one of {list(options)}")


def table_rows(rows: tuple[tuple[float, float, float], ...], path: str) -> None:
    """A Webots lookup table: at least two rows (input, output, noise), inputs increasing, noise >= 0."""
    if len(rows) < 2 or any(len(r) != 3 or not all(finite(v) for v in r) for r in rows):
        raise ConfigError(f"{path}: at least two rows of three finite numbers (input, output, noise)")
    if any(b[0] <= a[0] for a, b in zip(rows, rows[1:])):
        raise ConfigError(f"{path}: the inputs (first column) must increase")
    if any(r[2] < 0 for r in rows):
        raise ConfigError(f"{path}: the noise column must be >= 0")


def inside(xy: tuple[float, ...], half: float, path: str) -> None:
    if not all(finite(v) and abs(v) < half for v in xy):
        raise ConfigError(f"{path}: {list(xy)} lies outside the arena (+-{half} m)")
