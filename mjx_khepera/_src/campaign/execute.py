"""Running a campaign: its steps in order, each one command in a process of its own, the state in campaign.json.

- A finished step (done, or a run its validity checks reject) is skipped; one whose definition changed since is
  reported "stale" and left alone (its folder is never replaced unasked).
- An interrupted run step continues from its checkpoint (`run --resume`); other steps start again, replacing
  their own partial output.
- A failed step is reported and the rest go on; a step that reads a step not finished waits for the next call.
- Ctrl-C, SIGTERM, `--time-limit` or the end of the campaign's process (kill -9 included: the step's process is
  told by the kernel) stop the step in hand the way Ctrl-C stops a run: the generation in hand finishes and a
  checkpoint is written. The next call with the same file and folder picks up at that step and generation.
"""

from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import datetime
import os
import shutil
import signal
import subprocess
import sys
import tarfile
import threading
import time
from collections.abc import Iterator
from pathlib import Path

from mjx_khepera._src.campaign.plan import TABLES, Campaign, Step
from mjx_khepera._src.campaign.state import (
    Attempt,
    Call,
    CampaignState,
    StepRecord,
    state_from_json,
    state_json,
)
from mjx_khepera._src.config import ConfigError
from mjx_khepera._src.files import load_json, process_alive, write_json, write_text
from mjx_khepera._src.provenance import git_commit, model_code
from mjx_khepera._src.reporting.result_files import read_summary

STATE, SUMMARY, LOCK, LOGS, CACHES = "campaign.json", "campaign.md", ".campaign.lock", "logs", ".caches"
FINISHED = ("done", "invalid")  # a finished step is never run again
ARCHIVE_LIMIT = 16 * 2**20  # bytes: an archive must travel (one file back from a lent machine)
LEFT_OUT = (".png", ".gif")  # the tables and `replay` rebuild them
GRACE_S = 600.0  # how long a stopped step may take to finish its generation and checkpoint


@dataclasses.dataclass
class Stop:
    """Why the campaign stops early, once it must (a signal's name or "time limit"), and the step's process to
    tell: each stop reaches it as a SIGINT (the first: finish the generation and checkpoint; a second: stop now)."""

    reason: str | None = None
    child: subprocess.Popen | None = None

    def request(self, reason: str) -> None:
        first = self.reason is None
        self.reason = self.reason or reason
        if first:
            print(f"\n{reason}: stopping the step in hand at its next checkpoint (again to stop at once)",
                  file=sys.stderr, flush=True)  # fmt: skip
        if self.child is not None and self.child.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                self.child.send_signal(signal.SIGINT)


def now() -> str:
    return datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")


def run_campaign(
    campaign: Campaign, out: Path, only: list[str], time_limit: float | None, cache: Path, quiet: bool
) -> int:
    """Run what is left of the campaign into `out`. 0: every step finished; 1: a step failed or is stale; 130: stopped
    (Ctrl-C, SIGTERM or --time-limit) with steps left, resumable."""
    out.mkdir(parents=True, exist_ok=True)
    stop = Stop()
    with _locked(out), _stopping(stop, time_limit):
        state = read_state(out, campaign)
        device = probe_device()
        state.calls.append(made_here(device))
        for step in campaign.steps:
            if only and step.name not in only:
                continue
            if stop.reason is not None:
                break
            _step(campaign, step, state, out, cache, device, stop, quiet)
            write_state(out, campaign, state)
        write_state(out, campaign, state)
    statuses = [state.steps[s.name].status for s in campaign.steps if not only or s.name in only]
    print(f"campaign: {', '.join(f'{statuses.count(s)} {s}' for s in dict.fromkeys(statuses))}; see {out / SUMMARY}")
    if stop.reason is not None and any(s not in FINISHED for s in statuses):
        print(f"stopped ({stop.reason}): run the same command again to continue", file=sys.stderr)
        return 130
    return 0 if all(s in FINISHED for s in statuses) else 1


