"""How the phototaxis fronts miss: the family study's 40 logistic repeats (results/ablation/phototaxis_family,
each run's Pareto front), 20 random starts each, episodes run to 120 s; success by radius and by time from the
closest approach to the lamp, sampled every 0.256 s (the tables count within 0.15 m and 60 s, every step).

    python3 results/phototaxis_misses.py > results/phototaxis_misses.txt   # about a minute on 2 CPU cores
"""

import jax
import jax.numpy as jnp
import numpy as np

import mjx_khepera
from mjx_khepera.config import to_dict
from mjx_khepera.experiment import load_experiment
from mjx_khepera.experiment.replay import load_controllers

RUN = "results/ablation/phototaxis_family"
LOGISTIC_RUNS, TRIALS, RECORD_EVERY, CONTROL_PERIOD_S = 40, 20, 4, 0.064


def main() -> None:
    cfg = load_experiment(f"{RUN}/config.json")
    env = mjx_khepera.make("phototaxis", sim__episode_s=120.0)
    a, b = to_dict(env.cfg), to_dict(cfg.env)
    a["sim"].pop("episode_s")
    b["sim"].pop("episode_s")
    assert a == b, "the environment differs from the run's"
    tested = load_controllers(f"{RUN}/genomes.npz")
    keep = tested.run < LOGISTIC_RUNS
    genomes = jax.tree.map(lambda x: jnp.repeat(x[keep][None], TRIALS, 0), tested.genomes)  # (trials, K, ...)
    _, paths = env.evaluate(jax.random.key(21), genomes, record_every=RECORD_EVERY)
    lamp = np.asarray(env.world().source_xy[0])
    distance = np.linalg.norm(np.asarray(paths)[..., :2] - lamp, axis=-1)  # (trials, K, samples)
    per_minute = int(60.0 / (RECORD_EVERY * CONTROL_PERIOD_S))
    closest_60, closest_120 = distance[..., : per_minute + 1].min(-1), distance.min(-1)
    runs = tested.run[keep]
    print(f"{keep.sum()} controllers of {LOGISTIC_RUNS} runs x {TRIALS} random starts; success = closest approach")
    print("| radius m | within 60 s % | within 120 s % | runs all of whose front succeeds (60 s) |")
    print("|---|---|---|---|")
    for radius in (0.1, 0.15, 0.2, 0.25, 0.3):
        ok = closest_60 <= radius
        whole_runs = sum(bool(ok[:, runs == r].all()) for r in np.unique(runs))
        print(f"| {radius} | {100 * ok.mean():.1f} | {100 * (closest_120 <= radius).mean():.1f} | {whole_runs} |")
    missed = closest_60 > 0.15
    print(
        f"misses at 0.15 m / 60 s: {missed.sum()}; their closest approach: median "
        f"{np.median(closest_60[missed]):.2f} m, quartiles {np.percentile(closest_60[missed], [25, 75]).round(2)}"
    )
    by_run = [100 * (closest_60[:, runs == r] <= 0.15).mean() for r in np.unique(runs)]
    print(
        f"per-run success (0.15 m, 60 s): mean {np.mean(by_run):.1f} %, runs below 50 %: "
        f"{sum(x < 50 for x in by_run)}, at 100 %: {sum(x == 100 for x in by_run)}"
    )


if __name__ == "__main__":
    main()
