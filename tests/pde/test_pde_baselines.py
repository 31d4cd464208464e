"""The single-objective baselines (OpenAI-ES, weighted-sum DE): each improves a toy objective, is deterministic per
key, equal under jit and under vmap over repeats, and survives NaN fitness (a diverged simulation)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from pde.baselines import (
    ES,
    PDE,
    WEIGHTED_DE,
    Algorithm,
    ESParams,
    PDEState,
    WeightedDEParams,
    centred_ranks,
    es,
    weighted_de,
)
from pde.emo import step as pde_step
from pde.genome import MaskedNetwork, hidden_units_used, init_population
from pde.params import PDEParams

POP, NUM_INPUTS, NUM_HIDDEN, NUM_OUTPUTS = 30, 8, 15, 2  # the paper's population and hidden units
NUM_REPEATS = 2  # runs batched on a leading axis, as the robot side batches its repeats
USEFUL = 4  # useful_units_objectives: the behaviour stops improving after this many useful hidden units
_K_IN, _K_OUT = jax.random.split(jax.random.key(42))
TARGET_IN = jax.random.normal(_K_IN, (NUM_INPUTS, NUM_HIDDEN))
TARGET_OUT = jax.random.normal(_K_OUT, (NUM_HIDDEN, NUM_OUTPUTS))


def quadratic_objectives(population: MaskedNetwork) -> jax.Array:
    """(-fitness, hidden units), fitness = -(squared distance of the weights to a fixed target network)."""
    fitness = -jnp.sum((population.w_in - TARGET_IN) ** 2, axis=(-2, -1))
    fitness = fitness - jnp.sum((population.w_out - TARGET_OUT) ** 2, axis=(-2, -1))
    return jnp.stack([-fitness, hidden_units_used(population).astype(fitness.dtype)], axis=-1)


def useful_units_objectives(population: MaskedNetwork) -> jax.Array:
    """The toy of test_pde_toy: behaviour = min(useful units, USEFUL), a used unit useful when its weight from
    input 0 exceeds 1 and its weight to output 0 is positive. Best weighted score: USEFUL units, all useful."""
    useful = population.hidden_mask & (population.w_in[..., 0, :] > 1.0) & (population.w_out[..., 0] > 0.0)
    behaviour = jnp.minimum(jnp.sum(useful, axis=-1), USEFUL).astype(jnp.float32)
    return jnp.stack([-behaviour, hidden_units_used(population).astype(jnp.float32)], axis=-1)


def traced(params):
    """Params with array leaves of fixed dtypes, so every setting reuses one compile."""
    return type(params)(*(jnp.asarray(v, jnp.int32 if isinstance(v, int) else jnp.float32) for v in params))


ES_PARAMS = traced(ESParams())
DE_PARAMS = traced(WeightedDEParams(weight=0.1))  # a penalty the toy's unit counts feel
PARAMS = {"es": ES_PARAMS, "weighted_de": DE_PARAMS}


class Compiled:
    """One algorithm's jitted functions over a batch of repeats, as the robot side runs them, on its toy objective:
    `start(keys, params) -> (states, first populations)` and `generation(keys, states, populations, params,
    diverged) -> (states, next populations, info, objectives)`, which evaluates (NaN fitness where `diverged`,
    a (repeats, P) bool) and steps. One compile each, shared by every test."""

    def __init__(self, algorithm: Algorithm, objective_fn) -> None:
        def generation(key, state, population, params, diverged):
            objectives = objective_fn(population)
            objectives = objectives.at[:, 0].set(jnp.where(diverged, jnp.nan, objectives[:, 0]))
            return *algorithm.step(key, state, population, objectives, params), objectives

        self.algorithm, self.objective_fn = algorithm, objective_fn
        self.start = jax.jit(jax.vmap(lambda k, params: start(k, algorithm, params), (0, None)))
        self.generation = jax.jit(jax.vmap(generation, (0, 0, 0, None, 0)))

    def run(self, key: jax.Array, params, num_generations: int):
        """NUM_REPEATS runs: (states, last populations, (best fitness, mean hidden units) per generation and
        repeat, of the population evaluated in it). Python loops over generations, as evolve.py does."""
        k_start, k_generations = jax.random.split(key)
        states, populations = self.start(jax.random.split(k_start, NUM_REPEATS), params)
        valid = jnp.zeros((NUM_REPEATS, POP), bool)
        evaluated = []
        for keys in jax.random.split(
            k_generations, (num_generations, NUM_REPEATS)
        ):  # one eager split for all (each costs ms)
            states, populations, _, objectives = self.generation(keys, states, populations, params, valid)
            evaluated.append(objectives)
        evaluated = jnp.stack(evaluated)
        return states, populations, (jnp.max(-evaluated[..., 0], axis=-1), jnp.mean(evaluated[..., 1], axis=-1))


def start(key: jax.Array, algorithm: Algorithm, params) -> tuple:
    """(state, first population) of one run from the paper's step 2.0 draw."""
    k_init, k_alg = jax.random.split(key)
    return algorithm.init(k_alg, init_population(k_init, POP, NUM_INPUTS, NUM_HIDDEN, NUM_OUTPUTS), params)


