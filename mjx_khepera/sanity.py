"""python -m mjx_khepera.sanity: many random-genome episodes in every start pose and obstacle variant, checked for
NaN, divergence and wall penetration (mjx_khepera.experiment.sanity). The full check (10 000 episodes x 60 s) is a
command, not a test. Prints the result as JSON; exit code 0 when every check passes, 1 when one fails, 2 for a bad
input."""

from __future__ import annotations

import argparse
import json
import sys

from mjx_khepera.config.experiment import ValidityConfig

PENETRATION_BOUND_M = ValidityConfig().max_penetration_m  # the check's bound, the same as a run's


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m mjx_khepera.sanity", description=__doc__, formatter_class=argparse.ArgumentDefaultsHelpFormatter
    )
    parser.add_argument("--config", help="experiment YAML (none: the embedded RF-localization experiment)")
    parser.add_argument("--episodes", type=int, default=10_000, help="random-genome episodes")
    parser.add_argument("--episode-s", type=float, default=60.0, help="episode length (s)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", help="also write the result as JSON here")
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.episodes < 1 or not args.episode_s > 0:
        parser.error("--episodes must be >= 1 and --episode-s positive")
    from mjx_khepera.config import ConfigError  # noqa: PLC0415 (after --help: JAX takes a moment)
    from mjx_khepera.experiment.sanity import check  # noqa: PLC0415
    from mjx_khepera.files import write_json  # noqa: PLC0415

    try:
        result = check(args.config, args.episodes, args.episode_s, args.seed)
    except ConfigError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    print(json.dumps(result, indent=1))
    if args.out:
        write_json(args.out, result)
    ok = result["non_finite_fitness"] == 0 and result["diverged"] == 0
    return 0 if ok and result["max_penetration_m"] < PENETRATION_BOUND_M else 1


if __name__ == "__main__":
    sys.exit(main())
