"""Segment LAS/LAZ tiles: ``python infer.py INPUT OUTPUT --method classical [--variant seed]``.

INPUT and OUTPUT are files or directories. Thin wrapper over ``railseg segment``.
"""

from __future__ import annotations

import sys

from railseg.cli import main

if __name__ == "__main__":
    main(["segment", *sys.argv[1:]])
