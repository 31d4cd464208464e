"""`python -m mjx_khepera.campaign`: the same as `mjx-khepera campaign` (mjx_khepera.cli.campaign)."""

import sys

from mjx_khepera.cli.campaign import main

if __name__ == "__main__":
    sys.exit(main())
