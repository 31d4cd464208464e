"""`python -m mjx_khepera.replay`: the old form of `mjx-khepera replay` (mjx_khepera.cli.replay), still working."""

import sys

from mjx_khepera.cli.replay import main

if __name__ == "__main__":
    sys.exit(main())
