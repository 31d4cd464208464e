"""PDEParams.parent_selection: Pareto dominance ("pareto", the default) or the paper's step 3.2 definition,
"optimal in at least one objective" ("extremes"), on hand-made objectives; the default's parents are exactly
those of the Pareto layering the step used before the setting existed; one compile serves both selections."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from pde_testing import POP, real_step, traced_params

from pde.emo import label_parents, parent_cap, prune_crowded, select_parents
from pde.params import PARENT_SELECTIONS, PDEParams
from pde.pareto import extreme_layers, nondominated_ranks

NAN = np.nan
# (-fitness, hidden units) TO MINIMISE. A and B tie for the best fitness, C and D for the fewest hidden units;
# E is Pareto non-dominated but optimal in neither objective; F is dominated; G diverged (NaN fitness) with the
# fewest hidden units.
MIXED = np.array([[-0.9, 5], [-0.9, 7], [-0.5, 1], [-0.2, 1], [-0.8, 3], [-0.1, 9], [NAN, 1]], np.float32)
# A is best in both objectives: alone in the first layer under either reading, so step 3.2 tops up.
LONE_BEST = np.array([[-1.0, 1], [-0.5, 3], [-0.7, 4], [-0.3, 2], [-0.1, 6]], np.float32)


def params(selection: str, **overrides) -> PDEParams:
    return traced_params(parent_selection=PARENT_SELECTIONS.index(selection), **overrides)


select = jax.jit(select_parents)


def chosen(objectives: np.ndarray, selection: str, **overrides) -> set[int]:
    mask, _, _ = select(jnp.asarray(objectives), params(selection, **overrides))
    return set(np.flatnonzero(np.asarray(mask)).tolist())


def test_extreme_layers_on_hand_made_objectives() -> None:
    np.testing.assert_array_equal(np.asarray(extreme_layers(jnp.asarray(MIXED))), [0, 0, 0, 0, 1, 2, 3])
    # LONE_BEST: {A}; then C (fittest left) and D (fewest left); then B; then E.
    np.testing.assert_array_equal(np.asarray(extreme_layers(jnp.asarray(LONE_BEST))), [0, 2, 1, 1, 3])


def test_both_selections_pick_the_expected_members() -> None:
    no_cap = {"max_parent_fraction": 1.0}
    assert chosen(MIXED, "pareto", **no_cap) == {0, 2, 4}  # A, C, E: nobody dominates them
    assert chosen(MIXED, "extremes", **no_cap) == {0, 1, 2, 3}  # A, B (fittest), C, D (fewest), never E nor G
    # Fewer than three in the first layer: the next layers are added whole (step 3.2.1).
    assert chosen(LONE_BEST, "pareto", **no_cap) == {0, 1, 2, 3}  # A, then the layer B, C, D
    assert chosen(LONE_BEST, "extremes", **no_cap) == {0, 2, 3}  # A, then C and D (optimal among the rest)


def test_the_cap_applies_to_the_extremes_as_to_the_pareto_set() -> None:
    # Eight members with one hidden unit each, fitness 0.1 ... 0.8: every one has the fewest hidden units, so all
    # are "optimal in at least one objective"; the cap keeps max(3, floor(0.5 * 8)) = 4 of them, pruning the most
    # crowded, so the two ends of the fitness range stay.
    objectives = np.stack([-np.linspace(0.1, 0.8, 8), np.ones(8)], axis=1).astype(np.float32)
    extremes = chosen(objectives, "extremes")
    assert len(extremes) == 4 and {0, 7} <= extremes
    # Under Pareto dominance the fittest dominates all: layers 7, 6, 5, ... and the top-up stops at three.
    assert chosen(objectives, "pareto") == {5, 6, 7}


def previous_select_parents(objectives: jax.Array, p: PDEParams):
    """The step's parent labelling as it was written before parent_selection existed: the reference."""
    ranks = nondominated_ranks(objectives)
    labelled = label_parents(ranks)
    mask = prune_crowded(objectives, labelled, ranks, parent_cap(ranks.shape[0], p))
    return mask, ranks, jnp.sum(labelled) - jnp.sum(mask)


def test_the_default_is_the_previous_pareto_selection_bit_for_bit() -> None:
    rng = np.random.default_rng(0)
    objectives = rng.integers(0, 5, size=(100, POP, 2)).astype(np.float32)  # many ties and duplicates
    objectives[rng.random((100, POP)) < 0.05] = np.nan
    default = traced_params()
    assert int(default.parent_selection) == PARENT_SELECTIONS.index("pareto") == PDEParams().parent_selection
    both = jax.vmap(lambda o, p: (select_parents(o, p), previous_select_parents(o, p)), (0, None))
    new, old = jax.jit(both)(jnp.asarray(objectives), default)
    for a, b in zip(new, old, strict=True):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))


@pytest.mark.parametrize("selection", PARENT_SELECTIONS)
def test_a_step_keeps_exactly_the_selected_parents(selection: str) -> None:
    """Through the whole (jitted) step: one compile for both codes, elites untouched, the rest refilled."""
    rng = np.random.default_rng(1)
    population = jnp.asarray(rng.random((POP, 5), np.float32))
    objectives = np.stack([-rng.random(POP), rng.integers(1, 6, POP)], axis=1).astype(np.float32)
    new, info = real_step(jax.random.key(0), population, jnp.asarray(objectives), params(selection))
    expected = np.asarray(select(jnp.asarray(objectives), params(selection))[0])
    np.testing.assert_array_equal(np.asarray(info.parent_mask), expected)
    np.testing.assert_array_equal(np.asarray(new)[expected], np.asarray(population)[expected])
    assert np.all(np.asarray(new)[~expected] != np.asarray(population)[~expected])
    if selection == "extremes":  # every parent is optimal in an objective, or from a top-up layer
        layers = np.asarray(extreme_layers(jnp.asarray(objectives)))
        assert layers[expected].max() <= np.sort(layers)[2]


def test_a_higher_parent_floor_labels_whole_next_layers_until_it_is_reached():
    """Step 3.2 adds layers until three parents; `min_parents` raises that floor (a diagnostic of the breeding)."""
    ranks = jnp.array([0, 0, 1, 2, 2, 2, 3, 4, 5, 6])
    np.testing.assert_array_equal(label_parents(ranks), ranks <= 1)  # the paper's three: the front and layer 1
    np.testing.assert_array_equal(label_parents(ranks, 5), ranks <= 2)  # five: layer 2 comes whole (six members)
    assert int(parent_cap(30, PDEParams(min_parents=15))) == 15 and int(parent_cap(30, PDEParams(min_parents=20))) == 20
