"""The installed softreach version (one source: the package metadata)."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("softreach")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0+unknown"
