"""Library baselines: evosax's (Lange 2023) OpenAI-ES, CMA-ES and SNES, each as an `Algorithm`.

They search the weights and biases of a fixed network with every hidden unit on, like our `es` baseline, so
they answer the same question ("what does the Pareto search over hidden units buy?") with implementations we
did not write. evosax is optional (`pip install -e ".[evosax]"`); this module imports it only when an algorithm
is first used, and says how to install it when it is missing.

The genome's weights are flattened into evosax's vector (w_in, w_out, b_hidden, b_out, in that order) and back.
evosax minimises, and so do `pde` objectives: the fitness handed to `tell` is objectives[:, 0] (= -fitness),
with NaN (a diverged simulation) replaced by +inf, the worst a minimiser can see.

Tunables, traced like every algorithm's (`LibraryESParams`): sigma, the initial search standard deviation
(OpenAI-ES keeps it constant), and learning_rate, OpenAI-ES's Adam step (CMA-ES and SNES adapt their own steps
and use evosax's defaults). The defaults are our ES's, so that `evosax_open_es` and `es` are the same algorithm
(tests/pde/test_pde_library.py checks one step of each against the other on the same members).
"""

from __future__ import annotations

import importlib
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import optax
from jax.flatten_util import ravel_pytree

from pde.genome import WEIGHTS, MaskedNetwork, weights

STRATEGIES = {"open_es": "Open_ES", "cma_es": "CMA_ES", "snes": "SNES"}  # our name -> evosax's class


class LibraryESParams(NamedTuple):
    """sigma: the initial standard deviation of the search distribution, in weight units.
    learning_rate: OpenAI-ES's Adam step size (CMA-ES and SNES adapt theirs)."""

    sigma: float = 0.1
    learning_rate: float = 0.03


class LibraryESState(NamedTuple):
    """strategy: evosax's state (a pytree); generation: () int32 steps taken."""

    strategy: Any
    generation: jax.Array


class LibraryESInfo(NamedTuple):
    """num_parents: () int32, always 0 (no member survives, only the distribution). num_valid: () int32 members
    with a finite fitness."""

    num_parents: jax.Array
    num_valid: jax.Array


def evosax_module():
    """evosax.algorithms, or an ImportError that says how to install it."""
    try:
        return importlib.import_module("evosax.algorithms")
    except ImportError as error:
        raise ImportError("the evosax baselines need evosax: pip install -e '.[evosax]' (it brings flax)") from error


def _strategy(name: str, num_members: int, template: MaskedNetwork, params: LibraryESParams):
    """evosax's strategy object and its params for one run; `template` is one network (its shapes)."""
    cls = getattr(evosax_module(), STRATEGIES[name])
    solution = ravel_pytree(weights(template))[0]
    if name == "open_es":
        strategy = cls(
            num_members,
            solution,
            optimizer=optax.adam(params.learning_rate),
            std_schedule=optax.constant_schedule(params.sigma),
        )
        return strategy, strategy.default_params
    strategy = cls(num_members, solution)
    return strategy, strategy.default_params.replace(std_init=jnp.asarray(params.sigma, solution.dtype))


def _members(flat: jax.Array, template: MaskedNetwork) -> MaskedNetwork:
    """(P, D) evosax vectors -> P networks with every hidden unit on."""
    unravel = ravel_pytree(weights(template))[1]
    genes = jax.vmap(unravel)(flat)
    mask = jnp.ones((flat.shape[0], *template.hidden_mask.shape), bool)
    return MaskedNetwork(hidden_mask=mask, **dict(zip(WEIGHTS, genes)))


def make(name: str):
    """init, step of evosax's `name` ("open_es", "cma_es", "snes") with the `Algorithm` signatures."""

    def init(key: jax.Array, population: MaskedNetwork, params: LibraryESParams):
        """Centre on member 0 of `population`; returns the state and the first P members to evaluate."""
        template = jax.tree.map(lambda leaf: leaf[0], population)
        num_members = population.hidden_mask.shape[0]
        strategy, es_params = _strategy(name, num_members, template, params)
        k_init, k_ask = jax.random.split(key)
        state = strategy.init(k_init, ravel_pytree(weights(template))[0], es_params)
        flat, state = strategy.ask(k_ask, state, es_params)
        return LibraryESState(state, jnp.int32(0)), _members(flat, template)

    def step(key: jax.Array, state: LibraryESState, population: MaskedNetwork, objectives, params):
        """Tell evosax the evaluated members' objectives[:, 0] (to minimise), ask the next P."""
        template = jax.tree.map(lambda leaf: leaf[0], population)
        strategy, es_params = _strategy(name, population.hidden_mask.shape[0], template, params)
        flat = jax.vmap(lambda *w: ravel_pytree(w)[0])(*weights(population))
        loss = jnp.where(jnp.isnan(objectives[:, 0]), jnp.inf, objectives[:, 0])
        k_tell, k_ask = jax.random.split(key)
        inner, _ = strategy.tell(k_tell, flat, loss, state.strategy, es_params)
        flat, inner = strategy.ask(k_ask, inner, es_params)
        info = LibraryESInfo(jnp.int32(0), jnp.sum(jnp.isfinite(objectives[:, 0])).astype(jnp.int32))
        return LibraryESState(inner, state.generation + 1), _members(flat, template), info

    return init, step
