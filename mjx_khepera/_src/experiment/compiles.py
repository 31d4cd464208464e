"""What a run compiled, from JAX's own monitoring events: how many programs it needed, how many came from the
persistent compilation cache, and the seconds spent compiling or loading them (`summary.json` timing's `cache`)."""

from __future__ import annotations

import collections

import jax

HIT, MISS = "/jax/compilation_cache/cache_hits", "/jax/compilation_cache/cache_misses"
COMPILE = "/jax/core/compile/backend_compile_duration"  # one program compiled by XLA or loaded from the cache

_counts: collections.Counter = collections.Counter()
_listening = False


def _on_event(event: str, **_) -> None:
    if event in (HIT, MISS):
        _counts[event] += 1


def _on_duration(event: str, seconds: float, **_) -> None:
    if event == COMPILE:
        _counts["compile_s"] += seconds
        _counts["programs"] += 1


def listen() -> None:
    """Count from now on (once per process: JAX's listeners are process-wide)."""
    global _listening
    if not _listening:
        jax.monitoring.register_event_listener(_on_event)
        jax.monitoring.register_event_duration_secs_listener(_on_duration)
        _listening = True


def snapshot() -> collections.Counter:
    return collections.Counter(_counts)


def since(before: collections.Counter) -> dict:
    """What was compiled or loaded since `before` (a `snapshot`): "cold" where nothing came from the cache, "warm"
    where every program did, "partial" between, "off" with no persistent cache."""
    now = snapshot()
    hits, misses = now[HIT] - before[HIT], now[MISS] - before[MISS]
    programs = now["programs"] - before["programs"]
    state = "off" if not hits and not misses else "cold" if not hits else "warm" if not misses else "partial"
    return {
        "cache": state,
        "programs": programs,
        "programs_from_cache": hits,
        "compile_or_load_s": round(now["compile_s"] - before["compile_s"], 3),
    }
