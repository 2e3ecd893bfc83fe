"""The installed version, written once in pyproject.toml (a foundation: the generated code
and the report stamp it without importing the package's top level)."""

from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as _version

__all__ = ["__version__"]

try:
    __version__ = _version("hydrorig")
except PackageNotFoundError:  # a source tree on sys.path that was never installed
    __version__ = "0+unknown"
