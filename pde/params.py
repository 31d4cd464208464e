"""Tunables of the elitist PDE-EMO (Chin & Teo 2008, Table 1; Abbass, Sarker & Newton, CEC 2001).

`PDEParams` is a NamedTuple pytree of numbers that may vary per run, so a batch of settings can be vmapped.
Sizes (population, hidden units, dimension) are never here: they are the arrays' shapes.
"""

from __future__ import annotations

from typing import NamedTuple

# `PDEParams.parent_selection` codes, in order: how step 3.1-3.2 labels the parents.
PARENT_SELECTIONS = ("pareto", "extremes")
# `PDEParams.acceptance` codes, in order: when a child takes its place in the population (`pde.emo`).
ACCEPTANCES = ("every_child", "dominates", "dominates_next")
# `PDEParams.on_bound` codes, in order: what a slot still vacant after `max_rounds` refill rounds holds.
ON_BOUND = ("vacant", "last_child")
# `PDEParams.trial_episodes` codes, in order: which episodes score a child of "dominates".
TRIAL_EPISODES = ("parents", "fresh")


class PDEParams(NamedTuple):
    """crossover_rate: probability that a unit (network) or a variable (real vector) is crossed (Table 1: 0.7).
    mutation_rate: probability that a weight is perturbed or a bit flipped, and the standard deviation of the
        weight perturbation N(0, mutation_rate) (Table 1: 0.01).
    max_parent_fraction: the parent set (non-dominated members kept) is capped at
        max(3, floor(max_parent_fraction * population)); beyond it the most crowded are pruned (Abbass 2001).
        1.0 is the paper taken literally: when every member is non-dominated no child is made.
    min_hidden: a network child with fewer hidden units on is repaired by switching on random ones; 0 disables.
        Ignored by real-vector genomes.
    parent_selection: an index into PARENT_SELECTIONS (an int, traced: a sweep can vary it in one program), the
        meaning of "non-dominated" in steps 3.1-3.2:
        0 "pareto": no other member is at least as good in every objective and better in one (Pareto dominance,
            Abbass 2001's PDE; ties share a layer);
        1 "extremes": the paper's own words in step 3.2, "a solution is considered as non-dominated if it is optimal
            in at least one objective": the member(s) with the best behaviour and every member with the fewest
            hidden units. Ties: every member that shares an objective's best value is optimal in it (all members
            with the fewest hidden units count whatever their fitness, and so do all members tied for the best
            fitness), duplicates included. The next layers (step 3.2.1, while there are fewer than three parents)
            apply the same definition to the members not yet labelled. NaN rows are optimal in nothing while a
            valid member is left (see `pde.pareto`).
        Both are capped by max_parent_fraction in the same way.
    min_parents: step 3.2's floor on the parent set: whole next layers are labelled until at least this many
        members are (3, the paper's, "since the Differential Evolution algorithm requires at least three parents").
        A higher floor breeds from more members than the paper's algorithm does: a diagnostic, not a reading.
    acceptance: an index into ACCEPTANCES, when a child is placed (Section III: "the new trial vector will replace
        the randomly selected base vector only if it is better [25]"; [25], Abbass, Sarker & Newton 2001, step
        2(d)iv: "if the child dominates the main parent, place it into the population", repeated until the
        population is full):
        0 "every_child": every deleted slot takes one child, whatever it scores;
        1 "dominates": Abbass's rule. Each refill round breeds children for the vacant slots and evaluates them in
            one call; a slot takes its first child that dominates the child's main parent (as the parent scored
            in this generation's step 3.1); rounds repeat until no slot is vacant or `max_rounds` have run;
        2 "dominates_next": every child is placed, and judged at the next generation's step 3.1 against its main
            parent scored in the same evaluation: one that does not dominate it leaves its slot vacant (never a
            parent, never tested), to be bred again. No evaluation beyond step 3.1's.
    max_rounds: the bound on "dominates"' refill rounds a generation (Abbass's loop has none: a noisy fitness can
        keep a slot from ever being filled). Choice: 4, so a generation costs at most five evaluations of the
        population; a batch of runs pays its slowest run's rounds, so the bound is nearly always what it costs.
    on_bound: an index into ON_BOUND, for "dominates": a slot still vacant after `max_rounds` stays 0 "vacant" (no
        member: never a parent, never tested, bred again at the next generation) or takes 1 "last_child", the last
        child bred for it, as "every_child" would.
    trial_episodes: an index into TRIAL_EPISODES, for "dominates": a child is scored on 0 "parents", the episodes
        its main parent was scored on in this generation's step 3.1 (the same starts and noise streams: a paired
        comparison), or on 1 "fresh" episodes of its own. A problem without episodes (ZDT) ignores it.
    """

    crossover_rate: float = 0.7
    mutation_rate: float = 0.01
    max_parent_fraction: float = 0.5
    min_hidden: int = 1
    parent_selection: int = 0
    min_parents: int = 3
    acceptance: int = 0
    max_rounds: int = 4
    on_bound: int = 0
    trial_episodes: int = 0
