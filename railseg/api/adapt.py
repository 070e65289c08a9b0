"""``railseg.adapt``: the ALS network fine-tuned on a survey's own tiles (``railseg adapt``).

Every path is checked before the first tile is read: the input (a LAS/LAZ file or a folder
of them), ``base`` (an ALS model), and the output (its folder exists and is writable; it is
not an input). The work is :func:`railseg.net.adapt.adapt`'s.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from railseg.config import Settings, as_settings
from railseg.errors import InputError, OutputError
from railseg.net.adapt import Card


def tiles_of(path: Path) -> list[Path]:
    """The LAS/LAZ tiles of a file or folder (a folder's truth copies left out as
    :func:`railseg.net.sources.list_tiles` does); an error when there are none.

    Example::

        tiles_of(Path("survey/"))
    """
    from railseg.net.sources import list_tiles

    if path.is_file():
        if path.suffix.lower() not in (".las", ".laz"):
            raise InputError(path, "not a LAS/LAZ file")
        return [path]
    if not path.exists():
        raise InputError(path, "no such file or folder")
    tiles = list_tiles(path, truth=False)
    if not tiles:
        raise InputError(path, "the folder holds no LAS/LAZ tiles")
    return tiles


def check_output(out: Path, inputs: list[Path]) -> None:
    """``out`` can be written (its folder exists and is writable) and is not an input.

    Example::

        check_output(Path("my.onnx"), tiles_of(Path("survey/")))
    """
    from railseg.io.atomic_dir import check_outside

    check_outside(out, inputs, "model")
    folder = out.parent if str(out.parent) else Path(".")
    if not folder.is_dir():
        raise OutputError(f"{out}: the folder {folder} does not exist")
    if out.is_dir():
        raise OutputError(f"{out}: is a folder; name the .onnx file to write")
    if not os.access(folder, os.W_OK):
        raise OutputError(f"{out}: the folder {folder} is not writable")


def adapt(
    tiles: str | Path,
    out: str | Path,
    minutes: float = 15.0,
    seed: int = 0,
    base: str | Path | None = None,
    rounds: int = 3,
    steps: int | None = None,
    teacher: str = "auto",
    config: Settings | str | Path | Mapping[str, Any] | None = None,
    progress: Callable[[str, float], None] | None = None,
) -> Card:
    """Fine-tune the ALS network on unlabelled tiles of your own survey; returns its card.

    ``tiles`` is a LAS/LAZ file or a folder; ``out`` the ONNX model to write (its card goes
    beside it as ``OUT.json``). The classical teacher labels the tiles (``teacher="auto"``,
    the default: blended with the base model's labels as ``--method auto`` blends them);
    its confident labels,
    mixed with the shipped synthetic anchor crops, fine-tune ``base`` (default: the shipped
    ALS model) for ``rounds`` rounds in ``minutes`` (or ``steps`` per round, reproducible),
    the student relabelling the tiles between rounds. ``teacher`` is ``"auto"`` or
    ``"rules"``; ``config`` the settings (the teacher's, ``net.threads``); ``progress`` is
    called with (what, fraction done). The same seed and ``steps`` give the same weights.
    Bad input raises :class:`~railseg.errors.RailsegError` before any tile is read.

    Example::

        card = railseg.adapt("survey/", "survey.onnx", minutes=10)
        seg = railseg.segment("survey/tile_07.laz", model="survey.onnx")
    """
    import torch

    from railseg.net.adapt import AdaptOptions
    from railseg.net.adapt import adapt as run
    from railseg.threads import onnx_threads

    if teacher not in ("rules", "auto"):
        raise InputError(teacher, "unknown --teacher; use rules or auto")
    tiles, out = Path(tiles), Path(out)
    paths = tiles_of(tiles)
    opts = AdaptOptions(minutes=minutes, seed=seed, rounds=rounds, steps=steps, teacher=teacher)
    if base is not None:
        if not Path(base).is_file():
            raise InputError(base, "model file not found (--base)")
        opts.base = Path(base)
    check_output(out, [*paths, opts.base])
    settings = as_settings(config)
    opts.threads = onnx_threads(settings.net.threads)
    torch.set_num_threads(opts.threads)
    return run(paths, out, settings.classical, opts, progress)
