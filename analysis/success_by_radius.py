"""Success at two radii, side by side: each run's tested controllers (its `evaluation.test_controllers`) from
--trials fresh random starts in the evolution world, every control step's pose kept, success read at the success
radius and at the lamp's saturation radius (the distance inside which a sensor facing the lamp reads its
brightest) from the same episodes, every start drawn beyond both. A definition of success is never chosen by the
rate it gives; this shows how much of a reading's rate the definition carries. Every variant of a sweep runs under
its own settings, in one program.

    python -m analysis.success_by_radius results/ablation/phototaxis_readings --out results/ablation/radii_64ms.md
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from mjx_khepera._src.config import static_part, variants
from mjx_khepera._src.episode.model_params import model_params
from mjx_khepera._src.episode.rollout import evaluate_with_keys
from mjx_khepera._src.experiment import load_experiment
from mjx_khepera._src.experiment.landscape import saturation_radius
from mjx_khepera._src.experiment.retest import load_controllers
from mjx_khepera._src.files import write_json, write_text
from mjx_khepera._src.reporting.tables import bootstrap_interval, markdown_table
from mjx_khepera._src.sim.arena import make_world, mjx_model
from mjx_khepera._src.tasks import success_radius


def variant_rates(folder: Path, trials: int, seed: int) -> list[dict]:
    """Per variant of the run in `folder`: its overrides, both radii, each run's success rate at each."""
    cfg = load_experiment(folder / "config.json")
    versions, entries = variants(cfg), list(cfg.sweep) or [{}]
    tested = load_controllers(folder / "genomes.npz", cfg.evaluation.test_controllers)
    repeats = cfg.optimiser.repeats
    groups = [np.nonzero(tested.run // repeats == v)[0] for v in range(len(versions))]
    width = max(len(g) for g in groups)
    pick = np.stack([np.resize(g, width) for g in groups])  # (V, width): each variant's controllers, padded
    genomes = jax.tree.map(lambda x: jnp.asarray(x)[pick], tested.genomes)
    batch = (*pick.shape, trials)
    genomes = jax.tree.map(lambda x: jnp.broadcast_to(x[:, :, None], batch + x.shape[2:]), genomes)
    world = jax.tree.map(
        lambda x: jnp.broadcast_to(jnp.asarray(x), batch + np.shape(x)), make_world(cfg.env, obstacles=False)
    )
    outside = [_starts_outside(v.env) for v in versions]  # starts beyond both radii, so both count arrivals
    params = jax.tree.map(lambda *p: jnp.stack([jnp.asarray(x) for x in p]), *[model_params(e) for e in outside])
    keys = jax.random.split(jax.random.key(seed), int(np.prod(batch))).reshape(batch)
    run = jax.jit(lambda *a: evaluate_with_keys(*a, cfg=static_part(cfg.env), record_every=1))
    _, paths = run(keys, mjx_model(cfg.env), genomes, world, params)
    source = np.asarray(make_world(cfg.env).source_xy[0])
    closest = np.linalg.norm(np.asarray(paths)[..., :2] - source, axis=-1).min(-1)  # (V, width, trials)
    rows = []
    for v, (version, entry, group) in enumerate(zip(versions, entries, groups)):
        radii = {"success": success_radius(version.env), "saturation": saturation_radius(version.env)}
        runs = tested.run[group]
        rates = {
            name: [100.0 * float(np.mean(closest[v, : len(group)][runs == r] <= radius)) for r in np.unique(runs)]
            for name, radius in radii.items()
        }
        rows.append({"folder": str(folder), "overrides": entry, "radii_m": radii, "run_rates": rates})
    return rows


def _starts_outside(env):
    """The env with its success radius (which random starts keep clear of) the larger of the two radii."""
    radius = max(success_radius(env), saturation_radius(env))
    return dataclasses.replace(env, task=dataclasses.replace(env.task, success_radius=radius))


def markdown(rows: list[dict], trials: int) -> str:
    header = ["run", "setting", "success radius m", "success %", "95 % interval", "lamp saturates m", "success %",
              "95 % interval"]  # fmt: skip
    table = []
    for r in rows:
        cells = [r["folder"], ", ".join(f"`{k}` = {v}" for k, v in r["overrides"].items()) or "the run"]
        for name in ("success", "saturation"):
            rates, ci = r["run_rates"][name], bootstrap_interval(r["run_rates"][name])
            interval = "—" if ci is None else f"[{ci[0]:.1f}, {ci[1]:.1f}]"
            cells += [f"{r['radii_m'][name]:.2f}", f"{np.mean(rates):.1f}", interval]
        table.append(cells)
    intro = (
        f"Each run's tested controllers from {trials} fresh random starts each; success: the robot's centre within "
        "the radius at some control step of the 60 s episode, every start drawn beyond both radii; the mean over "
        "runs with a 95 % bootstrap interval over runs, at the success radius and at the lamp's saturation radius, "
        "from the same episodes."
    )
    return intro + "\n\n" + markdown_table(header, table) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("runs", nargs="+", type=Path, help="finished phototaxis runs (config.json, genomes.npz)")
    p.add_argument("--trials", type=int, default=3, help="fresh random starts per controller (Table 4's 3)")
    p.add_argument("--seed", type=int, default=0, help="the episodes' key")
    p.add_argument("--out", type=Path, help="Markdown file to write (JSON beside it); none: print it")
    args = p.parse_args(argv)
    rows = [row for folder in args.runs for row in variant_rates(folder, args.trials, args.seed)]
    text = markdown(rows, args.trials)
    if args.out is None:
        print(text)
        return 0
    write_text(args.out, text)
    write_json(args.out.with_suffix(".json"), {"trials": args.trials, "seed": args.seed, "rows": rows})
    print(f"done: {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
