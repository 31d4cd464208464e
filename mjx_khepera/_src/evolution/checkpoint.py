"""Checkpoints: the whole device state of an evolution and its log so far, so that a resumed run repeats the
uninterrupted one exactly, and the record of what made it: the run's config and the code's versions. A resume
checks that record against its own config (`mismatch`) before anything is compiled, so a checkpoint of another
run (another population, seed, behaviour...) can never be continued as if it were this one's."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

import pde
from mjx_khepera._src.config import ConfigError, ExperimentConfig, to_dict
from mjx_khepera._src.evolution.generation import Evolution, init_evolution
from mjx_khepera._src.evolution.settings import run_plan
from mjx_khepera._src.files import clean, npz_fault, open_npz, parse_json, write_npz
from mjx_khepera._src.provenance import provenance

FORMAT = 2  # 1 (no number): before checkpoints recorded their run
# Settings that cannot change a checkpoint's state: its name and devices, the total and the grouping of its
# generations and control steps (a checkpoint at generation g is the same whatever follows), and the tests, outputs
# and validity (run after the evolution; config.json holds them, and a resume checks them there). The refill
# rounds a rollout and the noise drawn ahead are not here: they have changed a last bit (run_folder.RESULT_NEUTRAL).
NEUTRAL = ("name", "devices", "optimiser.generations", "optimiser.generations_per_call", "env.sim.scan_unroll",
           "evaluation", "output", "validity")  # fmt: skip
# The settings named first when several differ: the ones a wrong checkpoint most often differs in.
FIRST = ("env.task.behaviour", "optimiser.algorithm", "optimiser.population", "optimiser.repeats", "seed", "sweep")


class Sittings(NamedTuple):
    """The seconds an evolution has taken over its sittings (a resumed run adds one), so that a run's timing counts
    every sitting, not only its last."""

    compile_s: float = 0.0
    evolution_s: float = 0.0  # the generations, compile excluded
    sittings: int = 0


NOT_YET = Sittings()  # nothing spent: a new run's first checkpoint


def save_checkpoint(
    path: Path, evolution: Evolution, log_rows: list[dict], cfg: ExperimentConfig, spent: Sittings = NOT_YET
) -> None:
    """The whole device state, the log so far (plain data, `reporting.csv_files.log_json`) and the record of its
    run (`cfg`, the code's versions, the seconds `spent` so far), written atomically (tmp file, then rename)."""
    record = {"format": FORMAT, "config": clean(to_dict(cfg)), **provenance(), "spent": spent._asdict()}
    arrays = {
        "key": np.asarray(jax.random.key_data(evolution.key)),
        "objectives": np.asarray(evolution.objectives),
        "generation": np.asarray(evolution.generation),
        "log": _text(json.dumps(log_rows)),
        "record": _text(json.dumps(record)),
    }
    for part in ("population", "evaluated"):
        arrays |= {f"{part}_{k}": np.asarray(v) for k, v in getattr(evolution, part)._asdict().items()}
    arrays |= {f"state_{i}": np.asarray(x) for i, x in enumerate(jax.tree.leaves(evolution.state))}
    write_npz(path, arrays)


def _text(text: str) -> np.ndarray:
    return np.frombuffer(text.encode("utf-8"), dtype=np.uint8)


def read_record(arrays) -> dict | None:
    """The record of an opened checkpoint (`np.load`'s mapping): format, config, versions, git_commit, model_code
    (since it was recorded); None for a checkpoint of an earlier version, which kept none."""
    if "record" not in arrays.files:
        return None
    record = parse_json(bytes(arrays["record"]).decode("utf-8"))
    if not isinstance(record, dict) or not isinstance(record.get("config"), dict):
        raise ValueError("its record is not a run's")
    return record


def load_sittings(path: Path) -> Sittings:
    """The seconds spent before this checkpoint was written (none recorded, as in checkpoints of earlier versions:
    one sitting of unknown length, counted as 0 s)."""
    with open_npz(path) as f:
        spent = (read_record(f) or {}).get("spent")
    return Sittings(**spent) if isinstance(spent, dict) else Sittings(sittings=1)


def fingerprint(config: dict) -> dict:
    """A config's settings that shape the evolution (plain data, `to_dict`'s form), flat: dotted key -> value."""
    flat = flat_settings(config)
    return {k: v for k, v in flat.items() if not any(k == n or k.startswith(n + ".") for n in NEUTRAL)}


def flat_settings(data: dict, prefix: str = "") -> dict:
    """Plain config data (`to_dict`'s form) flat: dotted key -> value (an empty mapping is a value)."""
    out = {}
    for key, value in data.items():
        path = f"{prefix}{key}"
        out |= flat_settings(value, path + ".") if isinstance(value, dict) and value else {path: value}
    return out


def mismatch(saved: dict, current: dict) -> str | None:
    """Where two configs' evolutions differ, in words naming the first differing key (`FIRST`, then in order),
    or None when a checkpoint of `saved` continues `current`."""
    a, b = fingerprint(saved), fingerprint(current)
    keys = sorted(set(a) | set(b), key=lambda k: (next((i for i, f in enumerate(FIRST) if k.startswith(f)), 99), k))
    differing = [k for k in keys if a.get(k, "(unset)") != b.get(k, "(unset)")]
    if not differing:
        return None
    key, more = differing[0], len(differing) - 1
    words = f"{key} is {_shown(a.get(key, '(unset)'))} there, {_shown(b.get(key, '(unset)'))} in this config"
    return words + (f" (and {more} more setting{'s' if more > 1 else ''})" if more else "")


def _shown(value) -> str:
    text = json.dumps(value)
    return text if len(text) <= 60 else text[:57] + "..."


def version_mismatch(record: dict) -> str | None:
    """The first package whose version differs from the one that wrote the checkpoint, or else its model code
    (`provenance.model_code`, recorded since it was added: a change to what an episode or a generation computes),
    in words; None when neither differs."""
    made = provenance()
    now = made["versions"]
    for name, version in (record.get("versions") or {}).items():
        if now.get(name, version) != version:
            return f"{name} {version} wrote it, this is {name} {now[name]}"
    code = record.get("model_code")
    if code is not None and code != made["model_code"]:
        return f"model code {code} wrote it, this is model code {made['model_code']}"
    return None


def load_checkpoint(path: Path, cfg: ExperimentConfig) -> tuple[Evolution, list[dict]]:
    """The Evolution saved by `save_checkpoint`; cfg gives the algorithm state's structure. A truncated or
    corrupt file, or one whose arrays are not the shapes cfg evolves, is a ConfigError saying so."""
    try:
        evolution, log_rows = _load(path, cfg)
    except (zipfile.BadZipFile, EOFError, KeyError, ValueError, OSError) as error:
        raise ConfigError(f"--resume: {path}: {npz_fault(error)}; start afresh with --overwrite") from None
    _check_shapes(path, evolution, cfg)
    return evolution, log_rows


def _check_shapes(path: Path, evolution: Evolution, cfg: ExperimentConfig) -> None:
    """Every array has the shape and dtype cfg's evolution gives it (a last guard: the record is checked first)."""
    want = jax.eval_shape(lambda: init_evolution(run_plan(cfg)))
    got = jax.eval_shape(lambda: evolution)
    for (where, a), b in zip(jax.tree_util.tree_leaves_with_path(want), jax.tree.leaves(got)):
        if (a.shape, a.dtype) != (b.shape, b.dtype):
            raise ConfigError(
                f"--resume: {path} is not a checkpoint of this config: {jax.tree_util.keystr(where)} has shape "
                f"{b.shape} {b.dtype} there, {a.shape} {a.dtype} here"
            )


def _load(path: Path, cfg: ExperimentConfig) -> tuple[Evolution, list[dict]]:
    structure = jax.tree.structure(jax.eval_shape(lambda: init_evolution(run_plan(cfg)).state))
    with open_npz(path) as f:
        state = jax.tree.unflatten(structure, [jnp.asarray(f[f"state_{i}"]) for i in range(structure.num_leaves)])
        networks = {
            part: pde.MaskedNetwork(*(jnp.asarray(f[f"{part}_{k}"]) for k in pde.MaskedNetwork._fields))
            for part in ("population", "evaluated")
        }
        evolution = Evolution(
            key=jax.random.wrap_key_data(jnp.asarray(f["key"])),
            objectives=jnp.asarray(f["objectives"]),
            generation=jnp.asarray(f["generation"]),
            state=state,
            **networks,
        )
        log_rows = parse_json(bytes(f["log"]).decode("utf-8"))
    return evolution, log_rows
