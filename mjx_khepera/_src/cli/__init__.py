"""The commands, one module each. `mjx-khepera COMMAND ...` (the console script, or `python -m mjx_khepera COMMAND
...`) runs one; `python -m mjx_khepera.run ...` runs `run` too.

Every command's `main(argv) -> int` installs the process-wide hooks (`hooks.install`) itself, after parsing its
flags, so `--help` stays fast and importing the library changes nothing in the process.
"""

from __future__ import annotations

import importlib
import sys

from mjx_khepera._src.config.checks import did_you_mean

COMMANDS = {  # sub-command -> (module, what it does)
    "run": ("mjx_khepera._src.cli.run", "evolve, test and report one experiment from a YAML config"),
    "paper": (
        "mjx_khepera._src.cli.paper",
        "both experiments at the paper's settings and one report beside its tables",
    ),
    "replay": ("mjx_khepera._src.cli.replay", "a finished run's controllers tested again, their paths drawn"),
    "compare": ("mjx_khepera._src.cli.compare", "PDE-EMO against the baselines, from runs' summary.json"),
    "ablation": ("mjx_khepera._src.cli.ablation", "the model choices side by side, from runs' summary.json"),
    "heldout": ("mjx_khepera._src.cli.heldout", "the paper's tables on held-out seeds with 95 % intervals"),
    "sanity": ("mjx_khepera._src.cli.sanity", "random-genome episodes checked for NaN, divergence and penetration"),
    "bench": ("mjx_khepera._src.cli.benchmark", "robot-steps per second on MJX, XLA:CPU and MuJoCo C"),
    "levers": (
        "mjx_khepera._src.cli.levers",
        "a generation's time by scan_unroll, generations_per_call, refill rounds, command buffers",
    ),
    "campaign": (
        "mjx_khepera._src.cli.campaign",
        "a committed list of runs, benchmarks and tables, resumable anywhere",
    ),
    "landscape": (
        "mjx_khepera._src.cli.landscape",
        "reference controllers' fitness beside their success, no evolution",
    ),
    "zdt": ("pde.benchmarks", "PDE, NSGA-II or pymoo's NSGA2 on a ZDT problem (the pde library alone)"),
}


def usage() -> str:
    width = max(map(len, COMMANDS))
    lines = [f"  {name:<{width}}  {words}" for name, (_, words) in COMMANDS.items()]
    return (
        "usage: mjx-khepera COMMAND [ARGS...]   (or: python -m mjx_khepera COMMAND [ARGS...])\n"
        "       mjx-khepera COMMAND --help      (the command's flags)\n"
        "       mjx-khepera --version\n\ncommands:\n" + "\n".join(lines)
    )


def version() -> str:
    """The package's version and those it computes with (JAX's import is the only slow part: about a second)."""
    import jax  # noqa: PLC0415
    import mujoco  # noqa: PLC0415

    from mjx_khepera import __version__  # noqa: PLC0415

    return f"mjx-khepera {__version__} (jax {jax.__version__}, mujoco {mujoco.__version__})"


def main(argv: list[str] | None = None) -> int:
    """`mjx-khepera COMMAND ARGS...`: the command's own exit code; 2 for an unknown command (with the closest
    name); 0 for the list of commands (no command, or --help)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] in ("-h", "--help"):  # a bare command asks what there is: the list, as --help gives it
        print(usage())
        return 0
    if argv[0] in ("-V", "--version"):
        print(version())
        return 0
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        print(f"error: {name!r} is not a command{did_you_mean(name, COMMANDS)}\n{usage()}", file=sys.stderr)
        return 2
    code = importlib.import_module(COMMANDS[name][0]).main(rest)
    return code if isinstance(code, int) else 0  # pde.benchmarks returns what it wrote


def console() -> None:
    """The console script's entry point (pyproject.toml): exits with the command's code as `python -m` does (`run`
    at once after a fault, `run.exit_now` says why)."""
    code = main()
    if sys.argv[1:2] == ["run"]:
        from mjx_khepera._src.cli.run import exit_now  # noqa: PLC0415

        exit_now(code)
    sys.exit(code)
