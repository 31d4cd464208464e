"""`python -m mjx_khepera.levers`: the old form of `mjx-khepera levers` (mjx_khepera.cli.levers), still working."""

import sys

from mjx_khepera.cli.levers import main

if __name__ == "__main__":
    sys.exit(main())
