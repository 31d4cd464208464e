"""PDE's acceptance (Section III: the trial vector replaces the base vector "only if it is better [25]"; Abbass,
Sarker & Newton 2001: a child is placed only if it dominates its main parent): a child that does not dominate its
main parent is never placed, the parents are untouched, the evaluations are counted; on ZDT1 and a toy front."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from pde_testing import DIM, POP, VARIATION, traced_params

from pde.emo import full_placement, step
from pde.params import ACCEPTANCES, ON_BOUND, TRIAL_EPISODES
from pde.pareto import dominates
from pde.problems import get_problem

ZDT1 = get_problem("zdt1")


def zdt1(key, population, episodes_of=None):
    return ZDT1.evaluate(key, population)


def params(acceptance: str, on_bound: str = "vacant", max_rounds: int = 8):
    return traced_params(
        acceptance=ACCEPTANCES.index(acceptance), on_bound=ON_BOUND.index(on_bound), max_rounds=max_rounds
    )


@jax.jit
def zdt1_step(key, population, objectives, params, placement):
    return step(key, population, objectives, params, VARIATION, evaluate=zdt1, placement=placement)


def start(seed: int) -> tuple[jax.Array, jax.Array]:
    population = jnp.asarray(np.random.default_rng(seed).random((POP, DIM), np.float32))
    return population, zdt1(None, population)


@pytest.mark.parametrize("seed", range(6))
def test_a_placed_child_dominates_its_main_parent_and_the_parents_stay(seed: int) -> None:
    population, objectives = start(seed)
    new, info = zdt1_step(jax.random.key(seed), population, objectives, params("dominates"), full_placement(POP))
    kept, vacant = np.asarray(info.parent_mask), np.asarray(info.placement.vacant)
    np.testing.assert_array_equal(np.asarray(new)[kept], np.asarray(population)[kept])  # parents untouched
    placed = ~kept & ~vacant
    main = np.asarray(info.parent_indices)[:, 0]
    assert np.all(kept[main[placed]]) and np.all(main[kept] == -1)
    child_scores = np.asarray(zdt1(None, new))
    assert np.all(np.asarray(dominates(child_scores[placed], np.asarray(objectives)[main[placed]])))
    assert not np.any(vacant & kept)
    rounds = int(info.rounds)
    assert 1 <= rounds <= 8 and int(info.evaluations) == POP * rounds  # every round scores one child a slot
    assert rounds == 8 or not vacant.any()  # a slot is left vacant only at the bound


def test_a_child_not_better_than_its_main_parent_is_never_placed() -> None:
    """An evaluation under which no child can dominate (every child scores worse than any member): every deleted
    slot stays vacant after the bound, none takes a child, and `last_child` places one anyway."""
    population, objectives = start(0)
    worst = lambda key, x, episodes_of: jnp.full((x.shape[0], 2), 10.0)  # noqa: E731
    run = jax.jit(lambda p: step(jax.random.key(1), population, objectives, p, VARIATION, evaluate=worst))
    new, info = run(params("dominates", max_rounds=3))
    kept = np.asarray(info.parent_mask)
    np.testing.assert_array_equal(np.asarray(info.placement.vacant), ~kept)
    assert int(info.rounds) == 3 and int(info.evaluations) == 3 * POP
    np.testing.assert_array_equal(np.asarray(new)[kept], np.asarray(population)[kept])
    anyway, info_anyway = run(params("dominates", "last_child", 3))
    assert not np.asarray(info_anyway.placement.vacant).any()
    assert np.all(np.asarray(anyway)[~kept] != np.asarray(population)[~kept])  # children, not the old members


def test_a_vacant_slot_is_no_member_next_generation() -> None:
    population, objectives = start(3)
    worst = lambda key, x, episodes_of: jnp.full((x.shape[0], 2), 10.0)  # noqa: E731
    p = params("dominates", max_rounds=1)
    new, info = step(jax.random.key(0), population, objectives, p, VARIATION, evaluate=worst)
    vacant = np.asarray(info.placement.vacant)
    assert vacant.any()
    again, info2 = step(jax.random.key(1), new, zdt1(None, new), p, VARIATION, evaluate=zdt1, placement=info.placement)
    np.testing.assert_array_equal(np.asarray(info2.members), ~vacant)
    assert not np.any(np.asarray(info2.parent_mask) & vacant)  # never a parent


def test_every_child_evaluates_nothing_and_matches_the_step_without_an_evaluation() -> None:
    population, objectives = start(1)
    key, p = jax.random.key(5), params("every_child")
    with_evaluate, info = step(key, population, objectives, p, VARIATION, evaluate=zdt1)
    without, _ = step(key, population, objectives, p, VARIATION)
    np.testing.assert_array_equal(np.asarray(with_evaluate), np.asarray(without))
    assert int(info.evaluations) == 0 and int(info.rounds) == 0 and not np.asarray(info.placement.vacant).any()


def test_dominates_needs_an_evaluation() -> None:
    population, objectives = start(1)
    with pytest.raises(ValueError, match="evaluate="):
        step(jax.random.key(0), population, objectives, params("dominates"), VARIATION)


def test_dominates_next_judges_the_children_at_the_next_evaluation() -> None:
    """Every child is placed; at the next step, a child whose objectives do not dominate its main parent's (both
    from that step's evaluation) holds no member: never a parent, bred again."""
    population, objectives = start(2)
    p = params("dominates_next")
    new, info = step(jax.random.key(0), population, objectives, p, VARIATION)
    kept, main = np.asarray(info.parent_mask), np.asarray(info.placement.main_parent)
    assert np.all(main[kept] == -1) and np.all(kept[main[~kept]])
    scores = np.asarray(zdt1(None, new))
    better = np.asarray(dominates(scores, scores[np.maximum(main, 0)]))
    _, judged = step(jax.random.key(1), new, jnp.asarray(scores), p, VARIATION, placement=info.placement)
    np.testing.assert_array_equal(np.asarray(judged.members), kept | better)
    assert not np.any(np.asarray(judged.parent_mask) & ~np.asarray(judged.members))


