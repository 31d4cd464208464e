"""Does a member's score depend on what else is in its batch? The same members, on the same episodes, scored in
batches of three shapes: the paper's (10 repeats), the same 10 with 30 more repeats after them (40 repeats), and
the paper's batch vmapped four times (the shape PDE's refill rounds take at `optimiser.refill_rounds_per_call` 4).
Prints one JSON object: the device, and for each shape whether its first 10 repeats' objectives equal the paper
batch's bit for bit, with the largest difference.

    python benchmarks/batch_shape.py [CONFIG] [KEY=VALUE ...]    (default configs/phototaxis.yaml)
"""

from __future__ import annotations

import json
import sys

import jax
import numpy as np

from mjx_khepera._src.config.traced import static_part
from mjx_khepera._src.evolution.generation import init_evolution, objectives, split_keys
from mjx_khepera._src.evolution.settings import run_plan, run_settings
from mjx_khepera._src.experiment import load_experiment
from mjx_khepera._src.sim.arena import mjx_model


def scored(config: str, overrides: list[str], repeats: int):
    """(the evaluation's keys, first population, settings, jitted scorer) at `repeats` repeats."""
    cfg = load_experiment(config, [*overrides, f"optimiser.repeats={repeats}"])
    plan = run_plan(cfg)
    env = static_part(cfg.env)
    model, settings, e = mjx_model(env), run_settings(plan), init_evolution(plan)
    _, k_eval, _ = split_keys(e)
    return k_eval, e.population, settings, lambda k, p, s: objectives(k, model, p, s, env)[0]


def compare(a: np.ndarray, b: np.ndarray) -> dict:
    return {"bitwise_equal": bool(np.array_equal(a, b, equal_nan=True)),
            "max_abs_diff": float(np.nanmax(np.abs(a - b))),
            "members_differing": int(np.sum(np.any(a != b, axis=-1)))}  # fmt: skip


def main(argv: list[str]) -> None:
    config = argv[0] if argv and argv[0].endswith(".yaml") else "configs/phototaxis.yaml"
    overrides = [a for a in argv if a != config]
    keys, population, settings, score = scored(config, overrides, 10)
    paper = np.asarray(jax.jit(score)(keys, population, settings))
    again = np.asarray(jax.jit(score)(keys, population, settings))
    keys40, population40, settings40, _ = scored(config, overrides, 40)
    wide = np.asarray(jax.jit(score)(keys40, population40, settings40))[:10]
    four = jax.tree.map(lambda x: jax.numpy.stack([x] * 4), (keys, population))
    rounds = np.asarray(jax.jit(jax.vmap(score, (0, 0, None)))(*four, settings))
    d = jax.devices()[0]
    print(json.dumps({
        "device": f"{d.platform}: {d.device_kind}", "jax": jax.__version__, "config": config, "overrides": overrides,
        "paper_batch": "10 repeats x 30 members x 5 episodes", "same_program_again": compare(again, paper),
        "40_repeats_first_10": compare(wide, paper), "vmapped_4_first": compare(rounds[0], paper),
        "vmapped_4_copies_agree": compare(rounds[3], rounds[0]),
    }, indent=1))  # fmt: skip


if __name__ == "__main__":
    main(sys.argv[1:])
