"""evosax's strategies as `Algorithm`s: our OpenAI-ES and evosax's take the same step from the same members, each
strategy improves the quadratic toy under jit and vmap over repeats, and NaN fitness never reaches the search."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

pytest.importorskip("evosax", reason="the evosax extra is not installed")

from pde.baselines import ES, ESParams, library  # noqa: E402
from pde.genome import init_population, weights  # noqa: E402
from tests.pde.test_pde_baselines import NUM_HIDDEN, NUM_INPUTS, NUM_OUTPUTS, POP, quadratic_objectives  # noqa: E402

PARAMS = library.LibraryESParams(jnp.float32(0.1), jnp.float32(0.03))


def population(key):
    return init_population(key, POP, NUM_INPUTS, NUM_HIDDEN, NUM_OUTPUTS, min_hidden=1)


def test_one_open_es_step_is_our_es_step():
    """Same centre, same evaluated members, distinct fitness: the Adam step on the centred-rank gradient is the
    same in both implementations (to float32 rounding)."""
    k_pop, k_init, k_step = jax.random.split(jax.random.key(3), 3)
    ours, members = ES.init(k_init, population(k_pop), ESParams())
    init, _ = library.make("open_es")
    theirs, _ = init(k_init, population(k_pop), PARAMS)
    objectives = quadratic_objectives(members)
    ours, _, _ = ES.step(k_step, ours, members, objectives, ESParams())
    strategy, es_params = library._strategy("open_es", POP, ours.centre, PARAMS)
    flat = jax.vmap(lambda *w: jax.flatten_util.ravel_pytree(w)[0])(*weights(members))
    theirs, _ = strategy.tell(k_step, flat, objectives[:, 0], theirs.strategy, es_params)
    centre = jax.flatten_util.ravel_pytree(weights(ours.centre))[0]
    np.testing.assert_allclose(np.asarray(theirs.mean), np.asarray(centre), rtol=0, atol=1e-6)
    assert float(jnp.max(jnp.abs(centre - flat[0]))) > 1e-3  # the step moved the centre


@pytest.mark.parametrize("name", sorted(library.STRATEGIES))
def test_each_strategy_improves_the_quadratic_under_jit_and_vmap(name):
    init, step = library.make(name)
    repeats = 2
    keys = jax.random.split(jax.random.key(0), repeats)
    params = jax.tree.map(lambda x: jnp.stack([x] * repeats), PARAMS)

    @jax.jit
    def run(keys, params):
        def one(key, params):
            k_pop, k_init, k_loop = jax.random.split(key, 3)
            state, members = init(k_init, population(k_pop), params)
            first = quadratic_objectives(members)[:, 0]

            def generation(carry, k):
                state, members = carry
                state, members, info = step(k, state, members, quadratic_objectives(members), params)
                return (state, members), info.num_valid

            (_, members), valid = jax.lax.scan(generation, (state, members), jax.random.split(k_loop, 60))
            return first, quadratic_objectives(members)[:, 0], valid

        return jax.vmap(one)(keys, params)

    first, last, valid = run(keys, params)
    assert np.all(np.asarray(valid) == POP)
    assert np.all(np.median(np.asarray(last), axis=1) < 0.8 * np.median(np.asarray(first), axis=1)), name


def test_nan_fitness_never_reaches_the_search():
    init, step = library.make("cma_es")
    state, members = init(jax.random.key(1), population(jax.random.key(2)), PARAMS)
    objectives = quadratic_objectives(members).at[:5, 0].set(jnp.nan)
    state, members, info = step(jax.random.key(4), state, members, objectives, PARAMS)
    assert int(info.num_valid) == POP - 5
    assert all(bool(jnp.all(jnp.isfinite(leaf))) for leaf in jax.tree.leaves(members))
    assert bool(jnp.all(members.hidden_mask))


def test_a_missing_evosax_is_a_config_error_naming_the_key(monkeypatch):
    from mjx_khepera._src.config import ConfigError
    from mjx_khepera._src.experiment import load_experiment

    def missing():
        raise ImportError("the evosax baselines need evosax: pip install -e '.[evosax]' (it brings flax)")

    monkeypatch.setattr(library, "evosax_module", missing)
    with pytest.raises(ConfigError, match=r"optimiser.algorithm: evosax_snes .*pip install"):
        load_experiment("configs/smoke.yaml", ["optimiser.algorithm=evosax_snes"])
