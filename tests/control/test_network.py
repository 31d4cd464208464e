"""The masked controller: switched-off units contribute nothing; numpy and JAX compute the same function."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjx_khepera._src.config import ControllerConfig
from mjx_khepera._src.control.network import ControllerParams, control, hidden_layer, network_outputs
from pde.genome import MaskedNetwork, init_masked_network

FAMILIES = [(h, o, b) for h in ("sigmoid", "tanh") for o in ("sigmoid", "tanh") for b in (False, True)]


def params_for(hidden: str = "sigmoid", output: str = "sigmoid", biases: bool = False):
    return ControllerParams.from_config(ControllerConfig(hidden_activation=hidden, output_activation=output,
                                                         biases=biases))  # fmt: skip


@pytest.mark.parametrize("family", FAMILIES)
def test_masked_off_units_change_nothing(key, family):
    params = params_for(*family)
    genome = init_masked_network(key, 9, 15, 2)
    inputs = jax.random.uniform(jax.random.key(1), (50, 9))
    off = ~genome.hidden_mask
    scrambled = genome._replace(
        w_in=jnp.where(off[None, :], 100.0, genome.w_in),
        w_out=jnp.where(off[:, None], -100.0, genome.w_out),
        b_hidden=jnp.where(off, 100.0, genome.b_hidden),
    )
    before = network_outputs(jnp, genome, inputs, params)
    after = network_outputs(jnp, scrambled, inputs, params)
    np.testing.assert_array_equal(before, after)
    assert jnp.all(hidden_layer(jnp, genome, inputs, params)[:, off] == 0.0)


def test_on_units_do_change_the_output(key):
    genome = init_masked_network(key, 9, 15, 2)._replace(hidden_mask=jnp.ones(15, bool))
    inputs = jax.random.uniform(jax.random.key(1), (9,))
    moved = genome._replace(w_out=genome.w_out.at[0].add(1.0))
    params = params_for()
    assert not np.allclose(network_outputs(jnp, genome, inputs, params), network_outputs(jnp, moved, inputs, params))


def test_biases_count_only_when_on(key):
    genome = init_masked_network(key, 9, 15, 2)._replace(hidden_mask=jnp.ones(15, bool))
    inputs = jax.random.uniform(jax.random.key(1), (9,))
    shifted = genome._replace(b_hidden=genome.b_hidden + 1.0, b_out=genome.b_out - 1.0)
    off, on = params_for(biases=False), params_for(biases=True)
    np.testing.assert_array_equal(control(jnp, genome, inputs, off), control(jnp, shifted, inputs, off))
    assert not np.allclose(control(jnp, genome, inputs, on), control(jnp, shifted, inputs, on))


def test_activations_are_what_they_say(key):
    """Logistic outputs drive at 2 o - 1, tanh outputs at o; tanh hidden units are tanh of the net input."""
    genome = init_masked_network(key, 9, 15, 2)._replace(hidden_mask=jnp.ones(15, bool))
    inputs = jax.random.uniform(jax.random.key(1), (9,))
    pre = inputs @ genome.w_in
    np.testing.assert_allclose(hidden_layer(jnp, genome, inputs, params_for("tanh")), jnp.tanh(pre), rtol=1e-6)
    hidden = 1 / (1 + jnp.exp(-pre))
    out = hidden @ genome.w_out
    np.testing.assert_allclose(control(jnp, genome, inputs, params_for()), 2 / (1 + jnp.exp(-out)) - 1, atol=1e-6)
    np.testing.assert_allclose(control(jnp, genome, inputs, params_for(output="tanh")), jnp.tanh(out), atol=1e-6)


def test_no_hidden_unit_means_standing_still(key):
    genome = init_masked_network(key, 8, 15, 2)._replace(hidden_mask=jnp.zeros(15, bool))
    np.testing.assert_allclose(control(jnp, genome, jnp.ones(8), params_for()), 0.0)  # 2 * 0.5 - 1 = no speed


@pytest.mark.parametrize("family", FAMILIES)
def test_numpy_equals_jax_and_batches_broadcast(key, family):
    params = params_for(*family)
    genomes = jax.vmap(lambda k: init_masked_network(k, 9, 15, 2))(jax.random.split(key, 4))
    inputs = np.asarray(jax.random.uniform(jax.random.key(2), (4, 9)))
    as_numpy = MaskedNetwork(*(np.asarray(x) for x in genomes))
    batched_params = jax.tree.map(lambda x: np.broadcast_to(x, (4,) + np.shape(x)), params)
    batched = control(np, as_numpy, inputs, batched_params)
    single = np.stack([control(jnp, jax.tree.map(lambda x: x[i], genomes), inputs[i], params) for i in range(4)])
    np.testing.assert_allclose(batched, single, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("output", ["sigmoid", "tanh"])
def test_the_forward_wheel_drive_maps_the_outputs_range_onto_no_reversing(key, output):
    """Paper Section VIII: the robots "did not ... directly rotate backwards". Forward drive: a logistic output o
    drives at o, a tanh output at (o + 1) / 2; the signed drive's commands are those of before, bit for bit."""
    genome = init_masked_network(key, 9, 15, 2)._replace(hidden_mask=jnp.ones(15, bool))
    inputs = jax.random.uniform(jax.random.key(1), (64, 9)) * 4.0
    signed = ControllerParams.from_config(ControllerConfig(output_activation=output))
    forward = ControllerParams.from_config(ControllerConfig(output_activation=output, wheel_drive="forward"))
    outputs = network_outputs(jnp, genome, inputs, signed)
    expected = outputs if output == "sigmoid" else (outputs + 1.0) / 2.0
    np.testing.assert_allclose(control(jnp, genome, inputs, forward), expected, atol=1e-6)
    assert float(jnp.min(control(jnp, genome, inputs, forward))) >= 0.0
    back = 2.0 * outputs - 1.0 if output == "sigmoid" else outputs
    np.testing.assert_array_equal(control(jnp, genome, inputs, signed), back)
