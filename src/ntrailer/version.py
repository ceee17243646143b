"""The package's one version string: pyproject.toml's, as the installed package's metadata records it.

Read on first use: ``importlib.metadata`` and the lookup cost 40-60 ms, a third of ``ntrailer --help``.

>>> import ntrailer, ntrailer.version
>>> package_version() == ntrailer.__version__ == ntrailer.version.__version__
True
"""

from __future__ import annotations

from functools import lru_cache

__all__ = ["__version__", "package_version"]


@lru_cache(maxsize=1)
def package_version() -> str:
    """The installed package's version (``0+unknown`` for a source tree that is not installed).

    Returns
    -------
    str

    Examples
    --------
    >>> package_version().count(".") >= 1 or package_version() == "0+unknown"
    True
    """
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("ntrailer")
    except PackageNotFoundError:  # pragma: no cover - a source tree that is not installed
        return "0+unknown"


def __getattr__(name: str):
    if name == "__version__":
        return package_version()
    raise AttributeError(f"module 'ntrailer.version' has no attribute {name!r}")
