"""The control step's kernel count, read from XLA's optimised program: the loop body is found by its trip count,
free instructions are not counted, and the CPU program's count of the phototaxis step is pinned, so that a change
that adds kernels to the step shows here."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import pytest

import mjx_khepera
from mjx_khepera._src.bench.kernels import control_step_kernels, loop_body_kernels, stage

# Measured on the 2-core development CPU, jax 0.10.2, phototaxis at batch 8, 20 control steps, with the step's
# short reductions written out (sim.short_axis): 150 with the noise drawn inside the step, the default (113 fusions,
# 30 copies, 7 dots), and 114.4 with it drawn in blocks of 10 (env.sim.noise_block 16); 2026-12-24. Before the
# reductions were written out: 160 and 121.4.
CPU_STEP_KERNELS = {1: 150, 16: 115}


def test_the_loop_body_is_found_by_its_trip_count_and_its_kernels_counted():
    def scan(x):
        return jax.lax.scan(lambda c, _: (jnp.sin(c) @ c + 1.0, None), x, None, length=7)[0]

    hlo = jax.jit(scan).lower(jnp.ones((4, 4))).compile().as_text()
    counted = loop_body_kernels(hlo, 7)
    assert sum(counted.values()) >= 1 and not {"parameter", "tuple", "get-tuple-element"} & set(counted)
    assert loop_body_kernels(hlo, 8) == {}


@pytest.mark.parametrize("block", sorted(CPU_STEP_KERNELS))
def test_the_cpu_control_step_launches_no_more_kernels_than_measured(block: int):
    env = mjx_khepera.make("phototaxis", sim__episode_s=0.64, sim__noise_block=block)
    found = control_step_kernels(env.cfg, 8)
    assert found["backend"] == "cpu" and found["batch"] == 8 and found["block"] == min(block, 10)
    assert 0 < found["kernels"] <= CPU_STEP_KERNELS[block], found
    assert sum(found["by_stage"].values()) == pytest.approx(found["kernels"], abs=0.1)
    assert {"keys", "collision", "network", "sums"} <= set(found["by_stage"]), found["by_stage"]
    assert len(found["named"]) == found["every_step"]  # each kernel of the step named by its stage and operation
    assert {line.split()[0] for line in found["named"]} <= {*found["by_stage"]}
    assert any(line.startswith("collision ") and "/collision/" in line for line in found["named"]), found["named"]


def test_a_kernel_is_told_by_the_innermost_stage_it_was_traced_in():
    line = '%f = f32[8] fusion(%a), metadata={op_name="jit(evaluate)/vmap()/while/body/drive/noise/add"}'
    assert stage(line) == "noise"
    assert stage(line.replace("/noise", "")) == "drive"
    assert stage(line.replace("/drive/noise", "")) == "score"
    assert stage("%c = f32[8] copy(%a)") == "unnamed"
