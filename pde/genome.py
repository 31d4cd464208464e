"""Genomes the PDE step evolves.

`MaskedNetwork` is the chromosome of Fig. 1 of Chin & Teo (2008) and of Abbass's MPANN: the
input-hidden and hidden-output weight matrices and a binary vector that switches each hidden unit on
or off. It also carries a bias per hidden and per output unit, evolved like the weights; the paper's
chromosome has none, so a controller without biases (the robot side's choice) simply ignores them.
A plain real vector (shape (d,), a population (pop, d)) is the genome of the ZDT test problems.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp

from pde.sampling import uniforms_and_normals


class MaskedNetwork(NamedTuple):
    """One network (or, with leading batch axes, a population of them).

    w_in: (..., num_inputs, num_hidden) input-to-hidden weights.
    w_out: (..., num_hidden, num_outputs) hidden-to-output weights.
    hidden_mask: (..., num_hidden) bool, True = hidden unit switched on (the paper's rho).
    b_hidden: (..., num_hidden) hidden biases; b_out: (..., num_outputs) output biases.
    """

    w_in: jax.Array
    w_out: jax.Array
    hidden_mask: jax.Array
    b_hidden: jax.Array
    b_out: jax.Array


WEIGHTS = ("w_in", "w_out", "b_hidden", "b_out")  # the real-valued genes (the weight searches' baselines move)


def weights(network: MaskedNetwork) -> tuple[jax.Array, ...]:
    """The network's real-valued genes, in `WEIGHTS` order."""
    return tuple(getattr(network, name) for name in WEIGHTS)


def init_masked_network(
    key: jax.Array,
    num_inputs: int,
    num_hidden: int,
    num_outputs: int,
    on_probability: float = 0.5,
    min_hidden: int = 0,
) -> MaskedNetwork:
    """One random network as the paper's step 2.0: weights (and biases) N(0, 1), each bit 1 with probability 0.5.

    min_hidden > 0 (not in the paper) switches on random units of a network born with fewer.
    """
    w_in_shape, w_out_shape = (num_inputs, num_hidden), (num_hidden, num_outputs)
    (u_mask, u_repair), (w_in, w_out, b_hidden, b_out) = uniforms_and_normals(
        key, [(num_hidden,), (num_hidden,)], [w_in_shape, w_out_shape, (num_hidden,), (num_outputs,)]
    )
    hidden_mask = u_mask < on_probability
    if min_hidden > 0:
        hidden_mask = switch_on_to_min(hidden_mask, min_hidden, u_repair)
    return MaskedNetwork(w_in=w_in, w_out=w_out, hidden_mask=hidden_mask, b_hidden=b_hidden, b_out=b_out)


@functools.partial(jax.jit, static_argnames=("num_members", "num_inputs", "num_hidden", "num_outputs", "min_hidden"))
def init_population(
    key: jax.Array,
    num_members: int,
    num_inputs: int,
    num_hidden: int,
    num_outputs: int,
    min_hidden: int = 0,
) -> MaskedNetwork:
    """`num_members` independent networks stacked on a leading axis (jitted: sizes are static)."""
    keys = jax.random.split(key, num_members)
    return jax.vmap(lambda k: init_masked_network(k, num_inputs, num_hidden, num_outputs, min_hidden=min_hidden))(keys)


def hidden_units_used(genome: MaskedNetwork) -> jax.Array:
    """The paper's F_HN (formula 3): the number of hidden units switched on, shape (...,)."""
    return jnp.sum(genome.hidden_mask, axis=-1)


def repair_min_hidden(key: jax.Array, hidden_mask: jax.Array, min_hidden: jax.Array | int) -> jax.Array:
    """(H,) bool -> (H,) bool with at least min(min_hidden, H) units on: random off units switched on."""
    return switch_on_to_min(hidden_mask, min_hidden, jax.random.uniform(key, hidden_mask.shape))


def switch_on_to_min(hidden_mask: jax.Array, min_hidden: jax.Array | int, priority: jax.Array) -> jax.Array:
    """`repair_min_hidden` with the randomness given: off units with the lowest (H,) `priority` go on first."""
    deficit = min_hidden - jnp.sum(hidden_mask)
    position = jnp.argsort(jnp.argsort(jnp.where(hidden_mask, jnp.inf, priority)))  # on units sort last
    return hidden_mask | (position < deficit)


def init_real_population(
    key: jax.Array, num_members: int, dim: int, low: float | jax.Array, high: float | jax.Array
) -> jax.Array:
    """(num_members, dim) real vectors, each variable uniform in [low, high]."""
    return jax.random.uniform(key, (num_members, dim), minval=low, maxval=high)
