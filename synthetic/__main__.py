"""``python -m synthetic {als,trip,preview}``: see :mod:`synthetic.cli`."""

import sys

from synthetic.cli import main

if __name__ == "__main__":
    sys.exit(main())
