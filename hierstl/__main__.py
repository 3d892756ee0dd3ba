"""``python -m hierstl``: the command line (see :mod:`hierstl.cli`)."""

import sys

from hierstl.cli import main

if __name__ == "__main__":
    sys.exit(main())
