"""ntrailer: dynamics of an articulated n-trailer vehicle (a car towing n trailers on no-slip axles).

The public API; everything not listed here is private. Spec: ``docs/spec.md``.
Names are imported on first use (PEP 562), so ``import ntrailer`` and the command line's start
cost nothing until a name is needed.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys

from .version import package_version  # cheap: the metadata is read on first use

_EXPORTS = {
    "Vehicle": "vehicle", "PARAMETERS": "vehicle", "chaplygin_sleigh": "vehicle", "one_trailer": "vehicle",
    "convoy": "vehicle",
    "State": "state", "TorusState": "state", "from_torus": "state", "to_torus": "state",
    "field_expressions": "dynamics", "vector_field": "dynamics", "rod_coefficients": "dynamics",
    "inertia_R": "dynamics", "energy": "dynamics", "torus_field": "dynamics",
    "simulate": "simulation", "save": "simulation", "summary": "simulation",
    "simulate_kinematic": "kinematic_simulation",
    "Inputs": "applied", "Constant": "applied", "Sine": "applied", "Schedule": "applied",
    "NTrailerError": "errors",
    "Heyoka": "engines", "Jax": "engines", "Scipy": "engines",
}

__all__ = ["__version__", *_EXPORTS]


class _AfterXarray(importlib.abc.MetaPathFinder):
    """Registers ``traj.ntrailer`` (:mod:`ntrailer.accessor`) as soon as xarray has loaded, so that every
    Trajectory has it however it was made, while ``import ntrailer`` (and the command line's help) does not
    pay for importing xarray. The package registers the accessor; no module below it does."""

    def find_spec(self, name, path=None, target=None):
        if name != "xarray":
            return None
        sys.meta_path.remove(self)
        spec = importlib.util.find_spec(name)
        if spec is None or spec.loader is None:  # xarray is not installed: Python's own ModuleNotFoundError follows
            return None
        run = spec.loader.exec_module

        def exec_module(module):
            run(module)
            _register_accessor()

        spec.loader.exec_module = exec_module
        return spec


def _register_accessor() -> None:
    # deferred by design: importing the accessor imports xarray (0.8 s), which ``import ntrailer`` and the command
    # line's --help must not pay; it runs as soon as xarray has loaded (or at once when it already has)
    from . import accessor  # noqa: F401  (registers traj.ntrailer; it imports nothing of ours at import time)


if "xarray" in sys.modules:
    _register_accessor()
else:
    sys.meta_path.insert(0, _AfterXarray())


def __getattr__(name: str):
    if name == "__version__":
        globals()[name] = value = package_version()
        return value
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'ntrailer' has no attribute {name!r}")


def __dir__() -> list[str]:
    """The public API (and the module's own dunders), not the modules the package imports for itself."""
    return sorted(set(__all__) | {k for k in globals() if k.startswith("__") and k.endswith("__")})
