"""A named registry (tasks, algorithms): entries with a `name`, looked up with a ConfigError naming the key."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from mjx_khepera._src.config import ConfigError
from mjx_khepera._src.config.checks import did_you_mean


class Registry(dict):
    """name -> entry. `kind` and `key` only shape the error: "<key>: 'x' is not a registered <kind>; known: ...";
    `entry_type`, where given, is the class every entry must be; `check(entry)`, where given, raises a TypeError or
    ValueError naming what is wrong with an entry, so a malformed one is refused when registered, not when run."""

    def __init__(self, kind: str, key: str, entry_type: type | None = None, check: Callable[[Any], None] | None = None):
        super().__init__()
        self.kind, self.key, self.entry_type, self.check = kind, key, entry_type, check

    def register(self, entry: Any, replace: bool = False) -> Any:
        """Add an entry under its name and return it. A name taken already (a built-in's too) is replaced only
        with `replace=True`, so a typo'd or clashing name cannot silently change what a config runs."""
        if self.entry_type is not None and not isinstance(entry, self.entry_type):
            raise TypeError(
                f"register: entry must be a {self.entry_type.__name__}, got {type(entry).__name__} {entry!r}"[:200]
            )
        name = getattr(entry, "name", None)
        if not isinstance(name, str) or not name:
            raise ValueError(f"register: the {self.kind}'s name must be a non-empty string, got {name!r}")
        if self.check is not None:
            self.check(entry)
        if name in self and not replace:
            raise ValueError(
                f"register: {self.kind} {name!r} is registered already; pass replace=True to replace it, "
                "or choose another name"
            )
        self[name] = entry
        return entry

    def lookup(self, name: str, key: str | None = None) -> Any:
        if not isinstance(name, str) or name not in self:
            begun = [k for k in self if isinstance(name, str) and len(name) >= 2 and k.startswith(name)]
            hint = did_you_mean(name, self) or (f" (did you mean {begun[0]!r}?)" if len(begun) == 1 else "")
            raise ConfigError(
                f"{key or self.key}: {name!r} is not a registered {self.kind}{hint}; known: {sorted(self)}"
            )
        return self[name]
