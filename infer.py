"""Segment LAS/LAZ tiles: ``python infer.py INPUT OUTPUT [--method net|classical] [--model
FILE.onnx] [--threads N]``.

INPUT and OUTPUT are files or directories. A thin wrapper over ``railseg segment`` (every
option of it applies) whose default method is ``net``, the shipped ``railseg/models/als.onnx``
unless ``--model`` is given; ``railseg segment`` itself defaults to ``classical``, which needs
no model.
"""

from __future__ import annotations

import sys

from railseg.cli import main


def segment_args(argv: list[str]) -> list[str]:
    """``railseg segment`` arguments for ``infer.py`` arguments (``--method net`` by default)."""
    given = any(a == "--method" or a.startswith("--method=") for a in argv)
    return ["segment", *argv] if given else ["segment", "--method", "net", *argv]


if __name__ == "__main__":
    main(segment_args(sys.argv[1:]), restore_signals=False)
