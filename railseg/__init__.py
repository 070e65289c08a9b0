"""railseg: railway LiDAR segmentation and pole-based train localization.

The Python API (docs/api.md) is what the ``railseg`` command runs:

- :func:`segment`: one ALS tile (a path, ``laspy.LasData`` or numpy points) into a
  :class:`Segmentation` (classes, LAS codes, probabilities, entropy, tracks, ``write``);
- :func:`detect_poles`: the poles of one train-LiDAR scan (labels, instances, 2D feet);
- :class:`Localizer`: a train's position on its rail map, one scan at a time (``step`` gives
  a :class:`LocalizerEstimate`);
- :func:`adapt`: the ALS network fine-tuned on a survey's own tiles;
- :func:`adapt_scans`: the scan network fine-tuned on a trip's own scans, taught by its map;
- :class:`RailsegError`: the one exception type of bad input (subclasses
  :class:`InputError`, :class:`OutputError`, :class:`Stopped`).

Names are imported when first used, so ``import railseg`` stays light.
"""

from __future__ import annotations

import importlib
from importlib.metadata import PackageNotFoundError, version
from typing import TYPE_CHECKING

try:
    __version__ = version("railseg")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+source"

#: public name -> module that defines it
_EXPORTS = {
    "segment": "railseg.api.segment",
    "Segmentation": "railseg.segmentation",
    "TrackLine": "railseg.segmentation",
    "detect_poles": "railseg.api.poles",
    "ScanPoles": "railseg.api.poles",
    "Localizer": "railseg.localization.localizer",
    "LocalizerEstimate": "railseg.localization.estimate",
    "adapt": "railseg.api.adapt",
    "adapt_scans": "railseg.api.adapt_scans",
    "Settings": "railseg.config",
    "RailsegError": "railseg.errors",
    "InputError": "railseg.errors",
    "OutputError": "railseg.errors",
    "Stopped": "railseg.errors",
}

__all__ = [
    "InputError",
    "Localizer",
    "LocalizerEstimate",
    "OutputError",
    "RailsegError",
    "ScanPoles",
    "Segmentation",
    "Settings",
    "Stopped",
    "TrackLine",
    "__version__",
    "adapt",
    "adapt_scans",
    "detect_poles",
    "segment",
]

if TYPE_CHECKING:
    from railseg.api.adapt import adapt
    from railseg.api.adapt_scans import adapt_scans
    from railseg.api.poles import ScanPoles, detect_poles
    from railseg.api.segment import segment
    from railseg.config import Settings
    from railseg.errors import InputError, OutputError, RailsegError, Stopped
    from railseg.localization.estimate import LocalizerEstimate
    from railseg.localization.localizer import Localizer
    from railseg.segmentation import Segmentation, TrackLine


def __getattr__(name: str) -> object:
    """The public names, imported on first use (PEP 562)."""
    if name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'railseg' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})
