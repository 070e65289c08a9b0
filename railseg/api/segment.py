"""``railseg.segment``: one tile in, a :class:`~railseg.segmentation.Segmentation` out."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from railseg.api.inputs import TileData, tile_of
from railseg.config import Settings, as_settings
from railseg.errors import InputError
from railseg.segment_tile import Method, segment_tile
from railseg.segmentation import Segmentation


def segment(
    data: TileData,
    method: str = "auto",
    model: str | Path | None = None,
    config: Settings | str | Path | Mapping[str, Any] | None = None,
    *,
    neighbours: Sequence[str | Path] = (),
) -> Segmentation:
    """Segment one ALS tile into rail, contact wire, catenary wire, mast and other.

    ``data`` is a LAS/LAZ/COPC path, a ``laspy.LasData``, an (N, 3-6) array of
    ``x, y, z[, intensity, return_number, number_of_returns]`` in a projected CRS (metres), or
    a dict of such arrays (``xyz``, ``intensity``, ``return_number``, ``number_of_returns``,
    ``classification``); in-memory points are held at 1 mm, as a LAS file holds them.
    ``method`` is ``"auto"`` (the network, with the classical rules' labels for any class the
    rules show it gets wrong), ``"net"`` or ``"classical"``; ``model`` an ALS ONNX model
    (default: the shipped one, or ``net.model`` of the settings); ``config`` the settings
    (:class:`~railseg.config.Settings`, a YAML path as ``railseg segment -c`` takes, or a
    dict). ``neighbours``: the tile's neighbouring files, read within ``run.buffer`` m as
    context, as ``railseg segment`` does for a folder. The input is never modified.

    The result is what ``railseg segment`` writes for the tile, byte for byte, through
    :meth:`~railseg.segmentation.Segmentation.write`. Bad input raises
    :class:`~railseg.errors.InputError` (a :class:`~railseg.errors.RailsegError`) with the
    command line's one-line message.

    Example:
        >>> import numpy as np, railseg
        >>> rng = np.random.default_rng(0)
        >>> ground = np.column_stack([rng.uniform(0, 50, (2000, 2)), np.zeros(2000)])
        >>> seg = railseg.segment(ground, method="classical")
        >>> seg.classes.shape, seg.probs.shape, seg.found_railway
        ((2000,), (2000, 5), False)
    """
    try:
        method = Method(method)
    except ValueError:
        raise InputError(method, "unknown method; use auto, net or classical") from None
    settings = as_settings(config)
    if model is not None:
        settings = settings.model_copy(
            update={"net": settings.net.model_copy(update={"model": Path(model)})}
        )
    if method is not Method.classical:
        from railseg.segment_tile import segmenter

        segmenter(settings)  # a missing or wrong model is one line before the tile is read
    tile = tile_of(data, settings.io.chunk_size)
    return segment_tile(tile, settings, method, tuple(Path(p) for p in neighbours))