@pytest.fixture(scope="module")
def compiled() -> dict[str, Compiled]:
    return {"es": Compiled(ES, quadratic_objectives), "weighted_de": Compiled(WEIGHTED_DE, useful_units_objectives)}


def first(tree):
    """Repeat 0 of a batched pytree."""
    return jax.tree.map(lambda x: x[0], tree)


def assert_trees_equal(a, b, exact: bool = True) -> None:
    for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b), strict=True):
        if exact or x.dtype == bool:
            np.testing.assert_array_equal(np.asarray(x), np.asarray(y))
        else:
            np.testing.assert_allclose(np.asarray(x), np.asarray(y), rtol=1e-5, atol=1e-6)


def all_finite(tree) -> bool:
    return all(
        bool(jnp.all(jnp.isfinite(leaf))) for leaf in jax.tree.leaves(tree) if jnp.issubdtype(leaf.dtype, jnp.floating)
    )


# ------------------------------------------------------------------------------------------------ ES


def test_centred_ranks_nan_lowest_ties_shared() -> None:
    ranks = centred_ranks(jnp.array([jnp.nan, 1.0, 3.0, 1.0, jnp.nan]))
    np.testing.assert_allclose(ranks, np.array([0.5, 2.5, 4.0, 2.5, 0.5]) / 4 - 0.5)
    np.testing.assert_array_equal(centred_ranks(jnp.full((6,), jnp.nan)), np.zeros(6))


def test_es_population_is_antithetic_with_every_unit_on(compiled, key) -> None:
    states, populations = compiled["es"].start(jax.random.split(key, NUM_REPEATS), ES_PARAMS)
    state, population = first(states), first(populations)
    half, centre = POP // 2, state.centre
    for members, mean in ((population.w_in, centre.w_in), (population.w_out, centre.w_out)):
        np.testing.assert_allclose(
            members[:half] + members[half:], np.broadcast_to(2 * mean, members[:half].shape), atol=1e-5
        )
    assert bool(jnp.all(population.hidden_mask)) and bool(jnp.all(es.best(state).hidden_mask))
    with pytest.raises(ValueError, match="even"):
        es.ask(key, state, POP - 1, ES_PARAMS)


def test_es_improves_the_quadratic(compiled, key) -> None:
    centres_before = compiled["es"].start(jax.random.split(jax.random.split(key)[0], NUM_REPEATS), ES_PARAMS)[0].centre
    states, _, (best_fitness, _) = compiled["es"].run(key, ES_PARAMS, 100)
    before = -np.asarray(jax.vmap(quadratic_objectives)(centres_before)[:, 0])
    after = -np.asarray(jax.vmap(quadratic_objectives)(jax.vmap(es.best)(states))[:, 0])
    print("ES centre fitness", before, "->", after)
    # Fitness is minus a squared distance: the centre has come 60% of the way to the target in every repeat.
    assert np.all(after > 0.4 * before), (before, after)
    assert np.all(np.asarray(best_fitness[-1]) > 0.4 * np.asarray(best_fitness[0]))


def test_es_nan_fitness_never_reaches_the_parameters(compiled, key) -> None:
    keys = jax.random.split(key, NUM_REPEATS)
    states, populations = compiled["es"].start(keys, ES_PARAMS)
    # Repeat 0: every third member diverged; repeat 1: all of them.
    diverged = jnp.stack([jnp.arange(POP) % 3 == 0, jnp.ones((POP,), bool)])
    new_states, new_populations, info, _ = compiled["es"].generation(keys, states, populations, ES_PARAMS, diverged)
    assert all_finite((new_states, new_populations))
    np.testing.assert_array_equal(np.asarray(info.num_valid), POP - np.asarray(diverged).sum(axis=1))
    # All NaN: no fitness gradient, so the centre stays put (Adam's step of a zero gradient is exactly zero)...
    assert float(info.gradient_norm[1]) == 0.0 and float(info.gradient_norm[0]) > 0.0
    assert_trees_equal(states.centre.w_in[1], new_states.centre.w_in[1])
    # ... but for the decoupled weight decay, which shrinks it by (1 - learning_rate * weight_decay).
    decaying = ES_PARAMS._replace(weight_decay=jnp.float32(0.5))
    decayed = compiled["es"].generation(keys, states, populations, decaying, diverged)[0].centre.w_in[1]
    np.testing.assert_allclose(decayed, states.centre.w_in[1] * (1 - 0.03 * 0.5), rtol=1e-6)


# ---------------------------------------------------------------------------------------- weighted DE


