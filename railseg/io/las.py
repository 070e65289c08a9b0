"""LAS/LAZ reading and writing that users can trust (the public face of railseg.io).

Reads LAS 1.2-1.4 and LAZ in point formats 0-10 (COPC files read as the LAZ 1.4 they are),
opening each file once, with every failure turned into an
:class:`~railseg.errors.InputError` naming the file (:mod:`.las_read`, :mod:`.las_checks`).
The :class:`Tile` it returns carries the raw records, so :func:`write_prediction` writes
LAS 1.4 with point format >= 6 from it, atomically, every point in order and every input
dimension kept, without reading the input again (:mod:`.las_write`).
"""

from railseg.io.las_read import (
    DEFAULT_CHUNK,
    Tile,
    iter_chunks,
    open_chunks,
    read_header,
    read_tile,
    tile_origin,
)
from railseg.io.las_write import (
    OUTPUT_FORMAT,
    PRED_DIMS,
    entropy,
    write_points,
    write_prediction,
)

__all__ = [
    "DEFAULT_CHUNK",
    "OUTPUT_FORMAT",
    "PRED_DIMS",
    "Tile",
    "entropy",
    "iter_chunks",
    "open_chunks",
    "read_header",
    "read_tile",
    "tile_origin",
    "write_points",
    "write_prediction",
]
