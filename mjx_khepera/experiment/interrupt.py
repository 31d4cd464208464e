"""Ctrl-C during the evolution: the generation in hand finishes, a checkpoint is written, and the run stops with
`Interrupted` (a KeyboardInterrupt saying where it stopped), so `resume` continues from there. A second Ctrl-C
stops at once, as Python's default does. In Jupyter, "interrupt the kernel" is the same signal."""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
from collections.abc import Iterator


class Interrupted(KeyboardInterrupt):
    """The run stopped after `generation` of `total`, its checkpoint written (`checkpointed`)."""

    def __init__(self, generation: int, total: int, checkpointed: bool = True):
        self.generation, self.total, self.checkpointed = generation, total, checkpointed
        super().__init__(f"interrupted after generation {generation} of {total}")


class Deferred:
    """Whether Ctrl-C was pressed since `deferred_interrupts` began."""

    def __init__(self) -> None:
        self.requested = False


@contextlib.contextmanager
def deferred_interrupts() -> Iterator[Deferred]:
    """Within the block, the first SIGINT only sets `requested` (the loop stops at the next safe point); the
    handler in place before comes back on leaving. Outside the main thread signals cannot be caught: nothing
    changes there."""
    state = Deferred()
    if threading.current_thread() is not threading.main_thread():
        yield state
        return

    def handler(signum, frame):
        if state.requested:  # a second Ctrl-C: stop now
            raise KeyboardInterrupt
        state.requested = True
        print("\ninterrupt: finishing this generation, then writing a checkpoint (Ctrl-C again to stop now)",
              file=sys.stderr, flush=True)  # fmt: skip

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield state
    finally:
        signal.signal(signal.SIGINT, previous)