def test_weighted_de_improves_and_prunes_hidden_units(compiled) -> None:
    run = compiled["weighted_de"].run
    states, _, (_, mean_hidden) = run(jax.random.key(1), DE_PARAMS, 60)
    # The optimum of fitness - 0.1 hidden: USEFUL units on, all useful.
    np.testing.assert_allclose(np.asarray(states.best_score), USEFUL - 0.1 * USEFUL, rtol=1e-6)
    np.testing.assert_array_equal(np.asarray(hidden_units_used(jax.vmap(weighted_de.best)(states))), USEFUL)
    assert np.all(np.asarray(mean_hidden[-1]) < np.asarray(mean_hidden[0]) - 2.0), mean_hidden[[0, -1]]
    # Without the penalty the same search keeps many more units (nothing prunes them).
    free_states, _, (_, free_hidden) = run(jax.random.key(1), DE_PARAMS._replace(weight=jnp.float32(0.0)), 60)
    np.testing.assert_array_equal(np.asarray(free_states.best_score), USEFUL)
    assert np.all(np.asarray(free_hidden[-1]) > np.asarray(mean_hidden[-1]) + 2.0), (free_hidden[-1], mean_hidden[-1])


def test_weighted_de_keeps_the_best_half_and_ranks_nan_worst(compiled, key) -> None:
    keys = jax.random.split(key, NUM_REPEATS)
    generation = compiled["weighted_de"].generation
    states, populations = compiled["weighted_de"].start(keys, DE_PARAMS)
    # Repeat 0 as evaluated; repeat 1 with all but 5 members diverged (NaN): those 5 are then the parents.
    diverged = jnp.stack([jnp.zeros((POP,), bool), jnp.arange(POP) < POP - 5])
    new_states, children, info, objectives = generation(keys, states, populations, DE_PARAMS, diverged)
    scores = np.asarray(jax.vmap(weighted_de.weighted_scores, (0, None))(objectives, DE_PARAMS.weight))
    kept = np.asarray(info.parent_mask)
    assert kept[0].sum() == POP // 2 and scores[0][kept[0]].min() >= scores[0][~kept[0]].max()
    np.testing.assert_array_equal(kept[1], ~np.asarray(diverged[1]))
    assert_trees_equal(jax.tree.map(lambda x: x[kept], children), jax.tree.map(lambda x: x[kept], populations))
    np.testing.assert_allclose(np.asarray(new_states.best_score), scores.max(axis=1), rtol=1e-6)
    assert all_finite((new_states, children)) and np.all(np.asarray(hidden_units_used(children)) >= 1)
    # Every member diverged: DE still takes three parents, and nothing becomes non-finite.
    _, children, info, _ = generation(keys, states, populations, DE_PARAMS, jnp.ones_like(diverged))
    np.testing.assert_array_equal(np.asarray(info.num_parents), 3)
    assert all_finite(children)


# ------------------------------------------------------------------------------------------- both


@pytest.mark.parametrize("name", ["es", "weighted_de"])
def test_deterministic_per_key(name, compiled) -> None:
    run = lambda key: compiled[name].run(key, PARAMS[name], 5)
    once = run(jax.random.key(3))
    assert_trees_equal(once, run(jax.random.key(3)))
    other = run(jax.random.key(4))
    assert not np.array_equal(np.asarray(once[1].w_in), np.asarray(other[1].w_in))
    assert not np.array_equal(np.asarray(once[1].w_in[0]), np.asarray(once[1].w_in[1]))  # repeats differ


@pytest.mark.parametrize("name", ["es", pytest.param("weighted_de", marks=pytest.mark.slow)])
def test_jitted_vmap_equals_an_unjitted_loop_over_repeats(name, compiled, key) -> None:
    """jit == no jit and vmap == loop at once: the batched, jitted generation against the plain step per repeat."""
    algorithm, params = compiled[name].algorithm, PARAMS[name]
    keys = jax.random.split(key, NUM_REPEATS)
    states, populations = compiled[name].start(keys, params)
    valid = jnp.zeros((NUM_REPEATS, POP), bool)
    for k in jax.random.split(jax.random.key(5), 2):
        step_keys = jax.random.split(k, NUM_REPEATS)
        *batched, objectives = compiled[name].generation(step_keys, states, populations, params, valid)
        for r in range(NUM_REPEATS):
            one = jax.tree.map(lambda x, r=r: x[r], (states, populations, objectives))
            unjitted = algorithm.step(step_keys[r], *one, params)
            assert_trees_equal(unjitted, jax.tree.map(lambda x, r=r: x[r], tuple(batched)), exact=False)
        states, populations, _ = batched


def test_pde_adapter_is_pde_step(key) -> None:
    params = traced(PDEParams())
    population = init_population(key, POP, NUM_INPUTS, NUM_HIDDEN, NUM_OUTPUTS)
    objectives = jax.random.normal(jax.random.fold_in(key, 1), (POP, 2))
    state, same = PDE.init(key, population, params)
    assert same is population and bool(jnp.all(state.members)) and not bool(jnp.any(state.placement.vacant))
    assert bool(jnp.all(state.placement.main_parent == -1))  # a new population: every slot a member, none on trial
    # The adapter's outputs are pde.step's, and its state carries the step's placement and judged members.
    new_state, adapted, info = PDE.step(key, state, population, objectives, params)
    direct, direct_info = pde_step(key, population, objectives, params)
    for a, b in zip(jax.tree.leaves((adapted, info)), jax.tree.leaves((direct, direct_info))):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    for a, b in zip(jax.tree.leaves(new_state), jax.tree.leaves(PDEState(info.placement, info.members))):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
