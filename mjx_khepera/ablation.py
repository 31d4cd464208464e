"""`python -m mjx_khepera.ablation`: the old form of `mjx-khepera ablation` (mjx_khepera.cli.ablation)."""

import sys

from mjx_khepera.cli.ablation import main

if __name__ == "__main__":
    sys.exit(main())
