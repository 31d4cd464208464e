"""Output folders: every writer owns what it writes, and nothing it does not own is ever removed or replaced.

A folder a command writes into carries a marker, `.mjx_khepera.json`, naming the command and listing every file
it wrote (the manifest, kept up to date before each write, so a killed run's partial files are listed too). Only a
folder with the marker is ever cleared, and then only of its manifest's files:

- `hold(folder, command, marker)`: the folder held for a command's life, its manifest kept; the run command's
  own rules (continue only with resume, replace only with overwrite) are `experiment.run_folder.claim`'s;
- an overwrite (`set_aside`) moves the old files aside into `.previous-PID/` and deletes them only once the new
  run has finished;
  a new run that fails or is interrupted puts them back, and one killed outright (kill -9) leaves them there for
  the next command on the folder, which puts them back first and says so;
- a lock (`.mjx_khepera.lock`, an flock held for the command's life, so the kernel drops it when the process
  dies) keeps two commands out of one folder; a lock file left by a dead process is named and taken over;
- `check_not_owned(path, writer)`: the other commands (compare, ablation, replay, sanity, bench) refuse a path
  another command owns, naming both.
"""

from __future__ import annotations

import contextlib
import dataclasses
import fcntl
import json
import os
import shutil
import socket
import time
from collections.abc import Iterator
from pathlib import Path

from mjx_khepera._src.config import ConfigError
from mjx_khepera._src.files import (
    atomic,
    load_json,
    process_alive,
    require_writable,
    stale_temporaries,
    stays_inside,
    watching,
)

MARKER = ".mjx_khepera.json"
LOCK = ".mjx_khepera.lock"
PREVIOUS = ".previous-"
COMMITTED = ".committed-"  # an overwrite's old results on their way out
CHECKPOINT = "checkpoint.npz"
RUN = "python -m mjx_khepera.run"
OUTPUTS = ("summary.json", "report.md", "genomes.npz", "generations.csv", "controllers.csv", "config.json", CHECKPOINT)
# What each command's folder holds, beyond its manifest: the names it will write (a run in progress has not yet
# written its summary, but compare must not write one into it).
REPLAY = "python -m mjx_khepera.replay"  # the replay's name in its folder's marker (kept: committed markers say it)
RESERVED = {RUN: (OUTPUTS, (".png",)), REPLAY: (("replay.json",), (".png", ".gif"))}


def reserved(command: str, name: str) -> bool:
    names, suffixes = RESERVED.get(command, ((), ()))
    return name in names or name.endswith(suffixes)


# --- the marker ------------------------------------------------------------------------------------------------


def read_marker(folder: Path) -> dict | None:
    """The folder's marker (command, files, previous), or None for a folder no command of this toolkit marked."""
    path = Path(folder) / MARKER
    if not path.is_file():
        return None
    try:
        marker = load_json(path)
        valid = (
            isinstance(marker, dict) and isinstance(marker.get("made_by"), str) and isinstance(marker["files"], list)
        )
        outside = [f for f in _named(marker) if not stays_inside(f)] if valid else []
    except (OSError, ValueError, KeyError):
        valid = False
    if not valid:
        raise ConfigError(f"{path}: the folder's marker is corrupt; delete {path.name} if the folder is yours")
    if outside:  # a hostile or damaged marker: nothing outside the folder is ever moved
        raise ConfigError(f"{path}: names {outside[0]!r}, outside the folder; delete {path.name} if the folder is "
                          "yours")  # fmt: skip
    return marker


def _named(marker: dict) -> list:
    """Every name a marker gives: its files, and those it set aside (with the folder they went to); a malformed
    record of them is a ValueError (a corrupt marker)."""
    previous = marker.get("previous") or {}
    if not isinstance(previous, dict) or not isinstance(previous.get("files", []), list):
        raise ValueError("its 'previous' is not a record of files set aside")
    return [*marker["files"], *previous.get("files", []), *([previous["folder"]] if "folder" in previous else [])]


