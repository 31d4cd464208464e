"""The short-axis reductions written out under JAX give numpy's reductions: max, min, any, all and a row's selection
exactly, sums and dot products to float rounding; under numpy they are numpy's own."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjx_khepera._src.sim import short_axis

RNG = np.random.default_rng(0)
VALUES = RNG.normal(size=(5, 3, 8)).astype(np.float32)
VALUES[0, 0, 3] = np.inf
VALUES[1, 2, 0] = -np.inf
FLAGS = RNG.random(size=(5, 3, 8)) < 0.2
FLAGS[0, 0] = False  # a row with none set
FLAGS[1, 1] = True  # and one with all


@pytest.mark.parametrize(
    ("written", "reference", "data"),
    [
        (short_axis.max_last, np.max, VALUES),
        (short_axis.min_last, np.min, VALUES),
        (short_axis.any_last, np.any, FLAGS),
        (short_axis.all_last, np.all, FLAGS),
    ],
)
def test_order_free_reductions_are_exact_under_jax_and_numpy_under_numpy(written, reference, data):
    expected = reference(data, axis=-1)
    np.testing.assert_array_equal(np.asarray(jax.jit(lambda x: written(jnp, x))(data)), expected)
    np.testing.assert_array_equal(written(np, data), expected)


def test_sums_means_and_dot_products_agree_with_numpy():
    np.testing.assert_allclose(np.asarray(short_axis.sum_last(jnp, jnp.asarray(VALUES[..., 1:]))),
                               VALUES[..., 1:].sum(-1), rtol=1e-6)  # fmt: skip
    np.testing.assert_allclose(np.asarray(short_axis.mean_last(jnp, jnp.asarray(VALUES[..., 1:3]))),
                               VALUES[..., 1:3].mean(-1), rtol=1e-6)  # fmt: skip
    two = VALUES[..., :2]  # two terms: the same sum in any order
    np.testing.assert_array_equal(np.asarray(short_axis.sum_last(jnp, jnp.asarray(two))), two.sum(-1))
    vectors = VALUES[0, :, :2]  # (3, 2)
    np.testing.assert_allclose(np.asarray(short_axis.gram(jnp, jnp.asarray(vectors))), vectors @ vectors.T, rtol=1e-6)
    np.testing.assert_array_equal(short_axis.gram(np, vectors), vectors @ vectors.T)


@pytest.mark.parametrize("index", [0, 1, 3])
def test_a_row_is_selected_exactly_traced_or_not(index: int):
    rows = VALUES.transpose(0, 2, 1)[:, :4, :2]  # (5, 4, 2): four rows of a schedule, batched
    picked = jax.jit(lambda r, i: short_axis.select_row(jnp, r, i))(rows, jnp.int32(index))
    np.testing.assert_array_equal(np.asarray(picked), rows[:, index, :])
    np.testing.assert_array_equal(short_axis.select_row(np, rows, index), rows[:, index, :])