def _step(
    campaign, step: Step, state: CampaignState, out: Path, cache: Path, device: str, stop: Stop, quiet: bool
) -> None:
    record = state.steps[step.name]
    if record.status in FINISHED and record.fingerprint == step.fingerprint():
        print(f"[{step.name}] {record.status} already: skipped")
        return
    target = out / step.out
    if record.fingerprint != step.fingerprint() and target.exists():
        record.status = "stale"
        print(f"[{step.name}] stale: {target} was made by another definition of this step; move it away to rerun it")
        return
    record.fingerprint = step.fingerprint()
    waiting = [n for n in campaign.needs(step) if state.steps[n].status not in FINISHED]
    if waiting:
        record.status = "waiting"
        print(f"[{step.name}] waiting for {', '.join(waiting)}")
        return
    if step.kind == "run" and (target / "summary.json").is_file() and not (target / ".mjx_khepera.lock").exists():
        record.status = "done" if _valid(target) else "invalid"  # finished after the last state was written
        print(f"[{step.name}] {record.status} already (its summary.json): skipped")
        return
    _wait_for(record)
    argv = command(step, out, target)
    print(f"[{step.name}] {' '.join(argv[2:])}", flush=True)
    attempt = Attempt(**dataclasses.asdict(made_here(device)), command=argv[2:])
    record.status, record.attempts = "running", [*record.attempts, attempt]
    write_state(out, campaign, state)
    tick = time.monotonic()
    rc = _execute(argv, step, out, cache, record, stop, quiet)
    attempt.finished, attempt.wall_s, attempt.rc = now(), round(time.monotonic() - tick, 1), rc
    record.status, record.pid = _status(step, rc, stop), None
    print(f"[{step.name}] {record.status} (rc {rc}, {attempt.wall_s:.0f} s)", flush=True)


def _status(step: Step, rc: int, stop: Stop) -> str:
    if rc == 0:
        return "done"
    if rc == 3:  # finished: a run its validity checks reject, or a table that left such runs out (and says so)
        return "invalid" if step.kind in ("run", "paper") else "done"
    return "interrupted" if stop.reason is not None or rc == 130 else "failed"


def _valid(folder: Path) -> bool:
    try:
        validity = read_summary(folder / "summary.json").validity
    except (OSError, ConfigError):
        return False
    return validity is not None and validity.valid


def command(step: Step, out: Path, target: Path) -> list[str]:
    """The step's command line: `python -m mjx_khepera KIND ...` (runs show their progress, in the log)."""
    base = [sys.executable, "-m", "mjx_khepera", step.kind]
    sets = [a for s in step.sets for a in ("--set", s)]
    again = target.exists()
    if step.kind == "run":
        resume = ["--resume"] if (target / "config.json").is_file() else []
        return [*base, "--config", step.target[0], *sets, "--out", str(target), *resume, *step.args]
    if step.kind == "paper":
        overwrite = ["--overwrite"] if again else []  # its runs are started afresh, so its wall time is whole
        return [*base, "--configs", step.target[0], *sets, "--out", str(target), *overwrite, *step.args]
    if step.kind == "bench":
        overwrite = ["--overwrite"] if again else []
        return [*base, "--out", str(target), "--batches", ",".join(step.target), *overwrite, *step.args]
    if step.kind == "landscape":
        return [*base, step.target[0], *sets, "--out", str(target), *step.args]
    if step.kind == "levers":
        overwrite = ["--overwrite"] if again else []
        return [*base, "--config", step.target[0], "--out", str(target), *overwrite, *step.args]
    runs = [str(_read_path(name, out, step)) for name in step.reads]
    notes = ["--notes", step.notes] if step.notes else []
    return [*base, *runs, "--out", str(target), *notes, *step.args]


def _read_path(name: str, out: Path, step: Step) -> Path:
    """A table's input: an earlier step's folder (by its name), else a path as given."""
    return out / name if step.kind in TABLES and (out / name).exists() and "/" not in name else Path(name)


def cache_folder(step: Step, out: Path, cache: Path) -> Path:
    """The compilation cache a step uses: the campaign's, an empty one of its own, or an earlier step's."""
    if step.cache == "campaign":
        return cache
    return out / CACHES / (step.name if step.cache == "cold" else step.cache)