def _write_marker(folder: Path, marker: dict) -> None:
    text = json.dumps(marker, indent=1) + "\n"
    atomic(folder / MARKER, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def check_not_owned(path: str | os.PathLike, writer: str, flag: str = "--out") -> None:
    """Refuse to write `path` where another command owns it (its folder's manifest lists it, or it is a name that
    command writes), naming both."""
    path = Path(path)
    if path.is_dir():
        raise ConfigError(f"{flag} {path}: is a folder; name a file")
    marker = read_marker(path.parent)
    if marker is None or marker["made_by"] == writer:
        return
    owner = marker["made_by"]
    if path.name in marker["files"] or reserved(owner, path.name):
        raise ConfigError(
            f"{flag} {path}: {path.parent} is the folder of `{owner}`, which owns {path.name}; `{writer}` would "
            "replace it: choose another path"
        )


# --- the lock --------------------------------------------------------------------------------------------------


@dataclasses.dataclass
class Lock:
    """An flock on `folder/LOCK`, with who holds it written inside (pid, host, command, start)."""

    folder: Path
    fd: int = -1

    def acquire(self, command: str) -> str | None:
        """Take the lock or raise a ConfigError naming the process holding it; returns a note naming a stale
        lock file (of a process that died) that was taken over, else None."""
        path = self.folder / LOCK
        for _ in range(5):
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                raise ConfigError(f"{self.folder} is in use by {_holder(path)}: wait for it to finish") from None
            try:
                same = os.fstat(fd).st_ino == os.stat(path).st_ino
            except FileNotFoundError:
                same = False
            if not same:  # its holder removed the file as we opened it: take the new one
                os.close(fd)
                continue
            stale = _holder(path) if os.fstat(fd).st_size else None
            info = {"pid": os.getpid(), "host": socket.gethostname(), "command": command, "started": _now()}
            try:
                os.ftruncate(fd, 0)
                os.write(fd, (json.dumps(info) + "\n").encode())
            except OSError as error:  # a full disk: let go of the file, and name it
                os.close(fd)
                raise OSError(error.errno, error.strerror, str(path)) from None
            self.fd = fd
            return f"took over the stale lock of {stale}, which no longer runs" if stale else None
        raise ConfigError(f"{self.folder}: could not take its lock ({LOCK}); try again")

    def release(self) -> None:
        if self.fd >= 0:
            with contextlib.suppress(OSError):  # a folder gone read-only: the next taker names the file stale
                (self.folder / LOCK).unlink(missing_ok=True)  # before unlocking: a waiter then sees a new file
            os.close(self.fd)
            self.fd = -1


def _holder(path: Path) -> str:
    try:
        info = load_json(path)
        return f"process {info['pid']} on {info['host']} (`{info['command']}`, since {info['started']})"
    except (OSError, ValueError, KeyError, TypeError):
        return "another process"


def _now() -> str:
    return time.strftime("%Y-%m-%d %H:%M:%S")


# --- claiming a folder -----------------------------------------------------------------------------------------


@dataclasses.dataclass
class Claim:
    """A folder held by one command: its lock, its marker, and whether the run continues a checkpoint."""

    folder: Path
    command: str
    marker: dict
    lock: Lock
    resume: bool = False
    notes: list[str] = dataclasses.field(default_factory=list)
    finished: bool = False  # asked to resume a run that had finished: nothing to do

    def record(self, path: Path) -> None:
        """Called before each write into the folder: the file joins the manifest first, so a kill leaves no
        unlisted file; a file there that no command of ours wrote is never replaced."""
        name = path.relative_to(self.folder.absolute()).as_posix()
        if name in (MARKER, LOCK) or name in self.marker["files"]:
            return
        if path.exists():
            raise ConfigError(f"{path}: not written by `{self.command}`; it would be replaced: move it away")
        self.marker["files"].append(name)
        _write_marker(self.folder, self.marker)

    def commit(self) -> None:
        """The new results are complete: the old ones set aside (if any) are deleted. Their folder is renamed
        first, so whatever fails or is killed from here on, no command ever takes them for results to put back
        over the new ones (`restore` keeps the new files when the folder is gone)."""
        previous = self.marker.get("previous")
        if previous:
            gone = self.folder / f"{COMMITTED}{os.getpid()}"
            os.replace(self.folder / previous["folder"], gone)
            self.marker.pop("previous")
            _write_marker(self.folder, self.marker)
            shutil.rmtree(gone, ignore_errors=True)

    def abandon(self) -> bool:
        """The new run failed: its files go and the old ones come back. Returns whether they did; where the
        file system refuses (a permission, a full disk), they wait set aside, as the marker says, for the next
        command on the folder."""
        if not self.marker.get("previous"):
            return False
        try:
            self.marker = restore(self.folder, self.marker)
        except OSError:
            return False
        return True


def restore(folder: Path, marker: dict) -> dict:
    """Undo an overwrite: delete the new run's files, move the old ones back from `.previous-PID/`, and return the
    old marker. Safe to repeat after a kill part-way. Without that folder, the overwrite was committed (or killed
    before it moved anything): the files in place are kept."""
    previous = marker["previous"]
    aside = folder / previous["folder"]
    if not aside.is_dir():
        files = list(dict.fromkeys(marker["files"] + [n for n in previous["files"] if (folder / n).exists()]))
        kept = {k: v for k, v in marker.items() if k != "previous"} | {"files": files}
        _write_marker(folder, kept)
        return kept
    for name in marker["files"]:
        (folder / name).unlink(missing_ok=True)
    for name in previous["files"]:
        if (aside / name).exists():
            os.replace(aside / name, folder / name)
    old = {**marker, "files": previous["files"]}
    old.pop("previous")
    _write_marker(folder, old)
    shutil.rmtree(aside, ignore_errors=True)
    return old


def set_aside(folder: Path, marker: dict) -> dict:
    """Move the manifest's files into `.previous-PID/`, the marker saying so first (so a kill at any point leaves
    a folder `restore` puts back). A move the file system refuses puts back those already moved, then raises."""
    present = [name for name in marker["files"] if (folder / name).exists()]
    if not present:
        return {**marker, "files": []}
    aside = f"{PREVIOUS}{os.getpid()}"
    marker = {**marker, "files": [], "previous": {"folder": aside, "files": present, "pid": os.getpid()}}
    _write_marker(folder, marker)
    try:
        for name in present:
            (folder / aside / name).parent.mkdir(parents=True, exist_ok=True)
            os.replace(folder / name, folder / aside / name)
    except OSError:
        with contextlib.suppress(OSError):  # else the marker says where they are, for the next command
            restore(folder, marker)
        raise
    return marker


def left_aside(folder: str | os.PathLike) -> str | None:
    """Where a failed overwrite of `folder` left the previous results, in words, when it could not put them back
    (the next command on the folder does); None when nothing waits."""
    try:
        marker = read_marker(Path(folder)) if Path(folder).is_dir() else None
    except ConfigError:
        return None
    if not marker or not marker.get("previous"):
        return None
    return (
        f"the previous results wait in {Path(folder) / marker['previous']['folder']}, and the next command on "
        f"{folder} puts them back"
    )


def results_in(folder: str | os.PathLike) -> list[str]:
    """The files of the folder's manifest that are there (none for a folder without a readable marker)."""
    try:
        marker = read_marker(Path(folder)) if Path(folder).is_dir() else None
    except ConfigError:
        return []
    return [name for name in (marker or {}).get("files", []) if (Path(folder) / name).exists()]


def _recover(folder: Path, marker: dict, notes: list[str]) -> dict:
    """What a killed command left: an overwrite's old files put back, its own stale temporary files removed."""
    if marker.get("previous"):
        pid = marker["previous"].get("pid", "?")
        marker = restore(folder, marker)
        notes.append(f"put back the results that an interrupted --overwrite (process {pid}) had set aside")
    for stale in stale_temporaries(folder):
        stale.unlink(missing_ok=True)
    for prefix in (PREVIOUS, COMMITTED):  # an overwrite killed after it finished (already committed)
        for aside in folder.glob(f"{prefix}*"):
            pid = aside.name[len(prefix) :]
            if aside.is_dir() and pid.isdigit() and not process_alive(int(pid)):
                shutil.rmtree(aside, ignore_errors=True)
    return marker


@contextlib.contextmanager
def hold(folder: Path, command: str, marker: dict | None) -> Iterator[Claim]:
    """Lock `folder`, put back what a killed command left, and watch every write into it; on leaving, the lock
    goes (whatever happened) and an overwrite is committed, or undone if the block raised."""
    folder.mkdir(parents=True, exist_ok=True)
    lock = Lock(folder)
    stale = lock.acquire(command)
    try:
        notes = [stale] if stale else []
        marker = read_marker(folder) or marker  # as it is now, under the lock
        fresh = marker is None
        marker = _recover(folder, marker or {"made_by": command, "version": 1, "files": []}, notes)
        if fresh:
            _write_marker(folder, marker)
        claim = Claim(folder, command, marker, lock, notes=notes)
        try:
            with watching(folder, claim.record):
                yield claim
        except BaseException:
            claim.abandon()
            raise
        claim.commit()
    finally:
        lock.release()


def check_folder(out: Path, command: str) -> dict | None:
    """The folder can be written (or made: else a PermissionError), and if it has a marker, it is `command`'s;
    returns the marker."""
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: exists and is not a folder")
    if out.is_symlink() and not out.exists():
        raise ConfigError(
            f"--out {out}: a symbolic link to {os.readlink(out)}, which does not exist; make that folder, or choose "
            "another --out"
        )
    require_writable(out)
    marker = read_marker(out) if out.is_dir() else None
    if marker is not None and marker["made_by"] != command:
        raise ConfigError(f"--out {out}: is the folder of `{marker['made_by']}`, not of `{command}`; choose another")
    return marker


def unmarked_collisions(out: Path, command: str) -> list[str]:
    """In a folder without a marker, the files `command` would write over (they are someone else's)."""
    if not out.is_dir():
        return []
    return sorted(p.name for p in out.iterdir() if reserved(command, p.name))


# --- the run command's folder ----------------------------------------------------------------------------------


def settle(folder: Path) -> list[str]:
    """Before reading a run folder (replay, compare, ablation): refuse one being written, and put back what an
    interrupted --overwrite set aside. Returns notes to print."""
    folder = Path(folder)
    marker = read_marker(folder) if folder.is_dir() else None
    lock = folder / LOCK
    if marker is None or not (marker.get("previous") or lock.exists()):
        return []
    with hold(folder, marker["made_by"], marker) as held:
        return held.notes
