"""What a run is doing, as it does it: its phases named on stderr, and a tqdm bar over the generations (a widget in
Jupyter, one line in a terminal) whose rate starts after the first generation, which compiles. After a few timed
generations (ESTIMATE_AFTER, and ESTIMATE_SECONDS of them) one line gives the measured time per generation and when
the evolution will end; where the tests were still compiling beside it, a second line times the generations after.
Nothing at all when disabled (--quiet)."""

from __future__ import annotations

import sys
import time
import warnings
from collections.abc import Callable

import numpy as np
from tqdm import TqdmWarning

with warnings.catch_warnings():  # without ipywidgets, tqdm.auto falls back to a text bar: no warning (nor path)
    warnings.simplefilter("ignore", TqdmWarning)
    from tqdm.auto import tqdm

# The estimate waits for this many timed generations (after the compiling one) and this many seconds of them,
# and takes the median of the later half: the first generations share the machine with the tests' compile.
ESTIMATE_AFTER, ESTIMATE_SECONDS = 5, 10.0
REVISE = 0.25  # a final estimate is revised once the time left it measures is off by more than this fraction
BEST_NOTE = "best = the highest fitness this generation, every member re-scored from fresh random starts"


class Progress:
    def __init__(self, total: int, enabled: bool = True, warming: Callable[[], bool] = lambda: False):
        self.total, self.enabled, self.bar, self.t0 = total, enabled, None, time.perf_counter()
        self.ticks: list[tuple[float, int]] = []  # (when, generations done) at the end of each device call
        self.estimate_seconds = ESTIMATE_SECONDS
        # Whether the tests still compile beside the evolution (pipeline.precompile_tests): until they are
        # compiled a generation takes longer (up to twice on 2 cores), so an estimate then is an upper bound, and
        # a second one follows from the generations timed after.
        self.warming = warming
        self.estimates: list[bool] = []  # each estimate given: whether the tests were compiling when it was
        self.since: int | None = None  # the tick a second estimate times from
        self.predicted_end, self.said_at = 0.0, 0  # the last estimate's end (perf_counter) and its generation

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
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", TqdmWarning)
                self.bar = tqdm(total=self.total, initial=done, unit="gen", file=sys.stderr, dynamic_ncols=True)
        else:
            self.bar.update(1)
        if last_of_call:
            self.ticks.append((time.perf_counter(), done))
        best = max((r.best_fitness for r in rows if r.best_fitness is not None), default=float("nan"))
        front = np.mean([r.front_size for r in rows])
        self.bar.set_postfix(best=f"{best:.4f}", front=f"{front:.1f}", diverged=sum(r.diverged for r in rows))
        self._estimate(done)

    def _estimate(self, done: int) -> None:
        """After ESTIMATE_AFTER timed generations and ESTIMATE_SECONDS: the measured time a generation and the
        evolution's end. Given while the tests compile beside it, it says so, and once they are compiled a second
        estimate times the generations from then on. It learns as it goes: once the estimate is final, a line
        revises it whenever the time left it now measures differs from the one it predicted by more than REVISE."""
        warming = self.warming()
        if self.estimates and self.estimates[-1]:  # the provisional estimate stands while the tests compile
            if warming:
                return
            if self.since is None:
                self.since = len(self.ticks) - 1  # the compile has just ended: time from here
        per = _per_generation(self.ticks[self.since or 0 :], self.estimate_seconds)
        if per is None or done >= self.total:
            return
        left = per * (self.total - done)
        revising = bool(self.estimates) and not self.estimates[-1]
        if revising:
            predicted = self.predicted_end - time.perf_counter()
            if done - self.said_at < ESTIMATE_AFTER or abs(left - predicted) <= REVISE * max(predicted, left):
                return
        end = time.strftime("%H:%M", time.localtime(time.time() + left))
        if warming:
            words = f"{per:.2f} s a generation while the tests compile beside it, so at most about {_duration(left)}"
        else:
            now = (
                " (revised, from the latest generations)"
                if revising
                else ", now that the tests are compiled"
                if self.estimates
                else ""
            )
            words = f"{per:.2f} s a generation{now}, so about {_duration(left)}"
        tqdm.write(f"estimate: {words} more for the evolution (until about {end}), then the tests", file=sys.stderr)
        self.estimates.append(warming)
        self.predicted_end, self.said_at = time.perf_counter() + left, done

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def _per_generation(ticks: list[tuple[float, int]], seconds: float) -> float | None:
    """The median seconds a generation over the later half of the calls timed by `ticks`, once they hold
    ESTIMATE_AFTER generations and `seconds`; else None."""
    if len(ticks) < 2:
        return None
    (t0, g0), (t1, g1) = ticks[0], ticks[-1]
    if g1 - g0 < ESTIMATE_AFTER or t1 - t0 < seconds:
        return None
    when, count = np.array(ticks).T
    steps = np.diff(when) / np.diff(count)  # seconds a generation, call by call
    return float(np.median(steps[len(steps) // 2 :]))


def _duration(seconds: float) -> str:
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"
