"""`python -m mjx_khepera.run`: the same as `mjx-khepera run` (mjx_khepera._src.cli.run)."""

from mjx_khepera._src.cli.run import exit_now, main

if __name__ == "__main__":
    exit_now(main())
