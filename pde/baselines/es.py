"""A single-objective evolution strategy baseline: OpenAI-ES (Salimans, Ho, Chen, Sidor & Sutskever 2017).

It evolves the behaviour fitness alone, on a fixed architecture with all hidden units on (no structural
search), so it answers "what does the Pareto search over hidden units buy?" (Chin & Teo 2008, Sections I, III).

A search distribution N(centre, sigma^2 I) over the network weights and biases; each generation samples
P/2 antithetic pairs centre +- sigma eps, shapes their fitness by centred ranks (in [-0.5, 0.5]), estimates the
gradient g = sum_i rank_i eps_i / (P sigma), steps the centre by an optax optimiser (Adam) on -g, then shrinks
it by (1 - learning_rate * weight_decay). The optimiser is built inside `init`/`step` by a static factory from
`ESParams.learning_rate`, so only its state lives in `ESState` and the tunables stay a vmappable pytree.

The decay is decoupled (as AdamW), not Salimans et al.'s L2 term in the gradient: Adam normalises its input, so
on a fitness plateau (every member scoring the same, e.g. a robot that never moves: all ranks 0) an L2 gradient
alone would pull every weight to zero at the full learning rate, towards a robot that stands still.

Objectives come the `pde` way: (P, 2) TO MINIMISE = (-fitness, hidden units); only -objectives[:, 0] is used.
A NaN fitness (a diverged simulation) ranks lowest (ties averaged), so it can never reach the gradient as a
number: the update is finite whatever the fitness holds.

Defaults, chosen (the paper has no ES): sigma 0.1, a tenth of the N(0, 1) scale of the paper's initial weights
(step 2.0), small enough that a pair's members behave alike on logistic units, large enough to move the output;
learning rate 0.03 (Adam moves each weight about that far per generation, so about 30 generations per unit of
weight); weight decay 0 (optional: over 100 generations the decoupled decay at Salimans et al.'s 0.005 would
shrink the weights by 1.5 % only). An all-tied population gives no gradient: the ES cannot leave a plateau that
sigma does not reach across (a weakness of the baseline, left visible rather than hidden by a larger default).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import optax

from pde.genome import WEIGHTS, MaskedNetwork, weights

OptimiserFn = Callable[[jax.Array], optax.GradientTransformation]  # learning rate -> optimiser (static)


class ESParams(NamedTuple):
    """sigma: standard deviation of the perturbations, in weight units.
    learning_rate: the optimiser's step size.
    weight_decay: decoupled decay, the centre times (1 - learning_rate * weight_decay) each step (0 disables).
    """

    sigma: float = 0.1
    learning_rate: float = 0.03
    weight_decay: float = 0.0


class ESInfo(NamedTuple):
    """num_parents: () int32, always 0: no member survives a generation, only the centre (a field every
    algorithm's info has, for logging). num_valid: () int32 members with a finite fitness.
    gradient_norm: () L2 norm of the fitness-gradient estimate g."""

    num_parents: jax.Array
    num_valid: jax.Array
    gradient_norm: jax.Array


class ESState(NamedTuple):
    """centre: one `MaskedNetwork` (hidden_mask all True), the mean of the search distribution.
    opt_state: the optimiser's state over the weights and biases (`WEIGHTS`). generation: () int32 steps taken."""

    centre: MaskedNetwork
    opt_state: optax.OptState
    generation: jax.Array


def centred_ranks(fitness: jax.Array) -> jax.Array:
    """(P,) fitness to maximise -> (P,) ranks scaled to [-0.5, 0.5]; NaN lowest, ties share their mean rank
    (so an all-equal or all-NaN population gives all zeros)."""
    f = jnp.where(jnp.isnan(fitness), -jnp.inf, fitness)
    below = jnp.sum(f[None, :] < f[:, None], axis=1)
    ties = jnp.sum(f[None, :] == f[:, None], axis=1) - 1
    twice_centred = 2 * below + ties - (f.shape[0] - 1)  # an integer: all ties give exactly 0
    return twice_centred / (2.0 * max(f.shape[0] - 1, 1))


def ask(key: jax.Array, state: ESState, num_members: int, params: ESParams) -> MaskedNetwork:
    """`num_members` (even, static) networks: pairs centre + sigma eps (first half), centre - sigma eps (second
    half, same order), hidden units all on."""
    if num_members < 2 or num_members % 2:
        raise ValueError(f"antithetic sampling needs an even population >= 2, got {num_members}")
    half, centre = num_members // 2, state.centre
    # One PRNG call for every weight (each call inlines its own threefry hash, which costs compile time).
    means = weights(centre)
    bounds = np.cumsum([0, *(mean.size for mean in means)])
    noise = jax.random.normal(key, (half, int(bounds[-1])), centre.w_in.dtype)

    def pairs(eps: jax.Array, mean: jax.Array) -> jax.Array:
        step = params.sigma * eps.reshape(half, *mean.shape)
        return jnp.concatenate([mean + step, mean - step])

    genes = {name: pairs(noise[:, a:b], mean) for name, a, b, mean in zip(WEIGHTS, bounds[:-1], bounds[1:], means)}
    mask = jnp.broadcast_to(centre.hidden_mask, (num_members, *centre.hidden_mask.shape))
    return MaskedNetwork(hidden_mask=mask, **genes)


def init(
    key: jax.Array, population: MaskedNetwork, params: ESParams, optimiser_fn: OptimiserFn = optax.adam
) -> tuple[ESState, MaskedNetwork]:
    """Centre on member 0 of `population` (P members, e.g. the paper's step 2.0 draw), all hidden units on;
    returns the state and the first P members to evaluate."""
    first = jax.tree.map(lambda leaf: leaf[0], population)
    centre = first._replace(hidden_mask=jnp.ones_like(first.hidden_mask, dtype=bool))
    opt_state = optimiser_fn(params.learning_rate).init(weights(centre))
    state = ESState(centre, opt_state, jnp.int32(0))
    return state, ask(key, state, population.hidden_mask.shape[0], params)


def fitness_gradient(centre: MaskedNetwork, population: MaskedNetwork, fitness: jax.Array, sigma) -> tuple:
    """g = sum_i rank_i eps_i / (P sigma) over the weights and biases, with eps_i = (member_i - centre) / sigma: the
    evaluated members themselves carry their noise, so `step` needs no stored sample."""
    ranks = centred_ranks(fitness)
    num_members = fitness.shape[0]

    def one(mean: jax.Array, members: jax.Array) -> jax.Array:
        return jnp.tensordot(ranks.astype(mean.dtype), members - mean, axes=1) / (num_members * sigma**2)

    return jax.tree.map(one, weights(centre), weights(population))


def step(
    key: jax.Array,
    state: ESState,
    population: MaskedNetwork,
    objectives: jax.Array,
    params: ESParams,
    optimiser_fn: OptimiserFn = optax.adam,
) -> tuple[ESState, MaskedNetwork, ESInfo]:
    """One generation: `population` (P members, as `ask` made them) was evaluated to `objectives` (P, 2) TO
    MINIMISE (-fitness, hidden units). Steps the centre up the fitness and samples the next P members."""
    fitness = -objectives[:, 0]
    g = fitness_gradient(state.centre, population, fitness, params.sigma)
    current = weights(state.centre)
    loss_grad = jax.tree.map(jnp.negative, g)  # optax minimises
    updates, opt_state = optimiser_fn(params.learning_rate).update(loss_grad, state.opt_state, current)
    decay = jax.tree.map(lambda w: -params.learning_rate * params.weight_decay * w, current)
    genes = optax.apply_updates(optax.apply_updates(current, updates), decay)
    new_state = ESState(state.centre._replace(**dict(zip(WEIGHTS, genes))), opt_state, state.generation + 1)
    info = ESInfo(
        num_parents=jnp.int32(0),
        num_valid=jnp.sum(~jnp.isnan(fitness)).astype(jnp.int32),
        gradient_norm=optax.tree.norm(g),
    )
    return new_state, ask(key, new_state, fitness.shape[0], params), info


def best(state: ESState) -> MaskedNetwork:
    """The current best guess: the centre of the distribution (one network, hidden units all on)."""
    return state.centre
