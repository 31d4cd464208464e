"""Output folders: every writer owns what it writes (marker and manifest), --overwrite sets old results aside and puts
them back when the new run fails or is killed, a lock keeps two commands out of one folder, and no command writes a
path another owns. Nothing here compiles: the folders are made through the same code a run uses, with small files.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from mjx_khepera._src.cli.run import main as run_main
from mjx_khepera._src.config import ConfigError, to_dict
from mjx_khepera._src.experiment import load_experiment, outdir, run_folder
from mjx_khepera._src.files import TEMPORARY, clean, temporary_name, write_npz, write_text
from mjx_khepera._src.provenance import provenance

ROOT = Path(__file__).parents[2]
SMOKE = str(ROOT / "configs" / "smoke.yaml")
RUN = outdir.RUN


def old_run(folder: Path, names=("summary.json", "report.md", "config.json")) -> dict[str, bytes]:
    """A folder as a finished run leaves it (marker, manifest, files), with small made-up contents."""
    with outdir.hold(folder, RUN, None):
        for name in names:
            write_text(folder / name, f"old {name}\n")
    return {name: (folder / name).read_bytes() for name in names}


def one_error(err: str) -> str:
    lines = [line for line in err.splitlines() if line.startswith("error:")]
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def dead_pid() -> int:
    process = subprocess.Popen(["true"])
    process.wait()
    return process.pid


def test_the_marker_lists_every_file_written_before_it_is_written(tmp_path):
    seen = []
    with outdir.hold(tmp_path, RUN, None) as held:
        write_text(tmp_path / "a.txt", "a")
        seen.append(list(held.marker["files"]))
        write_text(tmp_path / "sub" / "b.txt", "b")
    marker = outdir.read_marker(tmp_path)
    assert marker["made_by"] == RUN and marker["files"] == ["a.txt", "sub/b.txt"] and seen == [["a.txt"]]
    assert not (tmp_path / outdir.LOCK).exists(), "the lock goes with the command"


def test_overwrite_sets_aside_then_deletes_only_manifest_files_once_finished(tmp_path):
    old = old_run(tmp_path)
    (tmp_path / "mine.md").write_text("the user's notes")
    with outdir.hold(tmp_path, RUN, outdir.read_marker(tmp_path)) as held:
        held.marker = outdir.set_aside(tmp_path, held.marker)
        aside = tmp_path / held.marker["previous"]["folder"]
        assert sorted(p.name for p in aside.iterdir()) == sorted(old)  # moved, not deleted, while the run runs
        write_text(tmp_path / "summary.json", "new")
    assert (tmp_path / "summary.json").read_text() == "new" and not aside.exists()
    assert not (tmp_path / "report.md").exists() and (tmp_path / "mine.md").read_text() == "the user's notes"
    assert outdir.read_marker(tmp_path)["files"] == ["summary.json"]


def test_a_failing_overwrite_puts_the_old_results_back(tmp_path):
    old = old_run(tmp_path)
    with pytest.raises(RuntimeError), outdir.hold(tmp_path, RUN, outdir.read_marker(tmp_path)) as held:
        held.marker = outdir.set_aside(tmp_path, held.marker)
        write_text(tmp_path / "summary.json", "new, half done")
        write_text(tmp_path / "partial.png", "new")
        raise RuntimeError("the new run crashed")
    assert {name: (tmp_path / name).read_bytes() for name in old} == old
    assert not (tmp_path / "partial.png").exists() and not list(tmp_path.glob(".previous-*"))
    assert sorted(outdir.read_marker(tmp_path)["files"]) == sorted(old)


def test_a_folder_without_the_marker_is_never_emptied(tmp_path, capsys):
    user = {"report.md": b"mine", "config.json": b'{"mine": 1}', ".notes.tmp": b"draft"}
    for name, content in user.items():
        (tmp_path / name).write_bytes(content)
    code = run_main(["--config", SMOKE, "--out", str(tmp_path), "--overwrite", "--no-cache"])
    line = one_error(capsys.readouterr().err)
    assert code == 2 and "never replaced or removed" in line and "config.json, report.md" in line
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == user


def test_only_this_toolkits_own_stale_temporary_files_are_removed(tmp_path):
    (tmp_path / ".draft.tmp").write_text("the user's")
    ours_dead = tmp_path / f".summary.json.{dead_pid()}-abcdef.tmp.json"
    ours_alive = temporary_name(tmp_path / "report.md")  # this process's: still being written
    for path in (ours_dead, ours_alive):
        path.write_text("half")
    assert TEMPORARY.match(ours_alive.name)
    with outdir.hold(tmp_path, RUN, None):
        pass
    assert (tmp_path / ".draft.tmp").exists() and ours_alive.exists() and not ours_dead.exists()


@pytest.mark.parametrize(
    "command, argv",
    [
        ("compare", ["RUN", "--out", "RUN/summary.md"]),
        ("ablation", ["RUN", "--out", "RUN/report.md"]),
        ("sanity", ["--out", "RUN/summary.json", "--episodes", "1"]),
        ("replay", ["RUN", "--out", "RUN"]),
    ],
)
def test_no_command_writes_what_another_owns(command, argv, tmp_path, capsys):
    run = tmp_path / "run"
    old = old_run(run, ("summary.json", "report.md", "config.json", "genomes.npz"))
    module = __import__(f"mjx_khepera._src.cli.{command}", fromlist=["main"])
    code = module.main([a.replace("RUN", str(run)) for a in argv])
    line = one_error(capsys.readouterr().err)
    assert code == 2 and "python -m mjx_khepera.run" in line and str(run) in line, line
    assert {name: (run / name).read_bytes() for name in old} == old


def test_bench_refuses_a_run_folders_files(tmp_path, capsys):
    from mjx_khepera._src.cli.benchmark import main as bench_main

    old_run(tmp_path)
    with pytest.raises(SystemExit) as stop:
        bench_main(["--quick", "--out", str(tmp_path / "summary.json")])
    assert stop.value.code == 2 and "python -m mjx_khepera.run" in capsys.readouterr().err


def test_the_lock_names_its_holder_and_a_stale_one_is_named_and_taken_over(tmp_path, capsys):
    holder = subprocess.Popen(
        [sys.executable, "-c", HOLD_LOCK, str(tmp_path)], stdout=subprocess.PIPE, text=True, cwd=ROOT
    )
    assert holder.stdout.readline().strip() == "locked"
    code = run_main(["--config", SMOKE, "--out", str(tmp_path), "--no-cache"])
    line = one_error(capsys.readouterr().err)
    assert code == 2 and f"in use by process {holder.pid}" in line
    os.kill(holder.pid, signal.SIGKILL)  # a crash: the kernel drops the flock, the lock file stays
    holder.wait()
    assert (tmp_path / outdir.LOCK).exists()
    with outdir.hold(tmp_path, RUN, outdir.read_marker(tmp_path)) as held:
        assert any(f"stale lock of process {holder.pid}" in note for note in held.notes)


# Another process holding a folder's lock as outdir.Lock does (flock, then who it is), without importing JAX.
HOLD_LOCK = """
import fcntl, json, os, sys, time
fd = os.open(os.path.join(sys.argv[1], ".mjx_khepera.lock"), os.O_RDWR | os.O_CREAT)
fcntl.flock(fd, fcntl.LOCK_EX)
info = {"pid": os.getpid(), "host": "here", "command": "python -m mjx_khepera.run", "started": "now"}
os.write(fd, json.dumps(info).encode())
print("locked", flush=True)
time.sleep(120)
"""


def test_kill_9_during_overwrite_leaves_the_old_results_and_the_next_command_restores_them(tmp_path, capsys):
    out = tmp_path / "run"
    old = old_run(out)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    argv = [sys.executable, "-m", "mjx_khepera.run", "--config", SMOKE, "--out", str(out), "--overwrite"]
    process = subprocess.Popen([*argv, "--quiet", "--no-cache"], env=env, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while not (out / "config.json").exists() or (out / "config.json").read_bytes() == old["config.json"]:
        assert process.poll() is None and time.monotonic() < deadline, "the run ended before it wrote its config"
        time.sleep(0.02)
    os.kill(process.pid, signal.SIGKILL)  # the new run had set the old results aside and begun
    process.wait()
    (aside,) = out.glob(".previous-*")
    assert {name: (aside / name).read_bytes() for name in old} == old, "restorable: every old file kept"
    code = run_main(["--config", SMOKE, "--out", str(out), "--no-cache"])
    err = capsys.readouterr().err
    assert "put back the results that an interrupted --overwrite" in err
    assert code == 2 and "--overwrite" in one_error(err)  # the folder holds the old finished run again
    assert {name: (out / name).read_bytes() for name in old} == old and not list(out.glob(".previous-*"))


def _interrupted_before_a_checkpoint(out: Path, cfg) -> None:
    """A folder as a run killed before its first checkpoint leaves it: marker, config.json."""
    with outdir.hold(out, RUN, None):
        write_text(out / "config.json", json.dumps(to_dict(cfg)))


def test_resume_and_a_fresh_run_agree_on_a_run_killed_before_its_first_checkpoint(tmp_path, capsys):
    cfg = load_experiment(SMOKE)
    _interrupted_before_a_checkpoint(tmp_path, cfg)
    with run_folder.claim(tmp_path, cfg, resume=True, overwrite=False) as held:
        assert held.resume is False  # nothing to continue: it starts at generation 0
    assert "starting from generation 0" in capsys.readouterr().err
    with run_folder.claim(tmp_path, cfg, resume=False, overwrite=False) as held:
        assert held.resume is False


def test_a_run_with_a_checkpoint_names_the_one_command_that_continues_it(tmp_path, capsys):
    cfg = load_experiment(SMOKE)
    _interrupted_before_a_checkpoint(tmp_path, cfg)
    with outdir.hold(tmp_path, RUN, outdir.read_marker(tmp_path)):
        record = {"format": 2, "config": clean(to_dict(cfg)), **provenance()}  # the run that wrote it
        arrays = {"generation": np.array([3, 3]), "record": np.frombuffer(json.dumps(record).encode(), np.uint8)}
        write_npz(tmp_path / "checkpoint.npz", arrays)  # what the folder's checks read
    code = run_main(["--config", SMOKE, "--out", str(tmp_path), "--no-cache"])
    line = one_error(capsys.readouterr().err)
    assert code == 2 and "interrupted run (checkpoint at generation 3)" in line
    assert f"run: mjx-khepera run --config {SMOKE} --out {tmp_path} --no-cache --resume" in line
    with run_folder.claim(tmp_path, cfg, resume=True, overwrite=False) as held:
        assert held.resume is True


def test_resume_in_a_folder_with_no_run_says_to_start_one(tmp_path, capsys):
    code = run_main(["--config", SMOKE, "--out", str(tmp_path / "new"), "--resume", "--no-cache"])
    line = one_error(capsys.readouterr().err)
    assert code == 2 and "holds no run to continue" in line and line.endswith(f"--out {tmp_path / 'new'} --no-cache")
    assert not (tmp_path / "new").exists()


def test_a_corrupt_marker_is_one_line(tmp_path):
    (tmp_path / outdir.MARKER).write_text("{")
    with pytest.raises(ConfigError, match="marker is corrupt"):
        outdir.read_marker(tmp_path)
    (tmp_path / outdir.MARKER).write_text(json.dumps({"made_by": RUN, "files": [], "previous": "x"}))
    with pytest.raises(ConfigError, match="marker is corrupt"):
        outdir.read_marker(tmp_path)


@pytest.mark.parametrize("name", ["../victim.txt", "/etc/passwd", "a/../../b"])
def test_a_marker_naming_a_file_outside_its_folder_is_refused_and_nothing_moves(tmp_path, capsys, name):
    out, victim = tmp_path / "run", tmp_path / "victim.txt"
    old_run(out)
    victim.write_text("not the run's")
    marker = json.loads((out / outdir.MARKER).read_text())
    (out / outdir.MARKER).write_text(json.dumps(marker | {"files": [*marker["files"], name]}))
    code = run_main(["--config", SMOKE, "--out", str(out), "--overwrite", "--no-cache"])
    line = one_error(capsys.readouterr().err)
    assert code == 2 and "outside the folder" in line and name in line, line
    assert victim.read_text() == "not the run's" and (out / "summary.json").read_text() == "old summary.json\n"


def test_a_full_disk_is_one_line(tmp_path, capsys):
    disk = tmp_path / "disk"
    disk.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(disk)], capture_output=True).returncode:
        pytest.skip("a small file system needs mount (root)")
    try:
        (disk / "filler").write_bytes(b"x" * 60_000)
        with pytest.raises(OSError):  # the disk is full: the next page cannot be had
            (disk / "more").write_bytes(b"x" * 8192)
        code = run_main(["--config", SMOKE, "--out", str(disk / "run"), "--no-cache"])
        line = one_error(capsys.readouterr().err)
        assert code == 1 and "No space left on device" in line and "the disk is full" in line, line
    finally:
        subprocess.run(["umount", str(disk)], check=True)


def test_replay_replaces_only_its_own_earlier_replay_and_only_when_asked(tmp_path, capsys):
    from mjx_khepera._src.cli.replay import main as replay_main
    from mjx_khepera._src.experiment.outdir import REPLAY

    run = tmp_path / "run"
    old_run(run, ("summary.json", "config.json", "genomes.npz"))
    earlier = run / "replay"
    with outdir.hold(earlier, REPLAY, None):
        write_text(earlier / "replay.json", "{}")
    assert replay_main([str(run)]) == 2
    assert "holds a replay already; pass --overwrite" in one_error(capsys.readouterr().err)
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.md").write_text("mine")
    assert replay_main([str(run), "--out", str(other), "--overwrite"]) == 2
    assert "not a replay's folder" in one_error(capsys.readouterr().err)
    assert (earlier / "replay.json").read_text() == "{}" and (other / "notes.md").read_text() == "mine"


@contextlib.contextmanager
def immutable(path: Path):
    """`path` made immutable (chattr +i: root, on a file system that has it) until the block has left, its
    exception handled; skips where that cannot be (chmod stops no root)."""

    def freeze() -> None:
        if subprocess.run(["chattr", "+i", str(path)], capture_output=True).returncode:
            pytest.skip("an immutable file needs chattr +i (root, ext4 or tmpfs)")

    try:
        yield freeze
    finally:
        subprocess.run(["chattr", "-i", str(path)], capture_output=True)


def test_an_overwrite_the_file_system_refuses_puts_every_file_back_before_it_says_so(tmp_path, capsys):
    out = tmp_path / "run"
    old = old_run(out, ("config.json", "report.md", "summary.json"))  # the last one refuses to move
    with immutable(out / "summary.json") as freeze:
        freeze()
        code = run_main(["--config", SMOKE, "--out", str(out), "--overwrite", "--no-cache"])
        line = one_error(capsys.readouterr().err)
    assert code == 1 and f"{out / 'summary.json'}: Operation not permitted" in line, line
    assert line.endswith(f"{out} holds what it held before; replace it again with: mjx-khepera run "
                         f"--config {SMOKE} --out {out} --no-cache --overwrite")  # fmt: skip
    assert {name: (out / name).read_bytes() for name in old} == old and not list(out.glob(".previous-*"))
    assert sorted(outdir.read_marker(out)["files"]) == sorted(old) and not (out / outdir.LOCK).exists()


def test_a_restore_the_file_system_refuses_says_where_the_results_wait_and_the_next_command_restores(tmp_path):
    old = old_run(tmp_path)
    with immutable(tmp_path) as freeze, pytest.raises(RuntimeError):
        with outdir.hold(tmp_path, RUN, outdir.read_marker(tmp_path)) as held:
            held.marker = outdir.set_aside(tmp_path, held.marker)
            write_text(tmp_path / "summary.json", "new, half done")
            freeze()  # nothing can move back now
            raise RuntimeError("the new run failed")
    (aside,) = tmp_path.glob(".previous-*")
    assert outdir.left_aside(tmp_path) == f"the previous results wait in {aside}, and the next command on {tmp_path} "\
        "puts them back"  # fmt: skip
    with outdir.hold(tmp_path, RUN, outdir.read_marker(tmp_path)) as held:
        assert any("put back the results" in note for note in held.notes)
    assert {name: (tmp_path / name).read_bytes() for name in old} == old and outdir.left_aside(tmp_path) is None


def test_a_committed_overwrite_is_never_undone_even_if_its_marker_says_otherwise(tmp_path):
    old_run(tmp_path)
    marker = outdir.set_aside(tmp_path, outdir.read_marker(tmp_path))
    write_text(tmp_path / "summary.json", "new")
    marker["files"] = ["summary.json"]
    (aside,) = tmp_path.glob(".previous-*")
    aside.rename(tmp_path / f"{outdir.COMMITTED}{dead_pid()}")  # committed, then killed before the marker
    with outdir.hold(tmp_path, RUN, marker):
        pass
    assert (tmp_path / "summary.json").read_text() == "new" and not list(tmp_path.glob(".committed-*"))


KILLED_REPLAY = """
import os, signal, sys
from pathlib import Path
from mjx_khepera._src.experiment import outdir
from mjx_khepera._src.files import write_text
out = Path(sys.argv[1])
with outdir.hold(out, "python -m mjx_khepera.replay", outdir.read_marker(out)) as held:
    held.marker = outdir.set_aside(out, held.marker)
    write_text(out / "replay.json", "new, half done")
    os.kill(os.getpid(), signal.SIGKILL)
