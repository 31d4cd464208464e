"""Every file the toolkit writes, written one way: atomically (a temporary file beside the target, then a rename),
with ordinary permissions, and no temporary file left behind on failure. JSON has no NaN: `clean` turns NaN and
inf into null, numpy scalars into Python numbers.

Temporary names are unique per process and call (`.NAME.PID-HEX.tmp.SUFFIX`), so two processes writing into one
folder never share one, and only this toolkit's own leftovers are ever removed (`stale_temporaries`). A folder can
be watched (`watching`): every write into it is announced before it happens, which is how a run folder keeps the
manifest of the files it owns (mjx_khepera._src.experiment.outdir). A write that fails says which file it was writing.
"""

from __future__ import annotations

import contextlib
import csv
import errno
import io
import json
import math
import os
import re
import secrets
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

TEMPORARY = re.compile(r"^\.(?P<name>.+)\.(?P<pid>\d+)-[0-9a-f]{6}\.tmp(\.[A-Za-z0-9]+)?$")
_WATCHERS: list[tuple[Path, Callable[[Path], None]]] = []


def temporary_name(path: Path) -> Path:
    """A hidden name beside `path`, unique to this process and call, ending in path's suffix (so writers that
    pick a format by extension, like Pillow's GIF writer, still can)."""
    return path.with_name(f".{path.name}.{os.getpid()}-{secrets.token_hex(3)}.tmp{path.suffix}")


def stale_temporaries(folder: Path) -> list[Path]:
    """The temporary files this toolkit left in `folder` from processes that no longer run (killed mid-write).
    Files of any other name, `.draft.tmp` included, are never listed."""
    found = []
    for path in Path(folder).glob(".*.tmp*"):
        match = TEMPORARY.match(path.name)
        if match and not process_alive(int(match["pid"])):
            found.append(path)
    return found


