"""`python -m mjx_khepera.sanity`: the old form of `mjx-khepera sanity` (mjx_khepera.cli.sanity), still working."""

import sys

from mjx_khepera.cli.sanity import main

if __name__ == "__main__":
    sys.exit(main())
