"""A campaign file: a list of steps, each one of the toolkit's commands, read and checked before anything runs.

    description: what the campaign measures
    steps:
      - name: phototaxis_wheels                 # unique; the step's folder (or file) under the campaign's --out
        run: configs/phototaxis.yaml            # an experiment (mjx-khepera run)
        set: [seed=0, optimiser.repeats=20]     # its --set overrides
      - name: paper_cold
        paper: configs                          # both paper experiments (mjx-khepera paper --configs)
        cache: cold                             # an empty compilation cache of its own (default: the campaign's)
      - name: paper_cached
        paper: configs
        cache: paper_cold                       # the cache paper_cold filled
      - name: speed
        bench: [300, 3000]                      # the benchmark at these MJX batches (mjx-khepera bench)
        args: [--cpu-batches, "300"]            # any further flags of the command
      - name: ablation_table
        ablation: [phototaxis_wheels]           # a table over earlier steps (by name) or folders (by path)
        notes: results/ablation/notes.md
      - name: landscape
        landscape: configs/phototaxis.yaml      # the landscape check of one config
      - name: levers
        levers: configs/phototaxis.yaml         # a generation's time under each host-round-trip lever

A step's output is `out` (default: its name; tables and the benchmark add .md / .json) under the campaign's folder.
Paths in the file are relative to the directory the command runs in (the repository's root for the committed ones).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import re
from pathlib import Path

from mjx_khepera._src.bench import MAX_BATCH
from mjx_khepera._src.config import ConfigError
from mjx_khepera._src.config.serialise import read_yaml
from mjx_khepera._src.files import special_file, stays_inside

TABLES = ("ablation", "heldout", "compare")  # commands that read runs and write one Markdown table
KINDS = ("run", "paper", "bench", "landscape", "levers", *TABLES)
KEYS = {"name", "out", "set", "args", "notes", "cache", *KINDS}
NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
OWN = ("campaign.json", "campaign.md", "logs")  # what the campaign itself writes in its folder: no step's out


@dataclasses.dataclass(frozen=True)
class Step:
    """One step: which command (`kind`), its main argument (`target`: a config, a configs folder, MJX batches or
    the runs a table reads), its overrides and further flags, where it writes, and its compilation cache."""

    name: str
    kind: str
    target: tuple[str, ...]
    sets: tuple[str, ...] = ()
    args: tuple[str, ...] = ()
    notes: str | None = None
    out: str = ""
    cache: str = "campaign"  # "campaign", "cold" (empty, its own) or an earlier step's name (that step's cache)

    @property
    def reads(self) -> tuple[str, ...]:
        """The runs a table step reads (step names or paths); nothing for other kinds."""
        return self.target if self.kind in TABLES else ()

    def fingerprint(self) -> str:
        """A short hash of the step's definition: a finished step whose definition changed is not finished."""
        text = json.dumps(dataclasses.asdict(self), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclasses.dataclass(frozen=True)
class Campaign:
    path: Path
    description: str
    steps: tuple[Step, ...]

    def step(self, name: str) -> Step:
        return next(s for s in self.steps if s.name == name)

    def needs(self, step: Step) -> list[str]:
        """The earlier steps this one waits for: the runs a table reads, the step whose cache it uses."""
        names = {s.name for s in self.steps}
        return [n for n in (*step.reads, step.cache) if n in names and n != step.name]


def load_campaign(path: str | Path) -> Campaign:
    """The campaign in a YAML file, every step checked (one ConfigError line naming the step and key)."""
    path = Path(path)
    if special_file(path):
        raise ConfigError(f"campaign {path}: is {special_file(path)}, not a YAML file (campaigns/*.yaml)")
    if not path.is_file():
        words = "is a folder; name a campaign YAML file" if path.is_dir() else "not found"
        raise ConfigError(f"campaign {path}: {words}")
    data = read_yaml(path)
    if not isinstance(data, dict) or not isinstance(data.get("steps"), list) or not data["steps"]:
        raise ConfigError(f"campaign {path}: must hold 'steps:', a list of at least one step")
    unknown = set(data) - {"description", "steps"}
    if unknown:
        raise ConfigError(f"campaign {path}: unknown key {sorted(unknown)[0]!r} (description, steps)")
    steps: list[Step] = []
    names = [e.get("name") for e in data["steps"] if isinstance(e, dict)]
    for i, entry in enumerate(data["steps"]):
        steps.append(_step(entry, f"campaign {path}: steps[{i}]", [s.name for s in steps], names))
    outs = [s.out for s in steps]
    for s in steps:
        if outs.count(s.out) > 1:
            raise ConfigError(f"campaign {path}: two steps write {s.out!r}; give one another 'out'")
    return Campaign(path, str(data.get("description", "")), tuple(steps))


def _step(entry: object, where: str, earlier: list[str], every: list[object]) -> Step:
    if not isinstance(entry, dict):
        raise ConfigError(f"{where}: a step is a mapping (name: ..., run: CONFIG, ...), got {entry!r}")
    unknown = set(entry) - KEYS
    if unknown:
        raise ConfigError(f"{where}: unknown key {sorted(unknown)[0]!r} (known: {', '.join(sorted(KEYS))})")
    name = entry.get("name")
    if not isinstance(name, str) or not NAME.match(name):
        raise ConfigError(f"{where}.name: one plain name (letters, digits, - _ .), got {name!r}")
    where = f"{where} ({name})"
    if name in earlier:
        raise ConfigError(f"{where}.name: used by an earlier step")
    kinds = [k for k in KINDS if k in entry]
    if len(kinds) != 1:
        raise ConfigError(f"{where}: exactly one of {', '.join(KINDS)}, got {kinds or 'none'}")
    kind = kinds[0]
    step = Step(
        name=name,
        kind=kind,
        target=_target(kind, entry[kind], f"{where}.{kind}"),
        sets=_strings(entry.get("set", []), f"{where}.set"),
        args=_strings(entry.get("args", []), f"{where}.args"),
        notes=_optional_string(entry.get("notes"), f"{where}.notes"),
        out=_out(entry.get("out"), name, kind, f"{where}.out"),
        cache=_cache(entry.get("cache", "campaign"), earlier, f"{where}.cache"),
    )
    if step.notes is not None and kind not in TABLES:
        raise ConfigError(f"{where}.notes: only a table step ({', '.join(TABLES)}) takes notes")
    if step.sets and kind not in ("run", "paper", "landscape"):
        raise ConfigError(f"{where}.set: only run, paper and landscape steps take overrides")
    _check_args(step.args, f"{where}.args")
    _check_reads(step, earlier, every, f"{where}.{kind}")
    return step


def _check_args(args: tuple[str, ...], where: str) -> None:
    """A step writes where the campaign says (its `out`): a flag of its own that moves it is refused."""
    moved = [a for a in args if a in ("--out", "--configs-out") or a.startswith("--out=")]
    if moved:
        raise ConfigError(f"{where}: {moved[0]} is the campaign's to set (a step writes to its 'out' inside the "
                          "campaign's folder); give the step an 'out' instead")  # fmt: skip


def _check_reads(step: Step, earlier: list[str], every: list[object], where: str) -> None:
    """A table reads earlier steps or existing folders: never itself, never a later step (a cycle, or an order
    that cannot run), never a name that is neither."""
    for name in step.reads:
        if name == step.name:
            raise ConfigError(f"{where}: reads itself")
        if name in every and name not in earlier:
            raise ConfigError(f"{where}: reads {name!r}, a later step: put {name!r} before it")
        if name not in earlier and not Path(name).exists():
            raise ConfigError(f"{where}: {name!r} is neither an earlier step nor a folder that exists")


def _target(kind: str, value: object, where: str) -> tuple[str, ...]:
    if kind == "bench":
        if not isinstance(value, list) or not value or not all(_positive_int(b) and b <= MAX_BATCH for b in value):
            raise ConfigError(f"{where}: a list of MJX batch sizes (integers in [1, {MAX_BATCH}]), got {value!r}")
        return tuple(str(b) for b in value)
    if kind in TABLES:
        return _strings(value, where, least=1)
    if kind == "paper" and value is None:
        return ("configs",)
    if not isinstance(value, str) or not value:
        raise ConfigError(
            f"{where}: a path ({'a configs folder' if kind == 'paper' else 'a YAML config'}), got {value!r}"
        )
    return (value,)


def _positive_int(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value > 0


def _strings(value: object, where: str, least: int = 0) -> tuple[str, ...]:
    if not isinstance(value, list) or len(value) < least or not all(isinstance(v, (str, int, float)) for v in value):
        need = "a list of strings" + (f" (at least {least})" if least else "")
        raise ConfigError(f"{where}: {need}, got {value!r}")
    return tuple(str(v) for v in value)


def _optional_string(value: object, where: str) -> str | None:
    if value is not None and not isinstance(value, str):
        raise ConfigError(f"{where}: a path, got {value!r}")
    return value


def _out(value: object, name: str, kind: str, where: str) -> str:
    suffix = {"bench": ".json", "levers": ".json", "landscape": ".md", **dict.fromkeys(TABLES, ".md")}.get(kind, "")
    out = f"{name}{suffix}" if value is None else value
    if not stays_inside(out):
        raise ConfigError(f"{where}: a relative path inside the campaign's folder, got {value!r}")
    if Path(out).parts[0] in OWN:
        raise ConfigError(f"{where}: {out!r} is the campaign's own ({', '.join(OWN)}); choose another")
    if suffix and not out.endswith(suffix):
        raise ConfigError(f"{where}: a {kind} step writes a {suffix} file, got {out!r}")
    return out


def _cache(value: object, earlier: list[str], where: str) -> str:
    if value in ("campaign", "cold") or value in earlier:
        return str(value)
    raise ConfigError(f"{where}: 'campaign', 'cold' or an earlier step's name, got {value!r}")
