"""The engines' runtime form of the inputs (spec §11): one parameter layout, read by heyoka's system, the JAX
field and SciPy's field.

Every signal of :mod:`ntrailer.applied` becomes five numbers (:data:`SIGNAL_SLOTS`), the value ``offset + slope t +
amplitude sin(angular_frequency t + phase)``; a run's inputs become one vector in :func:`input_layout`'s order
(traction, the second input of B0's form -- the yaw torque or the steering rate --, the axles' drag and forces, and a
steered tractor's wheelbase), and :func:`field_inputs` turns such a vector back into the keywords of the general
field (:func:`ntrailer.mechanics.field_expressions`). A new signal kind is a class in :mod:`ntrailer.applied` and a
line in :func:`signal_parameters` (and :data:`LIVE_SLOTS`); a new applied force is an Inputs field, a slot in
:func:`input_layout`, its entry in :func:`field_inputs` and :func:`input_values`, and its term in mechanics.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

from ..applied import COASTING, Inputs, Signal, drag_force_arrays, sine_parameters
from ..errors import NTrailerError

__all__ = ["SIGNAL_SLOTS", "LIVE_SLOTS", "signal_parameters", "signal_value", "input_layout", "input_count",
           "input_parameters", "field_inputs", "input_values"]


#: One signal's runtime parameters, the value ``offset + slope t + amplitude sin(angular_frequency t + phase)``
#: (:func:`signal_value`).
SIGNAL_SLOTS = ("offset", "amplitude", "angular_frequency", "phase", "slope")
#: The slots each kind uses; a compiled system leaves the others out (structural zeros).
LIVE_SLOTS = {"zero": (), "constant": (0,), "sine": (0, 1, 2, 3), "schedule": (0, 4)}


def signal_parameters(s: Signal, t: float = 0.0) -> tuple[float, float, float, float, float]:
    """A signal's ``SIGNAL_SLOTS`` on the piece that holds just after ``t`` (a schedule's line there).

    Parameters
    ----------
    s : Constant, Sine, Schedule or Slope
    t : float
        For a schedule: the time whose piece is loaded.

    Returns
    -------
    tuple of 5 float
        ``(offset, amplitude, angular_frequency, phase, slope)``.

    Raises
    ------
    NTrailerError
        For a Python callable, which has no such form (the engines that take one call it).

    Examples
    --------
    >>> from ntrailer.applied import Constant, Schedule
    >>> signal_parameters(Constant(2.0)), signal_parameters(Schedule((0.0, 2.0), (1.0, 5.0)), 1.0)
    ((2.0, 0.0, 0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0, 2.0))
    """
    if s.kind in ("constant", "sine"):
        return (*sine_parameters(s), 0.0)
    if s.kind == "schedule":
        c0, c1 = s.segment(t)
        return c0, 0.0, 0.0, 0.0, c1
    raise NTrailerError(f"a {s.kind} signal has no runtime parameters: only an engine that calls Python takes it",
                        field=getattr(s, "name", "input"), value=s.kind, allowed="constant, sine or schedule")


def _live(x: Any) -> bool:
    return not (isinstance(x, (int, float)) and x == 0)


def signal_value(p: Any, t: Any, sin: Callable[[Any], Any]) -> Any:
    """The value of a signal from its ``SIGNAL_SLOTS`` ``p`` at time ``t``, in any algebra: numbers, heyoka
    expressions (``hy.time``, ``hy.sin``; a literal 0 in ``p`` is a structural zero and its term is left out),
    JAX arrays.

    Parameters
    ----------
    p : sequence of 5
        ``(offset, amplitude, angular_frequency, phase, slope)``.
    t
        The time.
    sin : callable
        The algebra's sine.

    Returns
    -------
    The value ``offset + slope t + amplitude sin(angular_frequency t + phase)``.

    Examples
    --------
    >>> import math
    >>> from ntrailer.applied import Sine
    >>> s = Sine(offset=1.0, amplitude=0.5, period=4.0)
    >>> bool(abs(signal_value(signal_parameters(s), 0.7, math.sin) - s(0.7)) < 1e-15)
    True
    """
    out = p[0]
    if _live(p[4]):
        out = out + p[4] * t
    if _live(p[1]):
        out = out + p[1] * sin(p[2] * t + p[3])
    return out


def input_layout(n: int, steered: bool = False) -> dict[str, slice]:
    """Where each input sits in the engines' input parameters (:func:`input_parameters`): ``force`` and the second
    signal (``torque``, or ``steer_rate`` for a steered tractor, spec §13) as ``SIGNAL_SLOTS``, then
    ``axle_drag`` and ``axle_force`` (``n + 1`` each), then for a steered tractor ``wheelbase`` (L and 1/L).

    Parameters
    ----------
    n : int
        Trailers.
    steered : bool
        A steered tractor.

    Returns
    -------
    dict of str to slice

    Examples
    --------
    >>> {k: (v.start, v.stop) for k, v in input_layout(1).items()}
    {'force': (0, 5), 'torque': (5, 10), 'axle_drag': (10, 12), 'axle_force': (12, 14)}
    """
    k = len(SIGNAL_SLOTS)
    sizes = [("force", k), ("steer_rate" if steered else "torque", k), ("axle_drag", n + 1), ("axle_force", n + 1)]
    if steered:
        sizes.append(("wheelbase", 2))
    out, at = {}, 0
    for name, size in sizes:
        out[name], at = slice(at, at + size), at + size
    return out


def input_count(n: int, steered: bool = False) -> int:
    """How many input parameters :func:`input_layout` holds.

    Parameters
    ----------
    n : int
    steered : bool

    Returns
    -------
    int

    Examples
    --------
    >>> input_count(1), input_count(1, steered=True)
    (14, 16)
    """
    return max(s.stop for s in input_layout(n, steered).values())


def _second(inputs: Inputs, steered: bool) -> Signal:
    return inputs.rate if steered else inputs.torque


def input_parameters(inputs: Inputs | None, vehicle: Any, t: float = 0.0) -> np.ndarray:
    """The inputs of a run as the engines' runtime parameters, in :func:`input_layout`'s order, with the
    schedules' pieces after ``t``.

    Parameters
    ----------
    inputs : Inputs or None
        None: coasting.
    vehicle : Vehicle
        Its ``n``, and its ``wheelbase`` when steered.
    t : float
        For schedules: the time whose pieces are loaded.

    Returns
    -------
    numpy.ndarray

    Raises
    ------
    NTrailerError
        For a Python callable (:func:`signal_parameters`) or axle values of the wrong length.

    Examples
    --------
    >>> from ntrailer import convoy
    >>> input_parameters(Inputs(force=0.5, axle_drag=[0.0, 0.1]), convoy(1)).tolist()
    [0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1, 0.0, 0.0]
    """
    n, steered = vehicle.n, vehicle.steered
    inputs = (inputs or COASTING).for_vehicle(n)
    lay = input_layout(n, steered)
    out = np.zeros(input_count(n, steered))
    out[lay["force"]] = signal_parameters(inputs.force, t)
    out[lay["steer_rate" if steered else "torque"]] = signal_parameters(_second(inputs, steered), t)
    out[lay["axle_drag"]], out[lay["axle_force"]] = drag_force_arrays(inputs, n)
    if steered:
        out[lay["wheelbase"]] = vehicle.wheelbase, 1.0 / vehicle.wheelbase
    return out


def field_inputs(q: Any, n: int, steered: bool, t: Any, sin: Callable[[Any], Any]) -> dict[str, Any]:
    """The keyword arguments of the general field (:func:`ntrailer.mechanics.field_expressions` and
    :func:`~ntrailer.mechanics.vector_field`) from input parameters ``q`` in :func:`input_layout`'s order: numbers,
    heyoka parameters (a literal 0 where structurally zero), or a JAX array.

    Parameters
    ----------
    q : sequence
        Input parameters.
    n : int
    steered : bool
    t
        The time (``hy.time`` in a heyoka system).
    sin : callable
        The algebra's sine.

    Returns
    -------
    dict
        ``force``, ``torque`` or ``steer_rate``, ``drag``, ``axle_force``, and ``wheelbase``, ``inv_wheelbase``
        when steered.

    Examples
    --------
    >>> from ntrailer import convoy
    >>> import math
    >>> q = input_parameters(Inputs(force=0.5, axle_drag=[0.0, 0.1]), convoy(1))
    >>> kw = field_inputs(q, 1, False, 3.0, math.sin)
    >>> float(kw["force"]), kw["drag"].tolist()
    (0.5, [0.0, 0.1])
    """
    lay = input_layout(n, steered)
    out = {"force": signal_value(q[lay["force"]], t, sin), "drag": q[lay["axle_drag"]],
           "axle_force": q[lay["axle_force"]]}
    second = signal_value(q[lay["steer_rate" if steered else "torque"]], t, sin)
    if steered:
        L = q[lay["wheelbase"]]
        out |= {"steer_rate": second, "wheelbase": L[0], "inv_wheelbase": L[1]}
    else:
        out["torque"] = second
    return out


def input_values(inputs: Inputs, vehicle: Any) -> Callable[[float, Any], dict[str, Any]]:
    """:func:`field_inputs` evaluated from the signals themselves (Python callables included, which see the state):
    the NumPy field's keyword arguments as a function of the time and the state, the axle loads built once.

    Parameters
    ----------
    inputs : Inputs
        Expanded to the vehicle (:meth:`~ntrailer.applied.Inputs.for_vehicle`).
    vehicle : Vehicle

    Returns
    -------
    callable
        ``(t, state) -> dict`` with :func:`field_inputs`'s keys.

    Examples
    --------
    >>> from ntrailer import convoy
    >>> kw = input_values(Inputs(force=lambda t, y: 2 * t).for_vehicle(1), convoy(1))(1.5, None)
    >>> float(kw["force"]), float(kw["torque"]), kw["drag"].tolist()
    (3.0, 0.0, [0.0, 0.0])
    """
    c, f = drag_force_arrays(inputs, vehicle.n)
    force, second, steered = inputs.force, _second(inputs, vehicle.steered), vehicle.steered
    L = vehicle.wheelbase

    def values(t: float, state: Any) -> dict[str, Any]:
        out = {"force": force(t, state), "drag": c, "axle_force": f}
        if steered:
            out |= {"steer_rate": second(t, state), "wheelbase": L, "inv_wheelbase": 1.0 / L}
        else:
            out["torque"] = second(t, state)
        return out

    return values