def _execute(argv: list[str], step: Step, out: Path, cache: Path, record: StepRecord, stop: Stop, quiet: bool) -> int:
    """The step's process, writing straight into its log (so it never depends on this process: killed, this one
    leaves it a whole log to finish and checkpoint into); the log is echoed here as it grows."""
    folder = cache_folder(step, out, cache)
    if step.cache == "cold":
        shutil.rmtree(folder, ignore_errors=True)
    env = {**os.environ, "MJX_KHEPERA_CACHE": str(folder), "PYTHONUNBUFFERED": "1", "PYTHONIOENCODING": "utf-8"}
    log = out / LOGS / f"{step.name}.log"
    log.parent.mkdir(parents=True, exist_ok=True)
    with open(log, "ab") as sink, open(log, "rb") as echo:
        sink.write(f"\n=== {now()} {' '.join(argv[2:])}\n".encode())
        sink.flush()
        echo.seek(0, os.SEEK_END)
        proc = subprocess.Popen(
            argv, stdout=sink, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, env=env,
            start_new_session=True, preexec_fn=_interrupt_on_parent_death,
        )  # fmt: skip
        record.pid, stop.child = proc.pid, proc
        if stop.reason is not None:  # a stop that came while the process was starting
            stop.request(stop.reason)
        try:
            deadline = None
            while proc.poll() is None:
                _echo(echo, quiet)
                if stop.reason is not None:
                    deadline = deadline or time.monotonic() + GRACE_S
                    if time.monotonic() > deadline:
                        proc.kill()
                time.sleep(0.2)
            _echo(echo, quiet)
            return proc.returncode
        finally:
            stop.child = None


def _echo(log, quiet: bool) -> None:
    chunk = log.read()
    if chunk and not quiet:
        sys.stderr.buffer.write(chunk)
        sys.stderr.flush()


def _interrupt_on_parent_death() -> None:
    """In the step's process: a SIGINT from the kernel when the campaign's process dies (kill -9 included), so the
    run checkpoints and stops instead of running on unseen."""
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGINT)  # PR_SET_PDEATHSIG


@contextlib.contextmanager
def _stopping(stop: Stop, time_limit: float | None) -> Iterator[None]:
    """SIGINT and SIGTERM, and the time limit once reached, stop the campaign (`Stop.request`) instead of raising."""
    handler = lambda signum, frame: stop.request(signal.Signals(signum).name)  # noqa: E731
    from mjx_khepera._src.experiment.interrupt import SIGNALS  # noqa: PLC0415 (the dry run imports no JAX)

    previous = {s: signal.signal(s, handler) for s in SIGNALS}
    timer = threading.Timer(time_limit, stop.request, ("time limit",)) if time_limit is not None else None
    if timer is not None:
        timer.daemon = True
        timer.start()
    try:
        yield
    finally:
        if timer is not None:
            timer.cancel()
        for s, h in previous.items():
            signal.signal(s, h)


def _wait_for(record: StepRecord) -> None:
    """A step left running by a campaign process that was killed: wait for its process to checkpoint and stop."""
    pid = record.pid
    if pid and process_alive(pid) and _is_step_process(pid):
        print(f"waiting for process {pid} (this step, from the last call) to stop", file=sys.stderr, flush=True)
        deadline = time.monotonic() + GRACE_S
        while process_alive(pid) and time.monotonic() < deadline:
            time.sleep(0.5)


def _is_step_process(pid: int) -> bool:
    """Whether `pid` is still one of this toolkit's commands (a recycled process id is not waited for)."""
    try:
        return b"mjx_khepera" in Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return True  # no /proc to ask: assume it is


@contextlib.contextmanager
def _locked(out: Path) -> Iterator[None]:
    """One campaign process per folder; a lock left by a dead process is taken over."""
    lock = out / LOCK
    with contextlib.suppress(OSError, ValueError):
        pid = int(lock.read_text(encoding="utf-8"))
        if pid != os.getpid() and process_alive(pid):
            from mjx_khepera._src.config import ConfigError  # noqa: PLC0415

            raise ConfigError(f"--out {out}: in use by campaign process {pid}; wait for it, or stop it first")
    write_text(lock, str(os.getpid()))
    try:
        yield
    finally:
        lock.unlink(missing_ok=True)