"""


def test_a_replay_killed_during_overwrite_is_put_back_by_the_next_replay(tmp_path, capsys):
    from mjx_khepera._src.cli.replay import main as replay_main
    from mjx_khepera._src.experiment.outdir import REPLAY

    run = tmp_path / "run"
    old_run(run, ("summary.json", "config.json", "genomes.npz"))
    earlier = run / "replay"
    with outdir.hold(earlier, REPLAY, None):
        write_text(earlier / "replay.json", "old")
    killed = subprocess.run([sys.executable, "-c", KILLED_REPLAY, str(earlier)], cwd=ROOT, capture_output=True)
    assert killed.returncode == -signal.SIGKILL and list(earlier.glob(".previous-*"))
    assert replay_main([str(run)]) == 2
    err = capsys.readouterr().err
    assert "put back the results that an interrupted --overwrite" in err
    assert "holds a replay already; pass --overwrite" in one_error(err)
    assert (earlier / "replay.json").read_text() == "old" and not list(earlier.glob(".previous-*"))


def test_replay_of_a_run_being_written_names_its_writer(tmp_path, capsys):
    from mjx_khepera._src.cli.replay import main as replay_main

    run = tmp_path / "run"
    old_run(run, ("config.json",))  # an --overwrite in progress: its results set aside, summary.json not yet written
    holder = subprocess.Popen([sys.executable, "-c", HOLD_LOCK, str(run)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        assert replay_main([str(run)]) == 2
        assert f"is in use by process {holder.pid}" in one_error(capsys.readouterr().err)
    finally:
        holder.kill()
        holder.wait()


def test_every_command_stops_on_sigterm_as_on_ctrl_c(tmp_path, capsys):
    """compare, ablation, heldout, replay and sanity run inside one_line_faults: SIGTERM is one line and 143, the
    folder's lock released (as Ctrl-C's 130), and the process's handlers come back."""
    from mjx_khepera._src.cli.summaries import one_line_faults

    def held_then(signum):
        with outdir.hold(tmp_path, RUN, None):
            signal.raise_signal(signum)
        return 0

    for signum, code, words in ((signal.SIGTERM, 143, "stopped by SIGTERM"), (signal.SIGINT, 130, "interrupted")):
        assert one_line_faults(lambda signum=signum: held_then(signum), "nothing more was written") == code
        assert capsys.readouterr().err == f"{words}: nothing more was written\n"
        assert not (tmp_path / outdir.LOCK).exists()
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL


