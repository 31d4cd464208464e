"""`python -m mjx_khepera.run`: the old form of `mjx-khepera run` (mjx_khepera.cli.run), still working."""

from mjx_khepera.cli.run import exit_now, main

if __name__ == "__main__":
    exit_now(main())
