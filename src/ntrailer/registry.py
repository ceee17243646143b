"""Every built-in name a user can type -- an engine, a planning scene, a maneuver, a real vehicle -- in one table,
``name -> "module:attribute"``.

The command line reads the names from here without importing the numerics (its ``--help`` stays light); the library
builds its own tables from it (:func:`own`: ``ntrailer.plan.scenes.SCENES``, ``ntrailer.plan.maneuvers.MANEUVERS``,
``ntrailer.presets.PRESETS``, ``ntrailer.engines.ENGINES``; :func:`ntrailer.plan.following.follow` its followers)
and anyone may load an entry on first use
(:func:`load`). A new built-in is its definition and one line here.
"""

from __future__ import annotations

import importlib
from typing import Any

from .errors import field_error

__all__ = ["ENTRIES", "names", "load", "own"]

#: kind -> name -> "module:attribute", in the order the command line offers them
ENTRIES: dict[str, dict[str, str]] = {
    "engine": {
        "heyoka": "ntrailer.engines.heyoka_engine:HeyokaEngine",
        "scipy": "ntrailer.engines.scipy_engine:ScipyEngine",
        "jax": "ntrailer.engines.jax_engine:JaxEngine",
    },
    "scene": {
        "reverse-into-bay": "ntrailer.plan.scenes:reverse_into_bay_scene",
        "parallel-park": "ntrailer.plan.scenes:parallel_park_scene",
        "three-point-turn": "ntrailer.plan.scenes:three_point_turn_scene",
        "loading-dock": "ntrailer.plan.scenes:loading_dock_scene",
        "yard": "ntrailer.plan.scenes:yard_scene",
    },
    "maneuver": {
        "lane-change": "ntrailer.plan.maneuvers:lane_change",
        "u-turn": "ntrailer.plan.maneuvers:u_turn",
        "reverse-into-bay": "ntrailer.plan.maneuvers:reverse_into_bay",
    },
    "follower": {  # a steered tractor's path followers (a torque-steered B0 has the whole field's LQR)
        "lqr": "ntrailer.plan.following:LateralFollower",
        "nmpc": "ntrailer.plan.predictive:PredictiveFollower",
        "rate-lqr": "ntrailer.plan.rate_lqr:RateFollower",
    },
    "preset": {
        "tractor-semitrailer": "ntrailer.presets:tractor_semitrailer",
        "truck-dolly-semitrailer": "ntrailer.presets:truck_dolly_semitrailer",
        "car-caravan": "ntrailer.presets:car_caravan",
        "tugger-train": "ntrailer.presets:tugger_train",
        "general-2trailer": "ntrailer.presets:general_2trailer",
    },
}


def _kind(kind: Any) -> dict[str, str]:
    if not isinstance(kind, str) or kind not in ENTRIES:
        raise field_error("kind", kind, f"one of {sorted(ENTRIES)}")
    return ENTRIES[kind]


def names(kind: str) -> tuple[str, ...]:
    """The names of one kind, in the order offered.

    Parameters
    ----------
    kind : {"engine", "scene", "maneuver", "follower", "preset"}

    Returns
    -------
    tuple of str

    Raises
    ------
    NTrailerError
        An unknown kind.

    Examples
    --------
    >>> names("maneuver")
    ('lane-change', 'u-turn', 'reverse-into-bay')
    """
    return tuple(_kind(kind))


def load(kind: str, name: str) -> Any:
    """The object an entry names, its module imported now.

    Parameters
    ----------
    kind : {"engine", "scene", "maneuver", "follower", "preset"}
    name : str
        A name of that kind (:func:`names`).

    Returns
    -------
    object

    Raises
    ------
    NTrailerError
        An unknown kind or name, listing the known ones.

    Examples
    --------
    >>> load("preset", "car-caravan")().wheelbase
    2.7
    """
    table = _kind(kind)
    if not isinstance(name, str) or name not in table:
        raise field_error(kind, name, f"one of {list(table)}")
    module, attr = table[name].split(":")
    return getattr(importlib.import_module(module), attr)


def own(kind: str, module: str, namespace: dict[str, Any]) -> dict[str, Any]:
    """A module's table of its own entries of ``kind``: ``{name: namespace[attribute]}``, every entry of the kind
    required to live in ``module`` (so that the table and this registry cannot disagree).

    Parameters
    ----------
    kind : str
    module : str
        The calling module's ``__name__``.
    namespace : dict
        Its ``globals()``.

    Returns
    -------
    dict

    Raises
    ------
    NTrailerError
        An entry of the kind that lives elsewhere.

    Examples
    --------
    >>> def lane_change(): ...
    >>> def u_turn(): ...
    >>> def reverse_into_bay(): ...
    >>> list(own("maneuver", "ntrailer.plan.maneuvers", dict(locals())))
    ['lane-change', 'u-turn', 'reverse-into-bay']
    """
    out = {}
    for name, entry in _kind(kind).items():
        where, attr = entry.split(":")
        if where != module:
            raise field_error(f"{kind}.{name}", entry, f"an attribute of {module}")
        out[name] = namespace[attr]
    return out
