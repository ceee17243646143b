"""ntrailer: dynamics of an articulated n-trailer vehicle (a car towing n trailers on no-slip axles).

The public API; everything not listed here is private. Spec: ``shared/spec/MODEL.md``.
Names are imported on first use (PEP 562), so ``import ntrailer`` and the command line's start
cost nothing until a name is needed.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "Vehicle": "vehicle", "PARAMETERS": "vehicle", "chaplygin_sleigh": "vehicle", "one_trailer": "vehicle",
    "convoy": "vehicle",
    "State": "state", "TorusState": "state", "from_torus": "state", "to_torus": "state",
    "field_expressions": "dynamics", "vector_field": "dynamics", "rod_coefficients": "dynamics",
    "inertia_R": "dynamics", "energy": "dynamics", "torus_field": "dynamics",
    "simulate": "simulation", "save": "simulation", "summary": "simulation",
    "Inputs": "applied", "Constant": "applied", "Sine": "applied", "Schedule": "applied",
    "NTrailerError": "errors",
    "Heyoka": "engines", "Jax": "engines", "Scipy": "engines",
}

__all__ = ["__version__", *_EXPORTS]


def _package_version() -> str:
    """The one version string: pyproject.toml's, as the installed package's metadata records it."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("ntrailer")
    except PackageNotFoundError:  # pragma: no cover - a source tree that is not installed
        return "0+unknown"


def __getattr__(name: str):
    if name == "__version__":
        globals()[name] = value = _package_version()
        return value
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'ntrailer' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