def process_alive(pid: int) -> bool:
    """Whether a process with this id runs on this machine (signal 0 only checks)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # it runs, under another user
        return True
    return True


@contextlib.contextmanager
def watching(folder: Path, before_write: Callable[[Path], None]) -> Iterator[None]:
    """Within the block, every file written (by this module) under `folder` first calls before_write(path)."""
    entry = (Path(folder).absolute(), before_write)
    _WATCHERS.append(entry)
    try:
        yield
    finally:
        _WATCHERS.remove(entry)


def _announce(path: Path) -> None:
    target = path.absolute()
    for folder, before_write in list(_WATCHERS):
        if target.is_relative_to(folder):
            before_write(target)


def atomic(path: str | os.PathLike, write: Callable[[Path], None]) -> Path:
    """`write(tmp)` writes the file's content to a temporary path, which then replaces `path` in one rename. An
    OSError names `path` (a full disk, a missing permission)."""
    return atomic_together([(Path(path), write)])[0]


def atomic_together(files: list[tuple[Path, Callable[[Path], None]]]) -> list[Path]:
    """`atomic` for several files that belong together: every one is written in full to its temporary path
    before any replaces its target, so a failed write (a full disk) leaves every target as it was. An OSError
    names the file it was writing."""
    temporaries = []
    try:
        for path, write in files:
            _announce(path)
            temporaries.append(temporary_name(path))
            try:
                path.parent.mkdir(parents=True, exist_ok=True)
                write(temporaries[-1])
            except OSError as error:
                raise OSError(error.errno, error.strerror or str(error), str(path)) from None
        for (path, _), tmp in zip(files, temporaries):
            try:
                os.replace(tmp, path)
            except OSError as error:
                raise OSError(error.errno, error.strerror or str(error), str(path)) from None
    finally:
        for tmp in temporaries:
            tmp.unlink(missing_ok=True)
    return [path for path, _ in files]


def unwritable_ancestor(folder: str | os.PathLike) -> Path | None:
    """The nearest existing ancestor of `folder` (itself included) in which nothing can be created, or None when
    `folder` can be made and written. Probed by creating and removing a folder, since os.access says yes to root
    even where the file system says no (/proc); nothing is left behind."""
    folder = Path(folder).absolute()
    existing = next(p for p in (folder, *folder.parents) if p.exists())
    if not existing.is_dir():
        return existing
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".probe-", dir=existing))
    except OSError:
        return existing
    return None


def require_writable(folder: str | os.PathLike) -> None:
    """A PermissionError naming the nearest ancestor of `folder` in which nothing can be created (a read-only or
    foreign folder: a file-system fault, said as `describe` says one), a NotADirectoryError where that ancestor is
    a file, else nothing."""
    blocked = unwritable_ancestor(folder)
    if blocked is not None and not blocked.is_dir():  # a file where a folder must be
        raise NotADirectoryError(errno.ENOTDIR, "is a file, where a folder would have to be", str(blocked))
    if blocked is not None:
        raise PermissionError(errno.EACCES, "nothing can be written here", str(blocked))


def write_text(path: str | os.PathLike, text: str) -> Path:
    return atomic(Path(path), lambda tmp: tmp.write_text(text, encoding="utf-8"))


def clean(value):
    """Plain JSON data: numpy scalars to Python, NaN and inf to None."""
    if isinstance(value, dict):
        return {str(k): clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [clean(v) for v in value]
    if isinstance(value, np.ndarray):
        return clean(value.tolist())
    if isinstance(value, (np.floating, float)):
        return None if not math.isfinite(float(value)) else float(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def write_csv(path: str | os.PathLike, rows: list[dict]) -> Path:
    """Rows of one set of keys as CSV (a header, then a line a row; None as an empty cell; a float that a float32
    holds exactly, as the device's values are, in float32's shortest digits, which read back to the same float32)."""
    buffer = io.StringIO()
    if rows:
        writer = csv.DictWriter(buffer, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows([{k: _cell(v) for k, v in r.items()} for r in rows])
    return write_text(path, buffer.getvalue())


def _cell(value):
    if value is None:
        return ""
    if isinstance(value, float) and math.isfinite(value) and float(np.float32(value)) == value:
        return str(np.float32(value))
    return value


def write_json(path: str | os.PathLike, data, compact: bool = False) -> Path:
    """JSON without NaN; `compact` (no indentation) for data files read by tools, which are much the larger."""
    return write_text(path, _json_text(data, compact))


def _json_text(data, compact: bool) -> str:
    return json.dumps(clean(data), allow_nan=False, **({"separators": (",", ":")} if compact else {"indent": 1})) + "\n"


def write_table(path: str | os.PathLike, text: str, data) -> tuple[Path, Path]:
    """A table's Markdown at `path` and its data as compact JSON beside it (same name, .json), replaced together
    (`atomic_together`): a full disk leaves the old pair (or none) whole, never a new Markdown beside an old or
    missing JSON."""
    contents = ((Path(path), text), (Path(path).with_suffix(".json"), _json_text(data, compact=True)))
    return tuple(atomic_together([(target, lambda tmp, c=content: tmp.write_text(c, encoding="utf-8"))
                                  for target, content in contents]))  # fmt: skip


# The largest JSON file this toolkit reads back: its largest, a 100-variant sweep's summary.json, is a few MB.
MAX_JSON_BYTES = 64 * 2**20


class UnreadableFile(ValueError):
    """A file read back that is refused before or beside parsing (`load_json`, `open_npz`): its message says why."""


def load_json(path: str | os.PathLike) -> object:
    """A JSON file read as untrusted input: ValueError for one that is not UTF-8 or not JSON, `UnreadableFile` for
    one that is not a regular file, is larger than MAX_JSON_BYTES (checked before a byte is read) or is nested
    deeper than Python's parser goes; OSError as reading raises it."""
    path = Path(path)
    if special_file(path):
        raise UnreadableFile(f"is {special_file(path)}, not a file")
    size = path.stat().st_size
    if size > MAX_JSON_BYTES:
        raise UnreadableFile(f"{size:,} bytes, more than the {MAX_JSON_BYTES:,} of any JSON file this toolkit writes")
    return parse_json(path.read_text(encoding="utf-8"))


def parse_json(text: str | bytes) -> object:
    """json.loads, a document nested too deeply for the parser refused like a malformed one (`UnreadableFile`)."""
    try:
        return json.loads(text)
    except RecursionError:
        raise UnreadableFile("nested too deeply to be a file this toolkit wrote") from None


def json_fault(error: ValueError) -> str:
    """The words for a JSON file that could not be read: `UnreadableFile`'s own, else "not valid JSON"."""
    return str(error) if isinstance(error, UnreadableFile) else "not valid JSON (corrupt or cut short)"


# The most the arrays of an .npz read back may unpack to: a run's genomes or checkpoint at the largest population
# (environment.MAX_MEMBERS, 10^6 members of a few hundred float32 values each) stays under 2 GiB.
MAX_NPZ_BYTES = 4 * 2**30


