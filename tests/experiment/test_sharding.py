"""Scale-out on one host: with 4 fake CPU devices the batch is really split, and the run's summary is that of
one device. XLA's device count is fixed at start-up, so the check runs in a fresh interpreter."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

SCRIPT = textwrap.dedent(
    """
    import dataclasses, json, sys
    import jax, jax.numpy as jnp
    from mjx_khepera._src.experiment import load_experiment
    from mjx_khepera._src.experiment.pipeline import run_experiment
    from mjx_khepera._src.episode.rollout import device_mesh, evaluate
    from mjx_khepera._src.sim.arena import make_world
    from mjx_khepera._src.config import static_part
    from mjx_khepera._src.sim.arena import mjx_model as make_model
    from mjx_khepera._src.episode.model_params import model_params
    from pde.genome import init_population

    out = sys.argv[1]
    tiny = ["optimiser.generations=2", "env.sim.episode_s=3.2", "evaluation.robustness=[]", "optimiser.repeats=2"]
    summaries = {}
    for devices in (1, 4):
        cfg = load_experiment(sys.argv[2], tiny + [f"devices={devices}"])
        summaries[devices] = run_experiment(cfg, f"{out}/d{devices}", progress=False)
    mesh = device_mesh(4)
    genomes = init_population(jax.random.key(0), 10, 9, 15, 2)
    world = jax.tree.map(lambda x: jnp.broadcast_to(jnp.asarray(x), (10,) + jnp.shape(x)), make_world(cfg.env))
    run = lambda k, g, w, p: evaluate(k, make_model(cfg.env), g, w, p, static_part(cfg.env), mesh=mesh)
    stats, _ = jax.jit(run)(jax.random.key(1), genomes, world, model_params(cfg.env))
    print(json.dumps({
        "devices": jax.device_count(),
        "same": {f.name: getattr(summaries[1], f.name) == getattr(summaries[4], f.name)
                 for f in dataclasses.fields(summaries[1]) if f.name not in ("timing", "config")},
        "timing_devices": [summaries[d].timing.device for d in (1, 4)],
        "shards": len({s.device for s in stats.first_reach_s.addressable_shards}),
    }))
    """
)


def fake_cpu_devices(count: int) -> dict[str, str]:
    """A child interpreter's environment with `count` XLA:CPU devices, the tests' own XLA flags kept."""
    flags = f"{os.environ.get('XLA_FLAGS', '')} --xla_force_host_platform_device_count={count}".strip()
    return dict(os.environ, XLA_FLAGS=flags, JAX_PLATFORMS="cpu")


@pytest.mark.slow
def test_four_fake_devices_give_the_one_device_summary(tmp_path):
    env = fake_cpu_devices(4)
    smoke = Path(__file__).parents[2] / "configs" / "smoke.yaml"
    result = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(tmp_path), str(smoke)], env=env, capture_output=True, text=True, timeout=900
    )
    assert result.returncode == 0, result.stderr[-3000:]
    report = json.loads(result.stdout.strip().splitlines()[-1])
    assert report["devices"] == 4
    assert report["shards"] == 4, "the batch was not split across the devices"
    assert all(report["same"].values()), report["same"]


LAYOUTS = textwrap.dedent(
    """
    import json
    import jax, numpy as np
    from jax.sharding import Mesh, NamedSharding, PartitionSpec
    import mjx_khepera

    env = mjx_khepera.make("rf_localization", sim__episode_s=0.64)
    genomes = env.init_population(jax.random.key(0), 4)
    mesh = Mesh(np.array(jax.devices()), ("batch",))
    layouts = {
        "default": genomes,
        "device 1": jax.device_put(genomes, jax.devices()[1]),
        "sharded": jax.device_put(genomes, NamedSharding(mesh, PartitionSpec("batch"))),
    }
    fitness = {name: np.asarray(env.evaluate(jax.random.key(1), g)[0].fitness).tolist() for name, g in layouts.items()}
    mixed = layouts["default"]._replace(w_in=layouts["device 1"].w_in)
    try:
        env.evaluate(jax.random.key(1), mixed)
        refused = None
    except ValueError as error:
        refused = str(error)
    print(json.dumps({"fitness": fitness, "refused": refused}))
    """
)


@pytest.mark.slow
def test_every_device_layout_of_the_genomes_is_served_or_refused_in_one_line():
    """Genomes on the default device, on another one, or sharded over two give the same episodes; genomes whose
    arrays lie on different devices are refused in one short line."""
    env = fake_cpu_devices(2)
    result = subprocess.run([sys.executable, "-c", LAYOUTS], env=env, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    report = json.loads(result.stdout.strip().splitlines()[-1])
    fitness = report["fitness"]
    assert fitness["device 1"] == fitness["default"] and fitness["sharded"] == fitness["default"], fitness
    assert report["refused"].startswith("evaluate: the genomes' arrays lie on different devices (")
    assert len(report["refused"]) < 200
