"""Why RF's TR start falls short of Table 6: the committed front from each named start, 10 trials each, episodes
run to 120 s; success within 60 s (the table's criterion) and within 120 s, and where the failures stand at 60 s.

    python3 results/rf_start_poses.py > results/rf_start_poses.txt   # 20 s on 2 CPU cores (MJX on the CPU)
"""

import jax
import jax.numpy as jnp
import numpy as np

import mjx_khepera
from mjx_khepera.config import to_dict
from mjx_khepera.experiment import load_experiment
from mjx_khepera.experiment.replay import load_controllers

TRIALS, RECORD_EVERY, CONTROL_PERIOD_S = 10, 16, 0.064


def same_env_but_episode(a, b) -> bool:
    a, b = to_dict(a), to_dict(b)
    a["sim"].pop("episode_s")
    b["sim"].pop("episode_s")
    return a == b


def main() -> None:
    cfg = load_experiment("results/rf_localization/config.json")
    env = mjx_khepera.make("rf_localization", sim__episode_s=120.0)
    assert same_env_but_episode(env.cfg, cfg.env), "the environment differs from the run's"
    tested = load_controllers("results/rf_localization/genomes.npz")
    genomes = jax.tree.map(lambda x: jnp.repeat(x[None], TRIALS, 0), tested.genomes)  # (trials, K, ...)
    emitter = np.asarray(env.world().source_xy[0])
    at_60_s = int(60.0 / (RECORD_EVERY * CONTROL_PERIOD_S)) - 1
    print(f"{tested.run.size} controllers (each run's front), hidden units {sorted(tested.hidden.tolist())}")
    for start in ["TL", "TR", "BL", "BR", "CO"]:
        stats, paths = env.evaluate(jax.random.key(11), genomes, env.world(start=start), record_every=RECORD_EVERY)
        first = np.asarray(stats.first_reach_s[..., 0])
        in_60, in_120 = np.isfinite(first) & (first <= 60.0), np.isfinite(first)
        failed = np.asarray(paths)[:, :, at_60_s, :2][~in_60]
        distance = np.linalg.norm(failed - emitter, axis=-1)
        per_controller = in_60.mean(0)
        never = sorted(tested.hidden[per_controller == 0].tolist())
        print(
            f"{start}: success within 60 s {100 * in_60.mean():.1f} %, within 120 s {100 * in_120.mean():.1f} %; "
            f"{failed.shape[0]} failures, at 60 s a median {np.median(distance) if distance.size else 0:.2f} m "
            f"from the emitter; controllers that never succeed: {len(never)} (hidden units {never}), "
            f"that always do: {(per_controller == 1).sum()}"
        )


if __name__ == "__main__":
    main()
