"""railseg: railway LiDAR segmentation and pole-based train localization."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("railseg")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+source"
