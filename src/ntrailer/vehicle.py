"""The vehicle: immutable, validated parameters (spec §1), presets, TOML load/save.

A car B0 (mass ``M``, inertia ``J0`` about its centre of mass, which lies a distance ``a`` ahead of
its axle midpoint) tows ``n`` identical trailers (mass ``m``, inertia ``J`` about the axle
midpoint, where each trailer's centre of mass is), each hitched to the axle midpoint of the body in
front by a massless rod of length ``ell``.
"""

from __future__ import annotations

import math
import os
from dataclasses import asdict, dataclass, fields
from typing import Any, Mapping

import numpy as np

from .errors import NTrailerError, field_error

__all__ = [
    "Vehicle",
    "PARAMETERS",
    "chaplygin_sleigh",
    "one_trailer",
    "convoy",
    "PRESETS",
    "preset",
    "MAX_N",
]

#: The longest convoy accepted: beyond it even one saved sample of every body is a memory hazard.
MAX_N = 1_000_000

#: Order of the vehicle parameters wherever they travel as one vector (heyoka's ``par[i]``).
PARAMETERS = ("M", "J0", "a", "m", "J", "ell")

_MEANING = {
    "n": "number of trailers",
    "M": "mass of the car B0",
    "J0": "moment of inertia of B0 about its centre of mass",
    "a": "distance from B0's axle midpoint forward to its centre of mass",
    "m": "mass of each trailer",
    "J": "moment of inertia of each trailer about its axle midpoint",
    "ell": "rod length",
}


