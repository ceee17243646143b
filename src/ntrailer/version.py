"""The package's one version string: pyproject.toml's, as the installed package's metadata records it.

>>> import ntrailer
>>> __version__ == ntrailer.__version__
True
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

__all__ = ["__version__"]

try:
    __version__ = version("ntrailer")
except PackageNotFoundError:  # pragma: no cover - a source tree that is not installed
    __version__ = "0+unknown"
