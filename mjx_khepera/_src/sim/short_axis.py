"""Reductions over a short last axis (8 sensors, a few boxes or contacts, x and y), for numpy and JAX.

Under JAX they are written out, one elementwise operation per element: XLA:GPU gives every reduce a kernel of its
own, a launch every control step, while elementwise chains fuse with their neighbours (on one H100 the step went
from 50 kernels to 39 and a rollout at the paper's batch became 5 % faster; benchmarks/NOTES.md). Under numpy they
stay numpy's reductions, so the CPU version's numbers and speed are untouched. max, min, any and all are exact in
any order; a sum is added left to right. The GPU's results stayed the same bits; XLA:CPU's can move in a last bit,
as with any change of its fusion (results/ablation/step_reductions.md).
"""

from __future__ import annotations

import functools
import operator
from typing import Any

import numpy as np


def _written_out(op, x: Any) -> Any:
    return functools.reduce(op, [x[..., i] for i in range(x.shape[-1])])


def max_last(xp: Any, x: Any) -> Any:
    return np.max(x, axis=-1) if xp is np else _written_out(xp.maximum, x)


def min_last(xp: Any, x: Any) -> Any:
    return np.min(x, axis=-1) if xp is np else _written_out(xp.minimum, x)


def sum_last(xp: Any, x: Any) -> Any:
    return np.sum(x, axis=-1) if xp is np else _written_out(operator.add, x)


def mean_last(xp: Any, x: Any) -> Any:
    return np.mean(x, axis=-1) if xp is np else sum_last(xp, x) / x.shape[-1]


def gram(xp: Any, u: Any) -> Any:
    """The dot products (..., n, n) of every pair of the vectors u (..., n, d)."""
    return u @ np.swapaxes(u, -1, -2) if xp is np else sum_last(xp, u[..., :, None, :] * u[..., None, :, :])


def select_row(xp: Any, rows: Any, index: Any) -> Any:
    """rows[..., index, :] for rows (..., n, d) and one index () of the whole batch: a chain of selections under
    JAX (a gather is a kernel of its own)."""
    if xp is np:
        return rows[..., index, :]
    first, *rest = (rows[..., i, :] for i in range(rows.shape[-2]))
    return functools.reduce(lambda picked, i: xp.where(index == i + 1, rest[i], picked), range(len(rest)), first)


def any_last(xp: Any, x: Any) -> Any:
    return np.any(x, axis=-1) if xp is np else _written_out(operator.or_, x)


def all_last(xp: Any, x: Any) -> Any:
    return np.all(x, axis=-1) if xp is np else _written_out(operator.and_, x)
