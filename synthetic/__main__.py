"""``python -m synthetic {als,trip,preview}``: see :mod:`synthetic.cli`."""

from synthetic.cli import main
from synthetic.clirun import exit_process

if __name__ == "__main__":
    exit_process(main())