def test_trial_episodes_name_the_main_parent_to_replay() -> None:
    """ "parents": each child is scored on its main parent's episodes (episodes_of its slot); "fresh": on its own
    (-1). An evaluation that rewards exactly the replayed children tells which was asked for."""
    population, objectives = start(4)

    def rewards_replays(key, x, episodes_of):
        replayed = (episodes_of >= 0)[:, None]
        return jnp.where(replayed, objectives[jnp.maximum(episodes_of, 0)] - 1.0, 10.0)

    for name, filled in (("parents", True), ("fresh", False)):
        p = traced_params(acceptance=ACCEPTANCES.index("dominates"), trial_episodes=TRIAL_EPISODES.index(name))
        _, info = step(jax.random.key(0), population, objectives, p, VARIATION, evaluate=rewards_replays)
        vacant = np.asarray(info.placement.vacant)
        assert (not vacant.any() and int(info.rounds) == 1) if filled else vacant.any(), name


def test_pde_with_acceptance_runs_zdt1_with_members_on_the_front() -> None:
    from pde import init_real_population, run

    start_population = init_real_population(jax.random.key(0), POP, DIM, 0.0, 1.0)
    for name in ACCEPTANCES:
        p = traced_params(acceptance=ACCEPTANCES.index(name))
        result = jax.jit(lambda k, p=p: run(k, start_population, ZDT1.evaluate, p, 30, None, None, (0.0, 1.0)))(
            jax.random.key(1)
        )
        members = np.all(np.isfinite(np.asarray(result.objectives)), -1)
        assert members.sum() >= 3, name  # at least the parent set: a vacant slot is no member


@pytest.mark.parametrize("max_rounds", [1, 3, 8])
def test_refill_rounds_scored_together_give_the_rounds_scored_one_at_a_time(max_rounds: int) -> None:
    """rounds_per_call R breeds and scores R rounds in one call and judges them in turn: the same population,
    parents, vacancies and counts as one round a call, whether R divides max_rounds, exceeds it or not; rounds
    past the end (every slot filled) are thrown away uncounted."""
    population, objectives = start(7)

    def noisy_zdt1(key, x, episodes_of):  # a noisy score, so that rounds' keys must line up to agree
        return ZDT1.evaluate(key, x) + 0.05 * jax.random.normal(key, (x.shape[0], 2))

    def run(rounds_per_call: int):
        go = jax.jit(lambda p: step(jax.random.key(3), population, objectives, p, VARIATION, evaluate=noisy_zdt1,
                                    rounds_per_call=rounds_per_call))  # fmt: skip
        return go(params("dominates", max_rounds=max_rounds))

    one_new, one_info = run(1)
    assert 1 <= int(one_info.rounds) <= max_rounds
    for rounds_per_call in (2, 3, 8):
        new, info = run(rounds_per_call)
        np.testing.assert_array_equal(np.asarray(new), np.asarray(one_new))
        for name in ("parent_indices", "rounds", "evaluations"):
            np.testing.assert_array_equal(np.asarray(getattr(info, name)), np.asarray(getattr(one_info, name)))
        np.testing.assert_array_equal(np.asarray(info.placement.vacant), np.asarray(one_info.placement.vacant))


def test_an_evaluator_that_scores_rounds_itself_is_used_for_them() -> None:
    """`scored_rounds`: an evaluate with a `rounds` form scores R rounds through it, in one call (not a vmap over
    the one-round form), and the step is the one of one round a call."""
    population, objectives = start(11)
    calls = []

    def noisy(key, x, episodes_of):
        return ZDT1.evaluate(key, x) + 0.05 * jax.random.normal(key, (x.shape[0], 2))

    def rounds(keys, x, episodes_of):
        calls.append(keys.shape)  # at trace time: once per traced program
        return jnp.stack([noisy(k, xi, e) for k, xi, e in zip(keys, x, episodes_of)])

    noisy.rounds = rounds

    def run(rounds_per_call: int):
        go = jax.jit(lambda p: step(jax.random.key(5), population, objectives, p, VARIATION, evaluate=noisy,
                                    rounds_per_call=rounds_per_call))  # fmt: skip
        return go(params("dominates", max_rounds=4))

    (one, one_info), (four, four_info) = run(1), run(4)
    assert int(one_info.rounds) > 1 and calls == [(4,)]  # the rounds form, traced once; never at one a call
    np.testing.assert_array_equal(np.asarray(four), np.asarray(one))
    np.testing.assert_array_equal(np.asarray(four_info.evaluations), np.asarray(one_info.evaluations))
