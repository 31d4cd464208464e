"""`python -m mjx_khepera.paper`: the old form of `mjx-khepera paper` (mjx_khepera.cli.paper), still working."""

import sys

from mjx_khepera.cli.paper import main

if __name__ == "__main__":
    sys.exit(main())