def _real(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise field_error(name, value, f"a real number ({_MEANING[name]})")
    value = float(value)
    if not math.isfinite(value):
        raise field_error(name, value, f"finite ({_MEANING[name]})")
    return value


@dataclass(frozen=True)
class Vehicle:
    """Parameters of an n-trailer vehicle (spec §1). Immutable and validated on construction.

    Parameters
    ----------
    n : int
        Number of trailers, ``n >= 0`` (``n = 0`` is the Chaplygin sleigh).
    M : float
        Mass of the car B0, ``> 0``.
    J0 : float
        Moment of inertia of B0 about its centre of mass, ``>= 0``.
    a : float
        Signed distance from B0's axle midpoint forward to its centre of mass [2.3]; any sign.
        ``J0 + M a**2`` must be ``> 0``.
    m : float
        Mass of each trailer, ``> 0`` when ``n >= 1``.
    J : float
        Moment of inertia of each trailer about its axle midpoint, ``>= 0``.
    ell : float
        Rod length [2.1], ``> 0``.

    Examples
    --------
    >>> v = Vehicle(n=2, M=1.0, J0=0.5, a=0.3, m=0.5, J=0.1, ell=1.0)
    >>> round(v.inertia, 12)
    0.59
    >>> Vehicle(n=1, M=1.0, J0=0.5, a=0.0, m=0.5, J=0.1, ell=-1.0)
    Traceback (most recent call last):
    ...
    ntrailer.errors.NTrailerError: `ell` must be > 0 (rod length); got -1.0
    """

    n: int
    M: float
    J0: float
    a: float
    m: float
    J: float
    ell: float

    def __post_init__(self) -> None:
        n = self.n
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
            if isinstance(n, float) and n.is_integer():
                raise field_error("n", n, "an integer >= 0 (number of trailers)", "Write it without a decimal point.")
            raise field_error("n", n, "an integer >= 0 (number of trailers)")
        if n < 0:
            raise field_error("n", n, "an integer >= 0 (number of trailers)")
        if n > MAX_N:
            raise field_error("n", n, f"at most {MAX_N:,} (number of trailers)")
        object.__setattr__(self, "n", int(n))
        for name in PARAMETERS:
            object.__setattr__(self, name, _real(name, getattr(self, name)))
        if self.M <= 0:
            raise field_error("M", self.M, "> 0 (mass of the car B0)")
        if self.n >= 1 and self.m <= 0:
            raise field_error("m", self.m, "> 0 when n >= 1 (mass of each trailer)")
        if self.J0 < 0:
            raise field_error("J0", self.J0, ">= 0 (moment of inertia of B0)")
        if self.J < 0:
            raise field_error("J", self.J, ">= 0 (moment of inertia of each trailer)")
        if self.ell <= 0:
            raise field_error("ell", self.ell, "> 0 (rod length)")
        if not self.inertia > 0:
            raise NTrailerError(
                f"`J0 + M*a**2` must be > 0 (B0's inertia about its axle midpoint); got "
                f"J0={self.J0!r}, M={self.M!r}, a={self.a!r}"
            )

    # -- derived quantities -------------------------------------------------------------------
    @property
    def inertia(self) -> float:
        """``J0 + M a**2``: B0's moment of inertia about its axle midpoint ([3.1], [3.17])."""
        return self.J0 + self.M * self.a**2

    @property
    def params(self) -> np.ndarray:
        """The parameters as one float vector in the order :data:`PARAMETERS`."""
        return np.array([getattr(self, k) for k in PARAMETERS], dtype=float)

    def replace(self, **changes: Any) -> "Vehicle":
        """A copy with some fields changed (validated again)."""
        unknown = set(changes) - {f.name for f in fields(self)}
        if unknown:
            raise NTrailerError(f"unknown vehicle field(s) {sorted(unknown)}; allowed: {['n', *PARAMETERS]}")
        return Vehicle(**{**asdict(self), **changes})

    # -- serialisation ------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """``{"n": ..., "M": ..., ...}``: the fields, in TOML's ``[vehicle]`` table layout."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, where: str = "vehicle") -> "Vehicle":
        """Build from a mapping; unknown or missing keys are errors that name them."""
        allowed = ["n", *PARAMETERS]
        unknown = [k for k in data if k not in allowed]
        if unknown:
            raise NTrailerError(f"unknown key(s) {unknown} in [{where}]; allowed keys: {allowed}")
        missing = [k for k in allowed if k not in data]
        if missing:
            raise NTrailerError(f"missing key(s) {missing} in [{where}]; required keys: {allowed}")
        return cls(**{k: data[k] for k in allowed})

    @classmethod
    def from_toml(cls, path: str | os.PathLike[str]) -> "Vehicle":
        """Read a TOML file holding a ``[vehicle]`` table (or the bare keys)."""
        from .inputs import read_toml

        data = read_toml(path, "vehicle")
        return cls.from_dict(data.get("vehicle", data))

    def to_toml(self, path: str | os.PathLike[str], *, overwrite: bool = True) -> None:
        """Write a ``[vehicle]`` table, atomically (:func:`ntrailer.io.save_vehicle`)."""
        from .io import save_vehicle

        save_vehicle(self, path, overwrite=overwrite)


# -- presets (DESIGN.md rule 2: canonical models, shared by tests, docs and the CLI) -----------
def chaplygin_sleigh(*, M: float = 1.0, J0: float = 0.5, a: float = 0.5) -> Vehicle:
    """The Chaplygin sleigh: the car alone, ``n = 0`` (closed form in the tests)."""
    return Vehicle(n=0, M=M, J0=J0, a=a, m=1.0, J=0.0, ell=1.0)


def one_trailer(*, M: float = 1.0, J0: float = 0.5, a: float = 0.0, m: float = 1.0,
                J: float = 0.2, ell: float = 1.0) -> Vehicle:
    """A one-trailer vehicle; ``a = 0`` by default, the case of spec §8 (J < m ell**2 [3.35])."""
    return Vehicle(n=1, M=M, J0=J0, a=a, m=m, J=J, ell=ell)


def convoy(n: int, *, M: float = 2.0, J0: float = 0.6, a: float = 0.4, m: float = 1.0,
           J: float = 0.2, ell: float = 1.0) -> Vehicle:
    """A car towing ``n`` trailers, with parameters of order one and ``a > 0``."""
    return Vehicle(n=n, M=M, J0=J0, a=a, m=m, J=J, ell=ell)


#: The canonical vehicles, by name: the built-in defaults of the CLI, the scenario files and the
#: explorer, and the tests' fixtures. ``demo`` is what ``make demo`` and ``ntrailer simulate`` run;
#: ``circles`` the a = 0 convoy of ``ntrailer circles``; ``one-trailer`` the case of spec §8.
PRESETS: dict[str, Vehicle] = {
    "demo": convoy(3),
    "circles": convoy(3, a=0.0),
    "one-trailer": one_trailer(),
    "sleigh": chaplygin_sleigh(),
}


def preset(name: str) -> Vehicle:
    """The canonical vehicle called ``name`` (:data:`PRESETS`).

    >>> preset("circles").a
    0.0
    """
    if name not in PRESETS:
        raise field_error("preset", name, f"one of {sorted(PRESETS)}")
    return PRESETS[name]
