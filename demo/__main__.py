"""``python -m demo``: see :mod:`demo.cli`."""

from demo.cli import main
from synthetic.clirun import exit_process

if __name__ == "__main__":
    exit_process(main())