# --- campaign.json and campaign.md ------------------------------------------------------------------------------


def read_state(out: Path, campaign: Campaign) -> CampaignState:
    """The state of `out` for this campaign: every step's record (new steps pending)."""
    try:
        state = state_from_json(load_json(out / STATE))
    except FileNotFoundError:
        state = CampaignState(str(campaign.path), [], {})
    except (OSError, ValueError):
        state = None
    if state is None:
        from mjx_khepera._src.config import ConfigError  # noqa: PLC0415

        raise ConfigError(f"--out {out}: {STATE} is not a campaign's readable state; move the folder away to start "
                          "afresh")  # fmt: skip
    for step in campaign.steps:
        state.steps.setdefault(step.name, StepRecord(step.kind, step.out, step.fingerprint(), "pending", []))
    return state


def made_here(device: str) -> Call:
    """When, on which device and by which code (git commit and model code) a call or an attempt starts."""
    return Call(now(), device, git_commit(), model_code())


def write_state(out: Path, campaign: Campaign, state: CampaignState) -> None:
    state.description = campaign.description
    write_json(out / STATE, state_json(state))
    write_text(out / SUMMARY, summary_markdown(campaign, state))


def summary_markdown(campaign: Campaign, state: CampaignState) -> str:
    rows = [
        "| step | kind | status | wall (s) | attempts | device | commit | model code | output |",
        "|---|---|---|---:|---:|---|---|---|---|",
    ]
    for step in campaign.steps:
        record = state.steps[step.name]
        attempts = record.attempts
        wall = sum(a.wall_s or 0.0 for a in attempts)
        last = attempts[-1] if attempts else Attempt("", "", None, "")
        rows.append(
            f"| {step.name} | {step.kind} | {record.status} | {wall:.0f} | {len(attempts)} | "
            f"{last.device} | {(last.commit or '')[:12]} | {last.model_code} | `{step.out}` |"
        )
    calls = state.calls
    head = [f"# Campaign {campaign.path.stem}", "", campaign.description.strip(), ""]
    tail = [
        "",
        f"Calls: {len(calls)}" + (f", the last at {calls[-1].started} on {calls[-1].device}" if calls else ""),
        f"Logs: `{LOGS}/STEP.log`. Each step's own files (summary.json, tables) name their device, commit and model "
        "code (`provenance.model_code`: the code that ran, where a machine's git metadata is not that of its files).",
        "",
    ]
    return "\n".join(head + rows + tail)


# --- the device and the archive ---------------------------------------------------------------------------------


def probe_device() -> str:
    """This machine's JAX device, asked in a short process of its own (this one keeps no device memory)."""
    code = "import jax; d = jax.devices()[0]; print(f'{d.platform}: {d.device_kind} x{jax.device_count()}')"
    env = {**os.environ, "XLA_PYTHON_CLIENT_PREALLOCATE": "false"}
    try:
        done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    except (OSError, subprocess.TimeoutExpired):
        return "unknown"
    lines = done.stdout.strip().splitlines()
    return lines[-1] if done.returncode == 0 and lines else "unknown"


def archive(out: Path, path: Path) -> int:
    """One .tgz of the campaign's folder without plots, caches, locks and set-aside results; its size in bytes.
    An OSError where it would exceed ARCHIVE_LIMIT (the file is then removed)."""
    path = path.absolute()

    def keep(info: tarfile.TarInfo) -> tarfile.TarInfo | None:
        name = Path(info.name)
        skip = (
            name.suffix in LEFT_OUT
            or CACHES in name.parts
            or name.name in (LOCK, ".mjx_khepera.lock")
            or any(p.startswith(".previous-") for p in name.parts)
            or (out.parent / name).absolute() == path
        )
        return None if skip else info

    path.parent.mkdir(parents=True, exist_ok=True)
    with tarfile.open(path, "w:gz") as tar:
        tar.add(out, arcname=out.name, filter=keep)
    size = path.stat().st_size
    if size > ARCHIVE_LIMIT:
        path.unlink()
        raise OSError(
            27, f"the archive would be {size / 2**20:.1f} MiB, over {ARCHIVE_LIMIT / 2**20:.0f} MiB", str(path)
        )
    return size
