"""mjx-khepera sanity (`mjx-khepera sanity`): many random-genome episodes in every start pose and obstacle
variant, checked for NaN, divergence and wall penetration (mjx_khepera._src.experiment.random_episodes). The full check
(10 000 episodes x 60 s) is a command, not a test. Prints the result as JSON (`passed`, and the bound the
penetration was held to: `penetration_bound_m`, validity.max_penetration_steps steps' advance); exit code 0 when every
check passes, 1 when one fails (or a file-system fault), 2 for a bad input, 130 interrupted."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from mjx_khepera._src.cli import hooks

SANITY = "mjx-khepera sanity"


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="mjx-khepera sanity", description=__doc__, formatter_class=argparse.ArgumentDefaultsHelpFormatter
    )
    parser.add_argument("--config", help="experiment YAML (none: the embedded RF-localization experiment)")
    parser.add_argument("--episodes", type=int, default=10_000, help="random-genome episodes")
    parser.add_argument("--episode-s", type=float, default=60.0, help="episode length (s)")
    parser.add_argument("--seed", type=int, default=0, help="genomes from key(seed), episodes from key(seed + 1)")
    parser.add_argument("--out", help="also write the result as JSON here")
    parser.add_argument("--quiet", action="store_true", help="no progress lines")
    return parser


@hooks.command
def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    hooks.install()
    if args.episodes < 1 or not args.episode_s > 0:
        parser.error("--episodes must be >= 1 and --episode-s positive")
    if not 0 <= args.seed < 2**31 - 1:
        parser.error(f"--seed: must be in [0, {2**31 - 2}] (it and seed + 1 are int32 keys), got {args.seed}")
    from mjx_khepera._src.cli.summaries import one_line_faults  # noqa: PLC0415
    from mjx_khepera._src.config import ConfigError  # noqa: PLC0415 (after --help: JAX takes a moment)
    from mjx_khepera._src.experiment.outdir import check_not_owned  # noqa: PLC0415
    from mjx_khepera._src.experiment.progress import Progress  # noqa: PLC0415
    from mjx_khepera._src.experiment.random_episodes import sanity_check  # noqa: PLC0415
    from mjx_khepera._src.files import unwritable_ancestor, write_json  # noqa: PLC0415

    def body() -> int:
        if args.out:
            check_not_owned(args.out, SANITY)
            blocked = unwritable_ancestor(Path(args.out).absolute().parent)
            if blocked is not None:
                raise ConfigError(f"--out {args.out}: nothing can be written in {blocked}")
        hooks.say_device()
        result = sanity_check(args.config, args.episodes, args.episode_s, args.seed, Progress(0, not args.quiet))
        print(json.dumps(result, indent=1))
        if args.out:
            write_json(args.out, result)
        return 0 if result["passed"] else 1

    return one_line_faults(body, "nothing was written")


if __name__ == "__main__":
    sys.exit(main())
