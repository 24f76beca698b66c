"""The package version, from the installed distribution's metadata."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("pingpong-irl")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0"