def test_a_replay_holds_the_run_folder_for_its_whole_life(tmp_path, capsys, monkeypatch):
    """While a replay runs, its run's folder is locked (an --overwrite of it waits its turn); afterwards it is
    free again."""
    from mjx_khepera._src.cli import replay

    run = tmp_path / "run"
    old_run(run, ("summary.json", "config.json", "genomes.npz"))
    seen = []

    def replaying(run_folder, out, gif, frames, progress, replayed, loaded):
        with pytest.raises(ConfigError, match="is in use by"):
            outdir.Lock(run_folder).acquire("python -m mjx_khepera.run")
        seen.append(run_folder)
        return []

    monkeypatch.setattr(replay, "_load", lambda run_folder: None)  # its files are stand-ins
    monkeypatch.setattr(replay, "_replay", replaying)
    assert replay.main([str(run), "--quiet"]) == 0 and seen == [run]
    lock = outdir.Lock(run)
    assert lock.acquire("python -m mjx_khepera.run") is None
    lock.release()


def test_replay_json_names_the_run_it_replayed(tmp_path):
    import hashlib

    from mjx_khepera._src.reporting.result_files import read_summary, run_identity, write_results

    old_run(tmp_path / "run", ("summary.json",))
    identity = run_identity(tmp_path / "run")
    assert identity["summary_sha256"] == hashlib.sha256((tmp_path / "run" / "summary.json").read_bytes()).hexdigest()
    results = read_summary(ROOT / "results" / "ablation" / "phototaxis_control_32ms").results
    write_results(tmp_path / "replay.json", results, identity)
    assert json.loads((tmp_path / "replay.json").read_text())["replayed"] == identity


