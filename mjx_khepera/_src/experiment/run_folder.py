"""A run's folder: whether this run may start in it, continue what it holds, or replace it, decided before anything
is compiled (`claim`, the run command's rules over `outdir`'s folder guard):

- a finished or interrupted run is continued only with `resume` (its config must equal the saved one but for
  result-neutral settings, `RESULT_NEUTRAL`; its checkpoint must open whole and have been written by this config
  and these versions of the code) and replaced only with `overwrite`;
- a folder holding only the saved config (a run killed before its first checkpoint) simply starts again from
  generation 0; files no command of this toolkit wrote stay, beside the run's.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterator
from pathlib import Path

from mjx_khepera._src.config import ConfigError, ExperimentConfig, to_dict, with_defaults
from mjx_khepera._src.experiment.outdir import (
    CHECKPOINT,
    COMMITTED,
    LOCK,
    MARKER,
    PREVIOUS,
    REPLAY,
    RUN,
    Claim,
    check_folder,
    hold,
    read_marker,
    set_aside,
    unmarked_collisions,
)
from mjx_khepera._src.files import clean, load_json, npz_fault, open_npz, special_file

# Results do not depend on the device count (per-episode keys), the name, the generations per device call or the
# loop's unroll (each bit for bit on one H200: benchmarks/levers_h200.json). The refill rounds a rollout and the
# noise drawn ahead change how XLA fuses a generation, which has changed a last bit: a resume keeps them.
RESULT_NEUTRAL = ("devices", "name", "optimiser.generations_per_call", "env.sim.scan_unroll")


class FolderError(ConfigError):
    """A folder that cannot be used as asked; `fix` is the flag that would work: "--resume", "--overwrite", or ""
    (neither: start afresh)."""

    def __init__(self, message: str, fix: str | None = None):
        super().__init__(message)
        self.fix = fix


@contextlib.contextmanager
def claim(out: Path, cfg: ExperimentConfig, resume: bool, overwrite: bool) -> Iterator[Claim]:
    """The run folder `out`, held for the run's life (see the module's docstring); `Claim.resume` says whether
    the run continues a checkpoint."""
    if resume and overwrite:
        raise ConfigError("--resume and --overwrite: choose one (continue the run, or start it afresh)")
    out = Path(out)
    marker = check_folder(out, RUN)
    if marker is None:
        marker = _adopt(out, resume)
        if marker is None and resume:
            raise FolderError(f"--resume: {out} holds no run to continue; start one without --resume", "")
    with hold(out, RUN, marker) as held:
        for note in held.notes:  # what was put back, first: the folder's state is now what the checks see
            print(f"note: {out}: {note}", file=sys.stderr)
        held.notes = []
        held.resume = _mode(out, held, cfg, resume, overwrite)
        foreign = [] if resume else foreign_files(out, held.marker)
        if foreign:
            shown = ", ".join(foreign[:5]) + (f" and {len(foreign) - 5} more" if len(foreign) > 5 else "")
            held.notes.append(f"holds files this toolkit did not write ({shown}); they stay, beside the run's")
        for note in held.notes:
            print(f"note: {out}: {note}", file=sys.stderr)
        yield held


def own_replay(folder: Path) -> list[str]:
    """["replay"] where the run's default replay folder (RUN_DIR/replay) is a replay's, else []."""
    marker = read_marker(folder / "replay") if (folder / "replay").is_dir() else None
    return ["replay"] if marker is not None and marker["made_by"] == REPLAY else []


def foreign_files(folder: Path, marker: dict) -> list[str]:
    """The names in `folder` that no command of this toolkit wrote (the user's notes, say): never touched."""
    ours = {name.split("/")[0] for name in marker["files"]} | {MARKER, LOCK} | set(own_replay(folder))
    return sorted(
        p.name for p in folder.iterdir() if p.name not in ours and not p.name.startswith((PREVIOUS, COMMITTED))
    )


def _adopt(out: Path, resume: bool) -> dict | None:
    """A folder without a marker: new or empty (None, a fresh marker follows), an interrupted run of an earlier
    version to resume (its run files become the manifest), else never touched."""
    taken = unmarked_collisions(out, RUN)
    if not taken:
        return None
    if resume and {CHECKPOINT, "config.json"} <= set(taken):
        return {"made_by": RUN, "version": 1, "files": taken}
    raise FolderError(
        f"--out {out}: holds {', '.join(taken)} but no {MARKER}, so no run of this toolkit recorded writing them; "
        "they are never replaced or removed: move them away, or choose another --out"
    )


def _mode(out: Path, held: Claim, cfg: ExperimentConfig, resume: bool, overwrite: bool) -> bool:
    """Whether the run continues its checkpoint; sets the old results aside for `overwrite`; raises a FolderError
    naming the flag that works."""
    present = [name for name in held.marker["files"] if (out / name).exists()]
    results = [name for name in present if name != "config.json"]
    if overwrite:  # the old run's own replay goes with it
        held.marker = set_aside(out, {**held.marker, "files": held.marker["files"] + own_replay(out)})
        return False
    if resume:
        if (out / CHECKPOINT).is_file():
            _check_resume(out, cfg)
            if "summary.json" in results:  # written last: the run had finished
                held.finished = True
                held.notes.append("already finished: nothing to resume")
                return False
            _check_checkpoint(out / CHECKPOINT, cfg, held.notes)
            return True
        if (out / CHECKPOINT).exists():  # there, but a folder or a device: not one this toolkit wrote
            kind = special_file(out / CHECKPOINT) or "a folder"
            raise FolderError(f"--resume: {out / CHECKPOINT} is {kind}, not a checkpoint; move it away, or replace "
                              "the run with --overwrite", "--overwrite")  # fmt: skip
        if results:
            raise FolderError(
                f"--resume: {out} holds {', '.join(results)} but no {CHECKPOINT} to continue; replace them with "
                "--overwrite",
                "--overwrite",
            )
        if "config.json" in present and _saved_differences(out, cfg):
            raise FolderError(
                f"--resume: {out} was started with another config ({', '.join(_saved_differences(out, cfg))}) "
                "and killed before its first checkpoint; start this config afresh (without --resume)",
                "",
            )
        held.notes.append("no checkpoint yet (killed before the first one): starting from generation 0")
        return False
    if CHECKPOINT in results and "summary.json" not in results:
        raise FolderError(
            f"--out {out} holds an interrupted run ({_checkpoint_generation(out)}): continue it with --resume, or "
            "replace it with --overwrite",
            "--resume",
        )
    if results:
        raise FolderError(
            f"--out {out} holds a finished run's results ({', '.join(results)}): replace them with --overwrite, or "
            "choose another --out",
            "--overwrite",
        )
    return False


def _checkpoint_generation(out: Path) -> str:
    try:
        with open_npz(out / CHECKPOINT) as f:
            return f"checkpoint at generation {int(f['generation'].max())}"
    except Exception:  # noqa: BLE001 (only a description: --resume reports a corrupt checkpoint itself)
        return CHECKPOINT


def _check_checkpoint(path: Path, cfg: ExperimentConfig, notes: list[str]) -> None:
    """The checkpoint opens, holds its arrays whole, and was written by this config's run with these versions of
    the code (its record, `evolution.checkpoint`), all before anything is compiled; a note names another git
    commit. The evolution's loader checks the arrays' shapes too."""
    import zipfile  # noqa: PLC0415

    from mjx_khepera._src.evolution import checkpoint  # noqa: PLC0415 (JAX: loaded by now, the run needs it)

    try:
        with open_npz(path) as f:
            for name in f.files:
                f[name]  # reads, and checks the CRC of, every array
            generation = int(f["generation"].max())
            record = checkpoint.read_record(f)
    except (zipfile.BadZipFile, EOFError, KeyError, ValueError, OSError) as error:
        raise FolderError(
            f"--resume: {path}: {npz_fault(error)}; start afresh with --overwrite",
            "--overwrite",
        ) from None
    if record is None:
        raise FolderError(
            f"--resume: {path} was written by an earlier version, which did not record its run's config, so it "
            "cannot be checked against this one; start afresh with --overwrite",
            "--overwrite",
        )
    differs = checkpoint.mismatch(_current(record["config"]), _current(clean(to_dict(cfg))))
    if differs:
        raise FolderError(
            f"--resume: {path} is not this run's checkpoint: {differs}; resume with the config that wrote it, or "
            f"move {path.name} away"
        )
    versions = checkpoint.version_mismatch(record)
    if versions:
        raise FolderError(
            f"--resume: {path} was written by other code ({versions}); continue it under the version that wrote it "
            "(one run's generations come from one version)"
        )
    if generation > cfg.optimiser.generations:
        raise FolderError(
            f"--resume: {path} is at generation {generation}, past this config's optimiser.generations = "
            f"{cfg.optimiser.generations}; resume with the config that wrote it"
        )
    from mjx_khepera._src.provenance import git_commit  # noqa: PLC0415

    if record.get("git_commit") != git_commit():
        notes.append(f"the checkpoint was written at commit {record.get('git_commit')}; this is {git_commit()}")


def _saved_differences(out: Path, cfg: ExperimentConfig) -> list[str]:
    try:
        saved = load_json(out / "config.json")
    except (OSError, ValueError):
        return ["config.json unreadable"]
    return (
        differences(_current(saved), _current(clean(to_dict(cfg))))
        if isinstance(saved, dict)
        else ["config.json not a mapping"]
    )


def _check_resume(out: Path, cfg: ExperimentConfig) -> None:
    saved_path = out / "config.json"
    if not saved_path.is_file():
        raise FolderError(f"--resume: no config.json in {out}, so the run cannot be identified", "--overwrite")
    try:
        saved = load_json(saved_path)
    except (ValueError, UnicodeDecodeError):
        raise FolderError(f"--resume: {saved_path} is not valid JSON", "--overwrite") from None
    if not isinstance(saved, dict):
        raise FolderError(f"--resume: {saved_path} is not a run's config", "--overwrite")
    differing = differences(_current(saved), _current(clean(to_dict(cfg))))
    if differing:
        raise FolderError(
            f"--resume: the config differs from the one that started {out} in {differing}; resume with the same "
            "--config and --set"
        )


def _current(saved: dict) -> dict:
    """A saved config.json in today's form (earlier flat optimiser keys moved under optimiser.params)."""
    try:
        from mjx_khepera._src.experiment.load import check  # noqa: PLC0415 (load imports the registries, JAX)

        return clean(to_dict(check(with_defaults(saved))))
    except ConfigError:
        return saved  # compared as it is: its differences are named


def differences(saved: dict, current: dict, prefix: str = "") -> list[str]:
    """The keys (dotted) whose values differ, but for the result-neutral ones."""
    keys = sorted(set(saved) | set(current), key=str)
    out = []
    for key in keys:
        path = f"{prefix}{key}"
        if path in RESULT_NEUTRAL:
            continue
        a, b = saved.get(key), current.get(key)
        if isinstance(a, dict) and isinstance(b, dict):
            out += differences(a, b, path + ".")
        elif a != b:
            out.append(path)
    return out
