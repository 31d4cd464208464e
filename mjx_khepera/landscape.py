"""`python -m mjx_khepera.landscape`: the same as `mjx-khepera landscape` (mjx_khepera.cli.landscape)."""

import sys

from mjx_khepera.cli.landscape import main

if __name__ == "__main__":
    sys.exit(main())
