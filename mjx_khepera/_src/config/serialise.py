"""Configs from and to plain data: YAML files, `--set a.b=value` overrides, typed construction naming the key."""

from __future__ import annotations

import dataclasses
import json
import math
import re
import types
import typing
from pathlib import Path
from typing import Any

import yaml

from mjx_khepera._src.config.checks import ConfigError, closest, did_you_mean


def from_dict(cls: type, data: Any, path: str) -> Any:
    """Build dataclass `cls` from plain YAML data, checking keys and types and naming `path` on error."""
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping, got {type(data).__name__}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - set(fields), key=str)
    if unknown:
        hint = did_you_mean(unknown[0], fields)
        raise ConfigError(f"{path}: unknown key(s) {unknown}{hint}; known: {sorted(fields)}")
    hints = typing.get_type_hints(cls)
    values = {name: _coerce(hints[name], value, f"{path}.{name}") for name, value in data.items()}
    return cls(**values)


def _coerce(hint: Any, value: Any, path: str) -> Any:
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if dataclasses.is_dataclass(hint):
        return from_dict(hint, value, path)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        (inner,) = [a for a in args if a is not type(None)]
        return _coerce(inner, value, path)
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{path}: expected a list, got {type(value).__name__} {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(args[0], v, f"{path}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise ConfigError(f"{path}: expected {len(args)} values, got {len(value)}")
        return tuple(_coerce(a, v, f"{path}[{i}]") for i, (a, v) in enumerate(zip(args, value)))
    if origin is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"{path}: expected a mapping, got {type(value).__name__}")
        if not all(isinstance(k, str) for k in value):
            raise ConfigError(f"{path}: every key must be a name, got {[k for k in value if not isinstance(k, str)]}")
        return {k: _coerce(args[1], v, f"{path}.{k}") for k, v in value.items()}
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{path}: expected a number, got {type(value).__name__} {value!r}")
        return float(value)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{path}: expected an integer, got {type(value).__name__} {value!r}")
        return value
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{path}: expected true or false, got {value!r}")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ConfigError(f"{path}: expected a string, got {type(value).__name__} {value!r}")
        return value
    return value


def yaml_text(value: Any) -> str:
    """A value as the YAML text `apply_overrides` parses back to it (JSON is YAML, but for JSON's NaN and Infinity,
    which YAML reads as words: YAML's own .nan and .inf are written instead); TypeError for anything but plain
    data."""
    if isinstance(value, float) and not math.isfinite(value):
        return ".nan" if math.isnan(value) else ("-.inf" if value < 0 else ".inf")
    return json.dumps(value)


def to_dict(config: Any) -> Any:
    """The plain (YAML/JSON-ready) form of a config dataclass."""
    if dataclasses.is_dataclass(config):
        return {f.name: to_dict(getattr(config, f.name)) for f in dataclasses.fields(config)}
    if isinstance(config, (list, tuple)):
        return [to_dict(v) for v in config]
    if isinstance(config, dict):
        return {k: to_dict(v) for k, v in config.items()}
    return config


MAX_BYTES = 256 * 1024  # a config file or --set value; the shipped configs hold 0.5-1.5 kB (PyYAML reads ~100 kB/s)
MAX_DEPTH = 32  # nested sections and lists; a config needs 5
MAX_NODES = 100_000  # values once every alias is expanded; the largest shipped config has about 300
MAX_KEY_PARTS = 16  # the dots in a --set key


class _Loader(yaml.SafeLoader):
    """YAML's safe subset, stricter: a key given twice in one mapping is an error (YAML says keys are unique;
    PyYAML keeps the last silently), and only plain data (no dates, sets, binary) is built."""

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            self.flatten_mapping(node)
            seen = {}
            for key_node, _ in node.value:
                key = self.construct_object(key_node, deep=True)
                try:
                    first = seen.setdefault(key, key_node)
                except TypeError:  # an unhashable key (a list): let the base class say so
                    continue
                if first is not key_node:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"the key {key!r} is given twice (first {_line(first)})", key_node.start_mark
                    )
        return super().construct_mapping(node, deep)

    def construct_undefined(self, node):
        raise yaml.constructor.ConstructorError(None, None, f"the tag {node.tag} is not plain data", node.start_mark)


for _tag in ("timestamp", "binary", "set", "omap", "pairs"):
    _Loader.add_constructor(f"tag:yaml.org,2002:{_tag}", _Loader.construct_undefined)
