"""The paper's masked 3-layer feed-forward controller (Section II, Fig. 1), for numpy or jax.numpy.

Inputs are the normalised sensor values, up to 15 hidden units each gated by a bit, two outputs that set the left
and right wheel speeds. A switched-off hidden unit is multiplied by zero, so it contributes exactly nothing.
The family is traced (`ControllerParams`): hidden and output activations, logistic or tanh, and biases on or off
(the paper names no activation, and Fig. 1's chromosome holds only the two weight matrices and the bits; see
`config.ControllerConfig`). Under the "signed" wheel drive a logistic output o drives its wheel at (2 o - 1) x the
maximum speed, so 0.5 stands still, a tanh output at o x the maximum; under the "forward" drive the output's range
maps onto [0, 1] x the maximum (o itself for a logistic output): the robot cannot reverse.
"""

from __future__ import annotations

from typing import Any

from mjx_khepera._src.config import ControllerConfig
from mjx_khepera._src.config.traced import traced_params
from pde.genome import MaskedNetwork

NUM_OUTPUTS = 2  # the left and right wheel (Section II)


class ControllerParams(traced_params("ControllerParams", ControllerConfig)):
    """The network family, one field per traced field of `ControllerConfig` (add leading axes for a batch), each
    () bool: hidden_activation and output_activation tanh (else logistic), wheel_drive "forward" (outputs onto
    [0, 1], else "signed": onto [-1, 1]), biases on."""

    __slots__ = ()

    @classmethod
    def from_config(cls, controller: ControllerConfig) -> ControllerParams:
        return cls.of(controller)


def sigmoid(xp: Any, x: Any) -> Any:
    """Logistic function in a form that is stable for large |x| in numpy and JAX alike."""
    return 0.5 * (xp.tanh(0.5 * x) + 1.0)


def _activation(xp: Any, x: Any, use_tanh: Any) -> Any:
    return xp.where(xp.asarray(use_tanh)[..., None], xp.tanh(x), sigmoid(xp, x))


def _layer(xp: Any, x: Any, weights: Any, bias: Any, params: ControllerParams) -> Any:
    """x (..., n) @ weights (..., n, m), plus the bias (..., m) where biases are on."""
    on = xp.asarray(params.biases, x.dtype)[..., None]
    return xp.matmul(x[..., None, :], weights)[..., 0, :] + on * bias


def hidden_layer(xp: Any, genome: MaskedNetwork, inputs: Any, params: ControllerParams) -> Any:
    """Masked hidden activations (..., num_hidden) for inputs (..., num_inputs); switched-off units are exactly 0.
    Leading axes of inputs, genome and params broadcast (numpy batches worlds; JAX vmaps one network)."""
    pre = _layer(xp, inputs, genome.w_in, genome.b_hidden, params)
    return _activation(xp, pre, params.hidden_activation) * genome.hidden_mask.astype(pre.dtype)


def network_outputs(xp: Any, genome: MaskedNetwork, inputs: Any, params: ControllerParams) -> Any:
    """The two outputs (left, right wheel): in (0, 1) for logistic outputs, (-1, 1) for tanh."""
    hidden = hidden_layer(xp, genome, inputs, params)
    return _activation(xp, _layer(xp, hidden, genome.w_out, genome.b_out, params), params.output_activation)


def wheel_command(xp: Any, outputs: Any, params: ControllerParams) -> Any:
    """Normalised wheel speeds from the outputs: the output's range onto [-1, 1] ("signed" drive) or onto [0, 1]
    ("forward": no reversing)."""
    tanh = xp.asarray(params.output_activation)[..., None]
    signed = xp.where(tanh, outputs, 2.0 * outputs - 1.0)
    return xp.where(xp.asarray(params.wheel_drive)[..., None], 0.5 * (signed + 1.0), signed)


def control(xp: Any, genome: MaskedNetwork, inputs: Any, params: ControllerParams) -> Any:
    """One control decision: the inputs (..., num_inputs) to wheel commands (..., 2) in [-1, 1]."""
    return wheel_command(xp, network_outputs(xp, genome, inputs, params), params)
