"""Stopping a run: Ctrl-C (SIGINT) and SIGTERM (a scheduler's, `kill`'s) act alike.

During the evolution the generation in hand finishes, a checkpoint is written, and the run stops with `Interrupted`
(a KeyboardInterrupt saying where it stopped and which signal), so `resume` continues from there; a second signal
stops at once. Anywhere else in a run a signal stops it at once, as Ctrl-C does by default, SIGTERM too (as
`Terminated`, a KeyboardInterrupt), so every `finally` runs: the folder's lock is released, an overwrite's previous
results come back. A signal is also noted (`signalled`), and a run checks before it writes its summary that none was
swallowed on the way (an exception raised inside a callback from compiled code can be). In Jupyter, "interrupt the
kernel" is SIGINT. Outside the main thread signals cannot be caught: nothing changes there.
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
from collections.abc import Iterator

# Every signal that asks a process to end: Ctrl-C, a scheduler's or kill's SIGTERM, a closed terminal's SIGHUP,
# Ctrl-\'s SIGQUIT. Each stops a run the same way (SIGINT as KeyboardInterrupt, the others as `Terminated`).
SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGQUIT)
_noted: list[int] = []  # the signals received within `stoppable` blocks, in order


class Terminated(KeyboardInterrupt):
    """SIGTERM (or SIGHUP, SIGQUIT: `signum`), raised where Ctrl-C raises KeyboardInterrupt."""

    def __init__(self, signum: int = signal.SIGTERM):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


class Interrupted(KeyboardInterrupt):
    """The run stopped after `generation` of `total`, its checkpoint written (`checkpointed`), on `signum` (None:
    `stop_after`)."""

    def __init__(self, generation: int, total: int, checkpointed: bool = True, signum: int | None = None):
        self.generation, self.total, self.checkpointed, self.signum = generation, total, checkpointed, signum
        super().__init__(f"interrupted after generation {generation} of {total}")


def name(signum: int) -> str:
    return "Ctrl-C" if signum == signal.SIGINT else signal.Signals(signum).name


def _stop_now(signum, frame):
    _noted.append(signum)
    raise KeyboardInterrupt if signum == signal.SIGINT else Terminated(signum)


@contextlib.contextmanager
def _handlers(handler) -> Iterator[None]:
    """`handler` for SIGINT and SIGTERM within the block (main thread only), the previous ones back on leaving."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, handler) for s in SIGNALS}
    unraisable, sys.unraisablehook = sys.unraisablehook, _swallowed_stop(sys.unraisablehook)
    try:
        yield
    finally:
        sys.unraisablehook = unraisable
        for s, h in previous.items():
            signal.signal(s, h)


def _swallowed_stop(hook):
    """sys.unraisablehook for a stop raised where Python cannot pass it on (a garbage collector's callback, such as
    XLA's): no traceback, one line; the signal is noted, so the run stops at its next check. Other exceptions go to
    `hook`."""

    def on_unraisable(unraisable) -> None:
        if not isinstance(unraisable.exc_value, KeyboardInterrupt):
            hook(unraisable)
            return
        print("the stop arrived inside a callback; stopping at the next safe point", file=sys.stderr, flush=True)

    return on_unraisable


@contextlib.contextmanager
def stoppable() -> Iterator[None]:
    """Within the block, SIGINT and SIGTERM stop at once (KeyboardInterrupt, `Terminated`) and are noted."""
    del _noted[:]
    with _handlers(_stop_now):
        yield


def signalled() -> int | None:
    """The first signal noted since `stoppable` began (None: none)."""
    return _noted[0] if _noted else None


class Deferred:
    """Whether a stop was asked for since `deferred_interrupts` began (`requested`), and by which signal."""

    def __init__(self) -> None:
        self.requested = False
        self.signum: int | None = None


@contextlib.contextmanager
def deferred_interrupts() -> Iterator[Deferred]:
    """Within the block, the first SIGINT or SIGTERM only sets `requested` (the loop stops at the next safe point);
    a second stops at once. The handlers in place before come back on leaving."""
    state = Deferred()

    def handler(signum, frame):
        if state.requested:  # a second signal: stop now
            _stop_now(signum, frame)
        _noted.append(signum)
        state.requested, state.signum = True, signum
        again = "Ctrl-C again" if signum == signal.SIGINT else f"a second {name(signum)}"
        print(f"\n{name(signum)}: finishing this generation, then writing a checkpoint ({again} to stop now)",
              file=sys.stderr, flush=True)  # fmt: skip

    with _handlers(handler):
        yield state
