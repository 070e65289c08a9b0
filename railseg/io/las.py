"""LAS/LAZ reading and writing that users can trust (the public face of railseg.io).

Reads LAS 1.2-1.4 and LAZ in point formats 0-10, whole or in chunks, with every failure turned
into an :class:`~railseg.errors.InputError` naming the file (:mod:`.las_read`,
:mod:`.las_checks`). Writes LAS 1.4 with point format >= 6, atomically, keeping every point in
order and every input dimension (:mod:`.las_write`).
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
