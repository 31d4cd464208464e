"""`python -m mjx_khepera.compare`: the old form of `mjx-khepera compare` (mjx_khepera.cli.compare), still working."""

import sys

from mjx_khepera.cli.compare import main

if __name__ == "__main__":
    sys.exit(main())