def open_npz(path: str | os.PathLike):
    """`np.load` of an .npz read as untrusted input: a regular file whose arrays, as their headers declare them, are
    plain numbers (never pickled objects) and unpack to at most MAX_NPZ_BYTES, checked before any array is read (a
    small file can declare terabytes); `UnreadableFile` says what is wrong. Use it as np.load: `with open_npz(p)
    as f`. Other faults (a cut-short archive, a bad CRC) raise as np.load raises them."""
    import zipfile  # noqa: PLC0415

    path = Path(path)
    if special_file(path):
        raise UnreadableFile(f"is {special_file(path)}, not a file")
    declared = 0
    with zipfile.ZipFile(path) as archive:
        for info in archive.infolist():
            with archive.open(info) as member:
                shape, dtype = _npy_header(member, info.filename)
            if dtype.hasobject:
                raise UnreadableFile(f"{info.filename} holds Python objects, which this toolkit never writes")
            declared += math.prod(shape) * dtype.itemsize
            if declared > MAX_NPZ_BYTES:
                raise UnreadableFile(f"its arrays declare {declared:,} bytes or more, beyond the {MAX_NPZ_BYTES:,} of "
                                     "any this toolkit writes")  # fmt: skip
    return np.load(path, allow_pickle=False)


def _npy_header(member, name: str) -> tuple[tuple[int, ...], np.dtype]:
    """An .npy member's shape and dtype, from its header alone."""
    readers = {(1, 0): np.lib.format.read_array_header_1_0, (2, 0): np.lib.format.read_array_header_2_0}
    version = np.lib.format.read_magic(member)
    if version not in readers:
        raise UnreadableFile(f"{name}: .npy format {version}, which this toolkit does not write")
    shape, _, dtype = readers[version](member)
    return shape, dtype


def npz_fault(error: Exception) -> str:
    """The words for an .npz that could not be read: `UnreadableFile`'s own, else "corrupt or incomplete"."""
    return str(error) if isinstance(error, UnreadableFile) else f"corrupt or incomplete ({type(error).__name__})"


def write_npz(path: str | os.PathLike, arrays: dict, compressed: bool = False) -> Path:
    """Arrays as .npz; `compressed` deflates them (about a third smaller for a run's genomes: worth it for a file
    that is kept, not for a checkpoint rewritten every few generations)."""
    savez = np.savez_compressed if compressed else np.savez

    def save(tmp: Path) -> None:
        with open(tmp, "wb") as f:  # a file object: np.savez would add ".npz" to the temporary name
            savez(f, **arrays)

    return atomic(Path(path), save)


def write_png(path: str | os.PathLike, fig, dpi: int = 120) -> Path:
    """A matplotlib figure as a PNG."""
    return atomic(Path(path), lambda tmp: fig.savefig(tmp, dpi=dpi, format="png"))


def describe(error: OSError) -> str:
    """One line for a file-system fault: the file, what went wrong, and what usually fixes it."""
    where = f"{error.filename}: " if error.filename else ""
    hint = {
        errno.ENOSPC: " (the disk is full: free some space, or choose another --out)",
        errno.EDQUOT: " (the disk quota is used up: free some space, or choose another --out)",
        errno.EACCES: " (no permission: choose another --out)",
        errno.EPERM: " (no permission: choose another --out)",
        errno.EROFS: " (a read-only file system: choose another --out)",
    }
    return f"{where}{error.strerror or error}{hint.get(error.errno, '')}"


def special_file(path: str | os.PathLike) -> str | None:
    """What `path` is where it exists but is neither a regular file nor a folder ("a device", "a FIFO", "a
    socket"), else None: such a file is refused by name, not read (a device reads forever)."""
    import stat  # noqa: PLC0415

    try:
        mode = os.stat(path).st_mode
    except OSError:
        return None
    kinds = ((stat.S_ISCHR, "a device"), (stat.S_ISBLK, "a device"), (stat.S_ISFIFO, "a FIFO"),
             (stat.S_ISSOCK, "a socket"))  # fmt: skip
    return next((words for test, words in kinds if test(mode)), None)


def stays_inside(name: object) -> bool:
    """A plain relative path that stays in the folder it is read against: no absolute path, no "..", not empty."""
    return isinstance(name, str) and bool(name) and not Path(name).is_absolute() and ".." not in Path(name).parts