# A date-like value (2026-12-17) stays a string, as everything else a config does not expect.
_Loader.yaml_implicit_resolvers = {
    first: [(tag, regexp) for tag, regexp in resolvers if tag != "tag:yaml.org,2002:timestamp"]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
# A number in exponent form without a dot (1e9, 2E-3) is a float, as in YAML 1.2 and JSON; YAML 1.1 (PyYAML)
# reads it as a string. Resolvers are tried in order, so this one goes first for every character it can start with.
_EXPONENT = re.compile(r"^[-+]?(?:\.[0-9]+|[0-9][0-9_]*(?:\.[0-9_]*)?)[eE][-+]?[0-9]+$")
for _first in "+-.0123456789":
    _Loader.yaml_implicit_resolvers[_first] = [("tag:yaml.org,2002:float", _EXPONENT)] + list(
        _Loader.yaml_implicit_resolvers.get(_first, [])
    )


def _line(node) -> str:
    return f"on line {node.start_mark.line + 1}"


def parse_yaml(text: str) -> Any:
    """Plain data from YAML text, or a yaml.YAMLError (or ValueError) saying why not. Bounded before anything is
    built: text longer than MAX_BYTES, nesting deeper than MAX_DEPTH, or more than MAX_NODES values once aliases
    are expanded (a few hundred bytes of nested aliases can stand for billions) are refused at once."""
    if len(text) > MAX_BYTES:
        raise ValueError(f"{len(text):,} characters, more than a config's {MAX_BYTES:,}")
    depth = 0
    for count, event in enumerate(yaml.parse(text, Loader=_Loader)):
        if count > MAX_NODES:
            raise ValueError(f"more than {MAX_NODES} values ({_line(event)})")
        if isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
            depth += 1
            if depth > MAX_DEPTH:
                raise ValueError(f"nested deeper than {MAX_DEPTH} levels ({_line(event)})")
        elif isinstance(event, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
            depth -= 1
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _count_nodes(node, {}, set())
        return loader.construct_document(node)
    finally:
        loader.dispose()


def _count_nodes(node, sizes: dict, open_: set) -> int:
    """Values under `node` with every alias expanded (memoised, so linear in the document); a node inside itself
    (a recursive alias) or a total over MAX_NODES is an error."""
    key = id(node)
    if key in sizes:
        return sizes[key]
    if key in open_:
        raise ValueError(f"an alias refers to a value that contains it ({_line(node)})")
    open_.add(key)
    children = node.value if isinstance(node, yaml.SequenceNode) else []
    if isinstance(node, yaml.MappingNode):
        children = [n for pair in node.value for n in pair]
    total = 1 + sum(_count_nodes(child, sizes, open_) for child in children)
    open_.discard(key)
    if total > MAX_NODES:
        raise ValueError(f"more than {MAX_NODES} values once its aliases are expanded ({_line(node)})")
    sizes[key] = total
    return total


def _parse(text: str, where: str) -> Any:
    try:
        return parse_yaml(text)
    except yaml.MarkedYAMLError as error:  # what went wrong, and on which line
        mark = error.problem_mark or error.context_mark
        line = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        context = f"{error.context}: " if error.context else ""
        raise ConfigError(f"{where}: not valid YAML: {_first_line(context + str(error.problem))}{line}") from None
    except yaml.YAMLError as error:
        raise ConfigError(f"{where}: not valid YAML: {_first_line(error)}") from None
    except (ValueError, OverflowError) as error:  # e.g. an integer of more digits than Python converts
        raise ConfigError(f"{where}: not a usable config: {_first_line(error)}") from None


def read_yaml(path: str | Path) -> dict:
    """A config file's mapping; an empty file is an error (leave --config out to run the embedded default)."""
    path = Path(path)
    if path.is_dir():
        raise ConfigError(f"--config {path}: is a folder; name a YAML file (configs/*.yaml)")
    if not path.is_file():
        raise ConfigError(f"config file not found: {path}{_configs_near(path)}")
    try:
        size = path.stat().st_size
        if size > MAX_BYTES:  # by its size, before a byte is parsed
            raise ConfigError(f"{path}: {size:,} bytes, more than a config's {MAX_BYTES:,}; is it a config?")
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: not a text file (a YAML config is text)") from None
    except OSError as error:
        raise ConfigError(f"{path}: cannot be read ({error.strerror})") from None
    data = _parse(text, str(path))
    if data is None:
        raise ConfigError(f"{path}: the file is empty; leave --config out to run the embedded default")
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: the top level must be a mapping of sections (env:, optimiser:, ...)")
    return data


def _configs_near(path: Path) -> str:
    """The closest config's name and the configs that exist, beside a missing one (else in ./configs)."""
    folder = path.parent if path.parent.is_dir() else Path("configs")
    names = sorted(p.name for p in folder.glob("*.y*ml")) if folder.is_dir() else []
    if not names:
        return ""
    close = closest(path.name, names)
    hint = f" (did you mean {folder / close}?)" if close else ""
    return f"{hint}; the configs in {folder}/: {', '.join(names)}"


def _first_line(error: Exception) -> str:
    return " ".join(str(error).split())


EXAMPLE = "optimiser.generations=20"  # a key that exists (tests check the example loads)


def apply_overrides(data: dict, overrides: list[str]) -> dict:
    """Apply `a.b.c=value` strings (value parsed as YAML) to nested plain data, returning a new dict."""
    data = _deep_copy(data)
    for item in overrides:
        if not isinstance(item, str):
            raise ConfigError(f"--set {item!r}: expected a KEY=VALUE string, e.g. {EXAMPLE}")
        key, sep, raw = item.partition("=")
        parts = key.split(".")
        if not sep or not key or not all(parts):
            raise ConfigError(f"--set {item!r}: expected KEY=VALUE, e.g. {EXAMPLE}")
        if len(parts) > MAX_KEY_PARTS:
            raise ConfigError(f"--set {item[:60]!r}...: a key of more than {MAX_KEY_PARTS} parts")
        node = data
        *parents, leaf = parts
        for i, part in enumerate(parents):
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                where = ".".join(parents[: i + 1])
                raise ConfigError(f"--set {item!r}: the config's {where} is {node!r:.40}, not a section of settings")
        value = _parse(raw, f"--set {item!r}: the value")
        node[leaf] = value  # a section given whole replaces it: 'optimiser.params={}' starts from the defaults
    return data


def _deep_copy(data: Any) -> Any:
    if isinstance(data, dict):
        return {k: _deep_copy(v) for k, v in data.items()}
    if isinstance(data, list):
        return [_deep_copy(v) for v in data]
    return data
