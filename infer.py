"""Segment LAS/LAZ tiles: ``python infer.py INPUT OUTPUT [--method auto|net|classical]
[--model FILE.onnx] [--threads N]``.

INPUT and OUTPUT are files or directories. A thin wrapper over ``railseg segment`` (every
option of it applies) whose default method is ``auto``: the network (the shipped
``railseg/models/als.onnx`` unless ``--model`` is given) where it agrees with the classical
teacher, the teacher's labels where it does not (``railseg/agreement.py``). ``railseg
segment`` itself defaults to ``classical``, which needs no model.
"""

from __future__ import annotations

import sys

from railseg.cli import main


def segment_args(argv: list[str]) -> list[str]:
    """``railseg segment`` arguments for ``infer.py`` arguments (``--method auto`` by default)."""
    given = any(a == "--method" or a.startswith("--method=") for a in argv)
    return ["segment", *argv] if given else ["segment", "--method", "auto", *argv]


if __name__ == "__main__":
    main(segment_args(sys.argv[1:]), restore_signals=False)
