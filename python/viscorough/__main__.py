"""`python -m viscorough`: the same as the `viscorough` command."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
