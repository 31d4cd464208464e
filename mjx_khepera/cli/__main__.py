"""`python -m mjx_khepera.cli COMMAND ...`: the same as the console script `mjx-khepera COMMAND ...`."""

from mjx_khepera.cli import console

if __name__ == "__main__":
    console()
