"""`python -m mjx_khepera.heldout`: the old form of `mjx-khepera heldout` (mjx_khepera.cli.heldout)."""

import sys

from mjx_khepera.cli.heldout import main

if __name__ == "__main__":
    sys.exit(main())