def test_an_overwrite_sets_aside_the_old_runs_replay(tmp_path, capsys):
    from mjx_khepera._src.experiment.outdir import REPLAY

    out = tmp_path / "run"
    old_run(out, ("summary.json", "config.json", "genomes.npz"))
    with outdir.hold(out / "replay", REPLAY, None):
        write_text(out / "replay" / "replay.json", "the old run's")
    argv = ["--config", SMOKE, "--out", str(out), "--quiet", "--overwrite", "--set", "optimiser.generations=1"]
    assert run_main(argv) == 0
    err = capsys.readouterr().err
    assert not (out / "replay").exists() and "did not write" not in err, err
    assert (out / "summary.json").read_text() != "old summary.json\n"


def test_a_run_given_twice_to_a_table_is_refused(capsys):
    from mjx_khepera._src.cli.compare import main as compare_main

    run = str(ROOT / "results" / "ablation" / "phototaxis_control_32ms")
    assert compare_main([run, run + "/"]) == 2
    assert "given twice; each run is a row once" in one_error(capsys.readouterr().err)


def test_a_truncated_genomes_file_is_one_line_for_the_landscape(tmp_path):
    from mjx_khepera._src.experiment.landscape import evolved

    (tmp_path / "genomes.npz").write_bytes(b"PK\x03\x04 cut short")
    with pytest.raises(ConfigError, match=r"genomes.npz: corrupt or incomplete \(BadZipFile\)"):
        evolved([tmp_path], "fittest")


def test_a_table_and_its_json_are_replaced_together_on_a_full_disk(tmp_path, capsys):
    """Room for the Markdown but not its JSON: neither is written (a table never stands beside a missing or older
    JSON), and the line names the file that did not fit."""
    from mjx_khepera._src.cli.compare import main as compare_main

    disk = tmp_path / "disk"
    disk.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(disk)], capture_output=True).returncode:
        pytest.skip("a small file system needs mount (root)")
    try:
        (disk / "filler").write_bytes(b"x" * (60 * 1024))  # one 4 KiB page left: the Markdown's
        code = compare_main([str(ROOT / "results" / "phototaxis"), "--out", str(disk / "table.md")])
        line = one_error(capsys.readouterr().err)
        assert code == 1 and "No space left on device" in line and "table.json" in line, line
        assert sorted(p.name for p in disk.iterdir()) == ["filler"]
    finally:
        subprocess.run(["umount", str(disk)], check=True)
