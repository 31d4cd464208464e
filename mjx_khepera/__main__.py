"""`python -m mjx_khepera COMMAND ...`: the same as the console script `mjx-khepera COMMAND ...`; alone, the list of
commands."""

from mjx_khepera._src.cli import console

if __name__ == "__main__":
    console()
