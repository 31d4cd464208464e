"""NSGA-II's variation, as pymoo 0.6 runs it for a genome of real and binary genes (core/mixed.py's
`MixedVariableMating`; operators/crossover/sbx.py, mutation/pm.py, crossover/ux.py, mutation/bitflip.py): SBX and
polynomial mutation for the reals, uniform crossover and bit flips for the bits, then PDE's min_hidden repair
(`pde.baselines.nsga2` step 3)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import jax
import jax.numpy as jnp

from pde.genome import switch_on_to_min

if TYPE_CHECKING:
    from pde.baselines.nsga2 import NSGA2Params

SBX_EPS = 1.0e-14  # pymoo: variables of two parents closer than this are not crossed
EXCHANGE = 0.5  # pymoo SBX's prob_bin and UX's per-bit swap probability


def sbx(x1, x2, u_var, u_beta, u_exchange, params: NSGA2Params) -> tuple[jax.Array, jax.Array]:
    """pymoo's `cross_sbx` on one mating: (R,) parents -> (R,) children (the uncrossed variables the parents')."""
    low, high, eta = jnp.asarray(params.low), jnp.asarray(params.high), jnp.asarray(params.crossover_eta)
    crossed = (u_var < params.crossover_var_prob) & (jnp.abs(x1 - x2) > SBX_EPS) & (low != high)
    y1, y2 = jnp.minimum(x1, x2), jnp.maximum(x1, x2)
    delta = jnp.where(crossed, y2 - y1, 1.0)
    power = 1.0 / (eta + 1.0)

    def betaq(beta: jax.Array) -> jax.Array:
        alpha = 2.0 - beta ** -(eta + 1.0)
        inside = u_beta <= 1.0 / alpha
        return jnp.where(inside, (u_beta * alpha) ** power, (1.0 / (2.0 - u_beta * alpha)) ** power)

    c1 = 0.5 * ((y1 + y2) - betaq(1.0 + 2.0 * (y1 - low) / delta) * delta)
    c2 = 0.5 * ((y1 + y2) + betaq(1.0 + 2.0 * (high - y2) / delta) * delta)
    exchange = u_exchange < EXCHANGE  # pymoo's prob_bin: which parent's slot gets the lower child
    first, second = jnp.where(exchange, c2, c1), jnp.where(exchange, c1, c2)
    return (
        jnp.where(crossed, jnp.clip(first, low, high), x1),
        jnp.where(crossed, jnp.clip(second, low, high), x2),
    )


def polynomial_mutation(x, u_child, u_var, u_rand, params: NSGA2Params) -> jax.Array:
    """pymoo's `mut_pm` on one (R,) child, touched with probability mutation_prob (pymoo PM's prob)."""
    low, high, eta = jnp.asarray(params.low), jnp.asarray(params.high), jnp.asarray(params.mutation_eta)
    var_prob = jnp.minimum(0.5, params.real_mutations / x.shape[0])
    mutated = (u_child <= params.mutation_prob) & (u_var < var_prob) & (low != high)
    span = jnp.where(high > low, high - low, 1.0)
    delta1, delta2 = (x - low) / span, (high - x) / span
    power = 1.0 / (eta + 1.0)
    left = u_rand <= 0.5
    value_left = 2.0 * u_rand + (1.0 - 2.0 * u_rand) * (1.0 - delta1) ** (eta + 1.0)
    value_right = 2.0 * (1.0 - u_rand) + 2.0 * (u_rand - 0.5) * (1.0 - delta2) ** (eta + 1.0)
    deltaq = jnp.where(left, value_left**power - 1.0, 1.0 - value_right**power)
    return jnp.where(mutated, jnp.clip(x + deltaq * span, low, high), x)


def mating_shapes(num_reals: int, num_bits: int) -> list[tuple[int, ...]]:
    """The uniforms one mating uses: crossover decisions (reals, bits); SBX's per-variable draws (crossed,
    spread, exchange); UX's swaps; per child: PM's decision, per-variable draws (mutated, direction); bit flips
    and the min_hidden repair's priorities."""
    reals, bits = (num_reals,), (num_bits,)
    return [(2,), reals, reals, reals, bits, (2,), (2, num_reals), (2, num_reals), (2, num_bits), (2, num_bits)]


def slices(flat: jax.Array, shapes: list[tuple[int, ...]]) -> list[jax.Array]:
    """Consecutive pieces of a flat array, one per shape."""
    starts = [0]
    for shape in shapes:
        starts.append(starts[-1] + math.prod(shape))
    return [flat[a:b].reshape(shape) for a, b, shape in zip(starts[:-1], starts[1:], shapes)]


def mate(uniforms: jax.Array, x1, x2, b1, b2, params: NSGA2Params) -> tuple[jax.Array, jax.Array]:
    """Two children of one mating: ((2, R) reals, (2, B) bits), their randomness cut from `uniforms` (a flat
    U[0, 1) array of the sizes `mating_shapes` lists)."""
    num_reals, num_bits = x1.shape[0], b1.shape[0]
    u_cross, u_var, u_beta, u_exchange, u_swap, u_child, u_mut, u_rand, u_flip, u_repair = slices(
        uniforms, mating_shapes(num_reals, num_bits)
    )
    y1, y2 = sbx(x1, x2, u_var, u_beta, u_exchange, params)
    crossed_reals = u_cross[0] < params.crossover_prob
    reals = jnp.stack([jnp.where(crossed_reals, y1, x1), jnp.where(crossed_reals, y2, x2)])
    swap = (u_swap < EXCHANGE) & (u_cross[1] < params.crossover_prob)  # uniform crossover of the bits
    bits = jnp.stack([jnp.where(swap, b2, b1), jnp.where(swap, b1, b2)])
    reals = jax.vmap(polynomial_mutation, (0, 0, 0, 0, None))(reals, u_child, u_mut, u_rand, params)
    if num_bits:
        flip_prob = jnp.minimum(0.5, params.bit_mutations / num_bits)
        bits = jnp.logical_xor(bits, u_flip < flip_prob)
        bits = jax.vmap(switch_on_to_min, (0, None, 0))(bits, jnp.asarray(params.min_hidden), u_repair)
    return reals, bits
