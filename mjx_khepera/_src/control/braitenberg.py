"""Hand-wired Braitenberg vehicles as the paper's masked controller.

Braitenberg (1984, "Vehicles") wires sensors straight to wheels: a sensor that excites the wheel on its own side
turns the vehicle away from what it senses, one that excites the opposite wheel turns it towards it. Here the wiring
is written into a `MaskedNetwork` (Chin & Teo 2008, Section II, Fig. 1), so a hand-set vehicle runs through the very
rollout an evolved controller runs through. The network has no biases: hidden unit 0 gets no input weights and so
sits at sigmoid(0) = 0.5, a constant that sets the resting wheel speeds. Every other unit's output weights act on its
departure from its value at rest (no obstacle in sight, darkness), so at rest the vehicle cruises at `cruise`.
`one_unit_seeker` is the exception: the smallest network the paper's fronts hold, one hidden unit, with the output
biases setting its cruise.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import jax.numpy as jnp
import numpy as np

from mjx_khepera._src.config import EnvConfig
from mjx_khepera._src.control.network import NUM_OUTPUTS
from mjx_khepera._src.tasks import task_of
from pde.genome import MaskedNetwork

LEFT_IR, FRONT_IR, RIGHT_IR, REAR_IR = (0, 1), (2, 3), (4, 5), (6, 7)  # indices into the 8 Khepera sensors
RF_INPUT = 8  # rf_localization's ninth input, the RF signal


class Unit(NamedTuple):
    """One hidden unit: input index -> weight, and its weights to the (left, right) wheel outputs."""

    inputs: dict[int, float]
    wheels: tuple[float, float]


def _logit_drive(cruise: tuple[float, float], forward: bool = False) -> np.ndarray:
    """The outputs' pre-activations that give wheel commands `cruise`: logit((cruise + 1) / 2) under the signed
    wheel drive, logit(cruise) under the forward-only one (`ControllerConfig.wheel_drive`)."""
    output = np.asarray(cruise, np.float32) if forward else (1 + np.asarray(cruise, np.float32)) / 2
    if not np.all((output > 0) & (output < 1)):
        raise ValueError(f"vehicle: cruise {cruise} is outside the wheel drive's range")
    return np.log(output / (1 - output))


def vehicle(
    cfg: EnvConfig, units: Sequence[Unit], cruise: tuple[float, float] = (0.6, 0.6), rest: np.ndarray | None = None
) -> MaskedNetwork:
    """A `MaskedNetwork` of cfg.controller.num_hidden units: a bias unit, `units`, the rest switched off (and no
    biases: the wiring works with or without them).

    cruise: the (left, right) wheel commands at rest, in (-1, 1) (in (0, 1) under the forward-only wheel drive);
    rest: the (num_inputs,) input with nothing sensed (default zeros).
    """
    num_in, num_hidden, controller = task_of(cfg).num_inputs, cfg.controller.num_hidden, cfg.controller
    if (controller.hidden_activation, controller.output_activation) != ("sigmoid", "sigmoid"):
        raise ValueError("vehicle: needs logistic hidden and output units (env.controller)")
    if len(units) + 1 > num_hidden:
        raise ValueError(f"vehicle: needs num_hidden >= {len(units) + 1}")
    w_in, w_out = np.zeros((num_in, num_hidden), np.float32), np.zeros((num_hidden, NUM_OUTPUTS), np.float32)
    for h, unit in enumerate(units, start=1):
        for i, weight in unit.inputs.items():
            w_in[i, h] = weight
        w_out[h] = unit.wheels
    rest = np.zeros(num_in, np.float32) if rest is None else np.asarray(rest, np.float32)
    at_rest = 1.0 / (1.0 + np.exp(-(rest @ w_in)))  # each unit's activation at rest
    forward = controller.wheel_drive == "forward"
    w_out[0] = 2.0 * (_logit_drive(cruise, forward) - at_rest[1:] @ w_out[1:])  # unit 0 sits at 0.5
    mask = np.arange(num_hidden) <= len(units)
    zeros = lambda n: jnp.zeros(n, jnp.float32)  # noqa: E731
    return MaskedNetwork(
        jnp.asarray(w_in), jnp.asarray(w_out), jnp.asarray(mask), zeros(num_hidden), zeros(NUM_OUTPUTS)
    )


def wall_follower(
    cfg: EnvConfig, gain: float = 4.0, turn: float = 12.0, cruise: tuple[float, float] = (0.75, 0.9)
) -> MaskedNetwork:
    """rf_localization inputs. In free space it curves left (cruise: right wheel faster); IR on one side speeds up
    that side's wheel (turn away) and IR ahead turns it right, so it keeps a wall on its left and goes round the
    arena clockwise. The RF signal inhibits both wheels (Braitenberg's vehicle 1, inhibited): it slows down in the
    signal source area and comes to rest where the signal saturates (S = 50, 0.14 m from the emitter)."""
    side = lambda ids: {i: gain for i in ids}
    rf_gain = 3.0
    saturated = 1.0 / (1.0 + np.exp(-rf_gain)) - 0.5  # the RF unit's departure from rest at S = 50
    units = [
        Unit(side(LEFT_IR), (turn, -turn)),
        Unit(side(RIGHT_IR), (-turn, turn)),
        Unit(side(FRONT_IR), (turn, -turn)),
        Unit({RF_INPUT: rf_gain}, tuple(-_logit_drive(cruise, cfg.controller.wheel_drive == "forward") / saturated)),
    ]
    return vehicle(cfg, units, cruise)


def light_seeker(
    cfg: EnvConfig, gain: float = 10.0, turn: float = 6.0, cruise: tuple[float, float] = (0.6, 0.6)
) -> MaskedNetwork:
    """phototaxis inputs (light / 500: 1 dark, ~0 bright). Without biases a unit fed by dark readings alone would
    saturate, so each unit sees a contrast: left minus right turns it towards the brighter side (Braitenberg's
    vehicle 2b, crossed excitation) and rear minus front spins it round when the light is behind."""
    left, right, front = LEFT_IR + FRONT_IR[:1], FRONT_IR[1:] + RIGHT_IR, (1, 2, 3, 4)
    contrast = lambda plus, minus: {**{i: gain / len(plus) for i in plus}, **{i: -gain / len(minus) for i in minus}}
    units = [
        Unit(contrast(right, left), (-turn, turn)),  # right darker than left: speed up the right wheel
        Unit(contrast(front, REAR_IR), (turn, -turn)),  # front darker than rear: spin clockwise
    ]
    return vehicle(cfg, units, cruise, rest=np.ones(task_of(cfg).num_inputs))


def one_unit_seeker(
    cfg: EnvConfig, gain: float = 10.0, turn: float = 6.0, cruise: tuple[float, float] = (0.6, 0.6)
) -> MaskedNetwork:
    """phototaxis inputs: a light seeker of ONE hidden unit, the size of most of the paper's Pareto solutions
    ("in most of the cases, only a hidden neuron is involved", Section VI.A). The unit sees left minus right
    (Braitenberg's vehicle 2b, crossed) and the output biases set the cruise, so it needs `controller.biases`;
    with the light behind it, both sides read alike and it drives straight on until the light comes round."""
    controller = cfg.controller
    if not controller.biases:
        raise ValueError("one_unit_seeker: needs output biases (env.controller.biases) to set its cruise")
    if (controller.hidden_activation, controller.output_activation) != ("sigmoid", "sigmoid"):
        raise ValueError("one_unit_seeker: needs logistic hidden and output units (env.controller)")
    num_in, num_hidden = task_of(cfg).num_inputs, controller.num_hidden
    left, right = LEFT_IR + FRONT_IR[:1], FRONT_IR[1:] + RIGHT_IR
    w_in, w_out = np.zeros((num_in, num_hidden), np.float32), np.zeros((num_hidden, NUM_OUTPUTS), np.float32)
    w_in[list(right), 0], w_in[list(left), 0] = gain / len(right), -gain / len(left)
    w_out[0] = (-turn, turn)  # right darker than left: speed up the right wheel, turn left
    at_rest = 0.5  # the unit's activation when both sides read alike (dark everywhere: a zero contrast)
    b_out = _logit_drive(cruise, controller.wheel_drive == "forward") - at_rest * w_out[0]
    mask = np.arange(num_hidden) < 1
    return MaskedNetwork(
        jnp.asarray(w_in), jnp.asarray(w_out), jnp.asarray(mask), jnp.zeros(num_hidden, jnp.float32), jnp.asarray(b_out)
    )
