"""What a run is doing, as it does it: its phases named on stderr, and a tqdm bar over the generations (a widget in
Jupyter, one line in a terminal) whose rate starts after the first generation, which compiles. After a few timed
generations (ESTIMATE_AFTER, and ESTIMATE_SECONDS of them) one line gives the measured time per generation and when
the evolution will end. Nothing at all when
disabled (--quiet)."""

from __future__ import annotations

import sys
import time

import numpy as np
from tqdm.auto import tqdm

# The estimate waits for this many timed generations (after the compiling one) and this many seconds of them,
# and takes the median of the later half: the first generations share the machine with the tests' compile.
ESTIMATE_AFTER, ESTIMATE_SECONDS = 5, 10.0
BEST_NOTE = "best = the highest fitness this generation, every member re-scored from fresh random starts"


class Progress:
    def __init__(self, total: int, enabled: bool = True):
        self.total, self.enabled, self.bar, self.t0 = total, enabled, None, time.perf_counter()
        self.ticks: list[tuple[float, int]] = []  # (when, generations done) at the end of each device call
        self.estimated, self.estimate_seconds = False, ESTIMATE_SECONDS

    def phase(self, name: str) -> None:
        """A named phase starts: building, compiling, evolving, testing, writing."""
        if self.enabled:
            print(f"[{time.perf_counter() - self.t0:6.1f} s] {name}", file=sys.stderr, flush=True)

    def generation(self, done: int, rows: list[dict], last_of_call: bool = True) -> None:
        """Generation `done` of `total` finished; rows are its log rows (one per repeat). Several generations may
        come from one device call: only the call's last is timed (last_of_call)."""
        if not self.enabled:
            return
        if self.bar is None:  # the first generation compiled: start the bar (and its rate) after it
            first = f"generation {done}" if done == self.total else f"generations {done}-{self.total}"
            self.phase(f"evolving ({first} of {self.total}; {BEST_NOTE})")
            self.bar = tqdm(total=self.total, initial=done, unit="gen", file=sys.stderr, dynamic_ncols=True)
        else:
            self.bar.update(1)
        if last_of_call:
            self.ticks.append((time.perf_counter(), done))
        best = max((r["best_fitness"] for r in rows if r["best_fitness"] is not None), default=float("nan"))
        front = np.mean([r["front_size"] for r in rows])
        self.bar.set_postfix(best=f"{best:.4f}", front=f"{front:.1f}", diverged=sum(r["diverged"] for r in rows))
        self._estimate(done)

    def _estimate(self, done: int) -> None:
        """Once, after ESTIMATE_AFTER timed generations and ESTIMATE_SECONDS: the measured median of the later
        half and the evolution's end."""
        if not self.ticks:
            return
        timed, generations = self.ticks[-1][0] - self.ticks[0][0], self.ticks[-1][1] - self.ticks[0][1]
        if self.estimated or generations < ESTIMATE_AFTER or timed < self.estimate_seconds or done >= self.total:
            return
        self.estimated = True
        when, count = np.array(self.ticks).T
        steps = np.diff(when) / np.diff(count)  # seconds a generation, call by call
        per = float(np.median(steps[len(steps) // 2 :]))
        left = per * (self.total - done)
        end = time.strftime("%H:%M", time.localtime(time.time() + left))
        tqdm.write(
            f"estimate: {per:.2f} s a generation, so about {_duration(left)} more for the evolution (until about "
            f"{end}), then the tests",
            file=sys.stderr,
        )

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def _duration(seconds: float) -> str:
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"
