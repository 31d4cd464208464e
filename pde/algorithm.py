"""The interface every optimiser meets: pure functions of fixed shapes and a NamedTuple of tunables with their
defaults (as evosax's strategies have, though evosax splits a step into ask and tell), written for one run and
vmapped over repeats (leading axis) by the caller:

    state, population = algorithm.init(key, population, params)
    state, population, info = algorithm.step(key, state, population, objectives, params)

`init` takes the P-member initial population (Chin & Teo 2008, step 2.0) and returns the first one to evaluate;
`step` takes the evaluated population with its (P, 2) objectives TO MINIMISE (-fitness, hidden units) and returns
the next one. State and info are NamedTuples of arrays (no keys); every info has `num_parents`, () int32.
`default_params()` is the params NamedTuple at its defaults; an experiment sets fields of it by name
(`optimiser.params`). `PDE` is the elitist PDE-EMO (Abbass, Sarker & Newton 2001) in this shape.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import jax

from pde.emo import step as pde_step
from pde.genome import MaskedNetwork
from pde.params import PDEParams


class Algorithm(NamedTuple):
    """init(key, population, params) -> (state, population); step(key, state, population, objectives, params)
    -> (state, population, info); default_params() -> the algorithm's params NamedTuple with its defaults."""

    init: Callable[..., tuple[Any, MaskedNetwork]]
    step: Callable[..., tuple[Any, MaskedNetwork, Any]]
    default_params: Callable[[], Any]


class PDEState(NamedTuple):
    """The elitist PDE-EMO keeps nothing beyond its population: an empty state."""


def _pde_init(key: jax.Array, population: MaskedNetwork, params: PDEParams) -> tuple[PDEState, MaskedNetwork]:
    del key, params
    return PDEState(), population


def _pde_step(key: jax.Array, state: PDEState, population: MaskedNetwork, objectives: jax.Array, params: PDEParams):
    """`pde.step` with the paper's operator (following `params`), as an `Algorithm` step; info is `pde.StepInfo`."""
    population, info = pde_step(key, population, objectives, params)
    return state, population, info


PDE = Algorithm(_pde_init, _pde_step, PDEParams)
