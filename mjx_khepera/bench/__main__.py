"""`python -m mjx_khepera.bench`: the old form of `mjx-khepera bench` (mjx_khepera.cli.benchmark)."""

import sys

from mjx_khepera.cli.benchmark import main

if __name__ == "__main__":
    sys.exit(main())
