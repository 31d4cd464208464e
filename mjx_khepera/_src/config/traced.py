"""Static and traced settings: which config fields are inputs of the compiled programs, not part of them.

A field declared with `traced(...)` reaches the jitted rollout as a number in `episode.model_params.ModelParams`;
the compiled programs depend on a config's `static_part` only (shapes, geometry, episode length). So changing a
traced value never recompiles, and a sweep can batch its values in one program.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np


@dataclasses.dataclass(frozen=True)
class Traced:
    """Stands in for a traced setting in a config's static part (`static_part`): only its shape is static."""

    shape: tuple[int, ...]


def traced(default: Any = dataclasses.MISSING, encode: Callable[[Any], Any] | None = None, **kwargs: Any) -> Any:
    """A config field whose value is a traced input of the compiled programs (`ModelParams`), not part
    of their static configuration: changing it never recompiles, and a sweep can batch its values in one program.
    encode: the value as numbers, where it is not one already (a name as a bool, a list of sensors as a mask)."""
    return dataclasses.field(default=default, metadata={"traced": True, "encode": encode}, **kwargs)


def is_traced(field: dataclasses.Field) -> bool:
    return bool(field.metadata.get("traced"))


def traced_names(section: type) -> list[str]:
    """The traced fields of a config section, in its order."""
    return [f.name for f in dataclasses.fields(section) if is_traced(f)]


def encoded(section: Any, name: str) -> Any:
    """A traced field's value as numbers (its `encode`, else the value itself)."""
    encode = next(f for f in dataclasses.fields(section) if f.name == name).metadata["encode"]
    value = getattr(section, name)
    return value if encode is None else encode(value)


def equals(name: str) -> Callable[[str], bool]:
    """An `encode` for a choice between two names: whether the value is `name` (traced as a bool)."""
    return lambda value: value == name


def static_part(config: Any) -> Any:
    """The config with every traced field replaced by `Traced(shape)`: what a compiled program depends on. Two
    configs with equal static parts share their compiled programs; code that reads a traced value from a static
    part fails loudly instead of silently baking it in."""
    if not dataclasses.is_dataclass(config):
        return config
    changes = {}
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        changes[f.name] = Traced(_shape(value)) if is_traced(f) else static_part(value)
    return dataclasses.replace(config, **changes)


def is_static_part(config: Any) -> bool:
    """Whether `config` is a `static_part` (some field holds a `Traced` placeholder)."""
    if not dataclasses.is_dataclass(config):
        return False
    values = [getattr(config, f.name) for f in dataclasses.fields(config)]
    return any(isinstance(v, Traced) or is_static_part(v) for v in values)


def _shape(value: Any) -> tuple[int, ...]:
    if isinstance(value, (list, tuple)):
        inner = {_shape(v) for v in value}
        return (len(value), *next(iter(inner))) if len(inner) == 1 else (len(value),)
    return ()


def traced_params(name: str, *sections: type) -> type:
    """A NamedTuple of one field per traced field of `sections` (config classes), in their order, with `of(*configs)`:
    the fields' values of those sections' instances as float32 numpy arrays (bool for a bool or an encoded choice)."""
    names = [n for section in sections for n in traced_names(section)]

    def of(cls, *configs: Any) -> Any:
        return cls(**{n: _array(encoded(config, n)) for config in configs for n in traced_names(type(config))})

    return type(name, (NamedTuple(name, [(n, Any) for n in names]),), {"__slots__": (), "of": classmethod(of)})


def _array(value: Any) -> np.ndarray:
    array = np.asarray(value)
    return array if array.dtype == bool else np.asarray(value, np.float32)
