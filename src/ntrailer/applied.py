"""Applied forces (spec §11): traction/braking and yaw torque on B0, drag and forces on every axle.

An :class:`Inputs` holds

* ``force`` -- along B0's axis at its axle midpoint (traction > 0, braking < 0) -- and ``torque``
  -- a yaw torque on B0 -- each a *signal*: a number (:class:`Constant`), a :class:`Sine`
  ``offset + amplitude sin(2 pi t / period + phase)``, a piecewise-linear :class:`Schedule`
  (held at its first value before its first time and at its last value after its last), or a
  Python callable of ``(t, state)`` (:class:`Function`, on the engines that can call Python);
* ``axle_drag`` ``c_0..c_n`` (viscous force ``-c_i u_i`` along each axle) and ``axle_force``
  ``f_0..f_n`` (a constant force along each axle: brakes or driven axles).

Their generalized forces are ``Q = (F, tau) + sum_i (f_i - c_i u_i) Phi_i[row 0]`` and their power
``F u + tau omega + sum_i (f_i - c_i u_i) u_i`` (:func:`ntrailer.mechanics.power`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from .errors import NTrailerError, field_error
from .parsing import element, moderate, read_csv_columns, real

__all__ = ["Constant", "Sine", "Schedule", "Slope", "Function", "Inputs", "signal", "COASTING", "from_schedule_csv",
           "drag_force_arrays", "sine_parameters", "rate_of"]


@dataclass(frozen=True)
class Constant:
    """A constant signal.

    Parameters
    ----------
    value : float
        The force or torque, at every time.

    Examples
    --------
    >>> float(Constant(2.5)(7.0))
    2.5
    """

    value: float = 0.0
    kind = "constant"

    def __post_init__(self) -> None:
        object.__setattr__(self, "value", moderate("value", self.value, lower=False))

    def __call__(self, t: Any, state: Any = None) -> Any:
        return self.value + 0.0 * np.asarray(t, dtype=float)

    def knots(self) -> tuple[float, ...]:
        return ()


@dataclass(frozen=True)
class Sine:
    """``offset + amplitude * sin(2 pi t / period + phase)``.

    Parameters
    ----------
    offset, amplitude : float
        Mean value and amplitude.
    period : float
        Period in time units (> 0).
    phase : float
        Phase in radians.

    Raises
    ------
    NTrailerError
        When ``period`` is not > 0 or a field is not a finite real.

    Examples
    --------
    >>> round(float(Sine(offset=1.0, amplitude=0.5, period=4.0)(1.0)), 12)   # a quarter period: the crest
    1.5
    """

    offset: float = 0.0
    amplitude: float = 0.0
    period: float = 1.0
    phase: float = 0.0
    kind = "sine"

    def __post_init__(self) -> None:
        for name in ("offset", "amplitude", "period", "phase"):
            object.__setattr__(self, name, moderate(name, getattr(self, name), lower=name == "period"))
        if self.period <= 0:
            raise field_error("period", self.period, "> 0 (period of the sine, in time units)")

    def __call__(self, t: Any, state: Any = None) -> Any:
        return self.offset + self.amplitude * np.sin(2 * np.pi * np.asarray(t, dtype=float) / self.period + self.phase)

    def knots(self) -> tuple[float, ...]:
        return ()


@dataclass(frozen=True)
class Schedule:
    """Piecewise linear through ``(times[k], values[k])``; constant before the first and after the last time.

    Parameters
    ----------
    times : sequence of float
        Increasing times (at least one).
    values : sequence of float
        The signal at those times.

    Raises
    ------
    NTrailerError
        When there are no rows, the values do not match the times, or the times do not increase (naming
        the row).

    Examples
    --------
    >>> s = Schedule((0.0, 2.0), (0.0, 4.0))
    >>> float(s(1.0)), float(s(5.0)), s.knots()      # held after the last row
    (2.0, 4.0, (0.0, 2.0))
    """

    times: tuple[float, ...]
    values: tuple[float, ...]
    kind = "schedule"

    def __post_init__(self) -> None:
        t = tuple(real(f"schedule.t[{i}]", x) for i, x in enumerate(self.times))
        v = tuple(moderate(f"schedule.value[{i}]", x, lower=False) for i, x in enumerate(self.values))
        if len(t) == 0 or len(t) != len(v):
            raise field_error("schedule", f"{len(t)} times, {len(v)} values", "at least one row, as many values as times")
        for i in range(1, len(t)):
            if not t[i] > t[i - 1]:
                raise NTrailerError(f"`schedule.t` must increase from row to row; row {i + 1} has t = {t[i]!r} after "
                                    f"t = {t[i - 1]!r}", field="schedule.t", value=t[i], allowed="increasing times")
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "values", v)
        # arrays for the lookups (evaluation and each piece's line in O(log rows), not a conversion per call)
        for name, data in (("_t", t), ("_v", v)):
            arr = np.array(data, dtype=float)
            arr.flags.writeable = False
            object.__setattr__(self, name, arr)

    def __call__(self, t: Any, state: Any = None) -> Any:
        return np.interp(np.asarray(t, dtype=float), self._t, self._v)

    def segment(self, t: float) -> tuple[float, float]:
        """``(intercept, slope)`` of the piece that holds just after time ``t``: value = intercept + slope t."""
        T, V = self._t, self._v
        k = int(np.searchsorted(T, t, side="right"))
        if k == 0 or k == len(T):
            return float(V[0] if k == 0 else V[-1]), 0.0
        slope = float((V[k] - V[k - 1]) / (T[k] - T[k - 1]))
        return float(V[k - 1] - slope * T[k - 1]), slope

    def knots(self) -> tuple[float, ...]:
        return self.times


@dataclass(frozen=True)
class Function:
    """Any Python callable ``f(t, state) -> float`` (``state``: the integrated vector); scipy only.

    ``breaks``: times where ``f`` is not smooth (engines stop and restart there, as at a schedule's knots).

    Parameters
    ----------
    fn : callable
        ``f(t, state) -> float``.
    breaks : tuple of float
        Times where ``f`` is not smooth.

    Examples
    --------
    >>> f = Function(lambda t, y: 2 * t, breaks=(1.0,))
    >>> f(3.0), f.knots()
    (6.0, (1.0,))
    """

    fn: Callable[[float, np.ndarray], float]
    breaks: tuple[float, ...] = ()
    name: str = "input"  #: the field it drives (force, torque), for messages
    kind = "function"

    def __call__(self, t: Any, state: Any = None) -> Any:
        out = self.fn(t, state)
        if isinstance(out, (int, float, np.integer, np.floating)) and not isinstance(out, bool):
            return out
        try:
            return float(out)  # a 0-d array or another number type
        except (TypeError, ValueError):
            raise NTrailerError(f"`{self.name}` (a Python function) returned {out!r} at t = {float(t):.6g}, not a "
                                "number", field=self.name, value=repr(out)[:80], allowed="a real number") from None

    def knots(self) -> tuple[float, ...]:
        return tuple(self.breaks)


@dataclass(frozen=True)
class Slope:
    """The rate of a :class:`Schedule`: piecewise constant, each piece's slope (0 before the first and after
    the last time); what a steering-angle schedule's rate is (spec §13), integrated by the engines.

    Parameters
    ----------
    schedule : Schedule

    Examples
    --------
    >>> r = Slope(Schedule((0.0, 2.0, 3.0), (0.0, 1.0, 1.0)))
    >>> float(r(1.0)), float(r(2.5)), r.segment(1.0), r.knots()
    (0.5, 0.0, (0.5, 0.0), (0.0, 2.0, 3.0))
    """

    schedule: Schedule
    kind = "schedule"

    def __call__(self, t: Any, state: Any = None) -> Any:
        T, V = self.schedule._t, self.schedule._v
        t = np.asarray(t, dtype=float)
        if len(T) < 2:
            return 0.0 * t
        slopes = np.concatenate([[0.0], np.diff(V) / np.diff(T), [0.0]])
        return slopes[np.searchsorted(T, t, side="right")]

    def segment(self, t: float) -> tuple[float, float]:
        """``(value, 0)`` on the piece that holds just after ``t`` (a constant: intercept = the slope)."""
        return self.schedule.segment(t)[1], 0.0

    def knots(self) -> tuple[float, ...]:
        return self.schedule.times


Signal = Constant | Sine | Schedule | Slope | Function


def rate_of(s: Signal) -> Signal:
    """The time derivative of a signal: what a prescribed steering angle's rate is (spec §13).

    Parameters
    ----------
    s : Constant, Sine or Schedule

    Returns
    -------
    Constant, Sine or Slope

    Raises
    ------
    NTrailerError
        For a Python callable (its derivative is unknown: give the rate itself).

    Examples
    --------
    >>> rate_of(Constant(0.3)), round(float(rate_of(Sine(amplitude=0.2, period=4.0))(0.0)), 12)
    (Constant(value=0.0), 0.314159265359)
    """
    if isinstance(s, Constant):
        return Constant(0.0)
    if isinstance(s, Sine):
        return Sine(offset=0.0, amplitude=s.amplitude * 2 * math.pi / s.period, period=s.period,
                    phase=s.phase + math.pi / 2)
    if isinstance(s, Schedule):
        return Slope(s)
    raise NTrailerError("`steer` as a Python function has no known rate: give `steer_rate` (a callable of (t, state)), "
                        "which the engines integrate into the steering angle", field="steer", value="python",
                        allowed="a number, a sine or a schedule (or steer_rate as a callable)")


def signal(name: str, value: Any) -> Signal:
    """A signal from a number, a signal object, a mapping ``{offset, amplitude, period, phase}`` or a callable.

    Parameters
    ----------
    name : str
        The field, for error messages (``force``, ``torque``).
    value : number, mapping, signal or callable

    Returns
    -------
    Constant, Sine, Schedule or Function

    Raises
    ------
    NTrailerError
        Anything else, or a mapping with unknown or bad keys.

    Examples
    --------
    >>> signal("force", 2.0), signal("torque", {"amplitude": 1.0, "period": 2.0})
    (Constant(value=2.0), Sine(offset=0.0, amplitude=1.0, period=2.0, phase=0.0))
    """
    if isinstance(value, (Constant, Sine, Schedule, Slope, Function)):
        return value
    if isinstance(value, dict):
        allowed = ("offset", "amplitude", "period", "phase")
        unknown = [k for k in value if k not in allowed]
        if unknown:
            raise NTrailerError(f"unknown key(s) {unknown} in `{name}`; a sine takes {list(allowed)}", field=name,
                                value=value, allowed=str(list(allowed)))
        missing = [k for k in ("amplitude", "period") if k not in value]
        if missing:
            raise NTrailerError(f"`{name}` is a sine {{offset, amplitude, period, phase}} without {missing}: give "
                                "amplitude and period (offset and phase default to 0)", field=f"{name}.{missing[0]}",
                                value=value, allowed="amplitude and period")
        try:
            return Sine(**value)
        except NTrailerError as exc:
            raise NTrailerError(f"`{name}.{exc.field}`: {exc}", field=f"{name}.{exc.field}", value=exc.value,
                                allowed=exc.allowed) from None
    if callable(value):
        return Function(value, name=name)
    return Constant(moderate(name, value, "a number, a sine {offset, amplitude, period, phase}, a schedule or a callable",
                             lower=False))


def _axle_values(name: str, values: Any) -> float | tuple[float, ...] | None:
    """One number for every axle or a list of them, each finite (drag ``>= 0``); lengths come later."""
    if values is None:
        return None
    scalar = isinstance(values, (int, float, np.integer, np.floating)) and not isinstance(values, bool)
    if not scalar and (isinstance(values, (str, bytes, dict)) or not hasattr(values, "__len__")):
        raise field_error(name, values, "a list of n + 1 numbers (one per axle, B0..Bn) or one number for all")
    out = []
    for i, v in enumerate([values] if scalar else values):
        label = name if scalar else element(name, i)
        v = moderate(label, v, lower=False)
        if name == "axle_drag" and v < 0:
            raise NTrailerError(f"`{label}` = {v!r}: must be >= 0 (a viscous coefficient)", field=label, value=v,
                                allowed=">= 0")
        out.append(v)
    return out[0] if scalar else tuple(out)


def _per_axle(name: str, values: float | tuple[float, ...] | None, n: int) -> tuple[float, ...] | None:
    """Checked values expanded to (and their count checked against) the ``n + 1`` axles."""
    if values is None or isinstance(values, tuple) and len(values) == n + 1:
        return values
    if isinstance(values, float):
        return (values,) * (n + 1)
    raise field_error(name, list(values), f"a list of n + 1 = {n + 1} numbers (one per axle, B0..Bn) or one number "
                      "for all")


@dataclass(frozen=True)
class Inputs:
    """The applied forces of a run (spec §11; see the module docstring).

    Parameters
    ----------
    force, torque
        Signals (numbers, :class:`Sine`, :class:`Schedule`, mappings ``{offset, amplitude, period,
        phase}`` or callables of ``(t, state)``).
    axle_drag, axle_force : sequence of float, optional
        ``n + 1`` values (or one number for every axle): ``c_i >= 0`` and ``f_i``.
    steer, steer_rate : optional
        For a steered tractor (a vehicle with a ``wheelbase``, spec §13), one of: the steering angle
        ``delta(t)`` in rad (a number, a sine or a schedule) or its rate (a signal of any kind, a Python
        callable included), integrated from the initial state's ``steer``. Neither: the angle is held.
        ``torque`` must then be 0: the front axle takes any yaw torque.

    Raises
    ------
    NTrailerError
        A signal or axle value that is not one (naming the field), both ``steer`` and ``steer_rate``, or a
        Python callable as ``steer``.

    Examples
    --------
    >>> i = Inputs(force=2.0, torque={"amplitude": 0.5, "period": 4.0})
    >>> float(i.force(1.0)), round(float(i.torque(1.0)), 12), i.coasting
    (2.0, 0.5, False)
    """

    force: Any = 0.0
    torque: Any = 0.0
    axle_drag: Any = None
    axle_force: Any = None
    steer: Any = None
    steer_rate: Any = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "force", signal("force", self.force))
        object.__setattr__(self, "torque", signal("torque", self.torque))
        for name in ("axle_drag", "axle_force"):
            object.__setattr__(self, name, _axle_values(name, getattr(self, name)))
        if self.steer is not None and self.steer_rate is not None:
            raise NTrailerError("give either `steer` (the steering angle) or `steer_rate` (its rate), not both",
                                field="steer_rate", value="both", allowed="one of steer, steer_rate")
        for name in ("steer", "steer_rate"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, signal(name, getattr(self, name)))
        if self.steer is not None:
            rate_of(self.steer)  # refuses a Python callable, saying what to give instead

    @property
    def steering(self) -> bool:
        """Whether a steering angle or rate is given (a steered tractor's input, spec §13)."""
        return self.steer is not None or self.steer_rate is not None

    @property
    def rate(self):
        """The steering rate the engines integrate: ``steer_rate``, the derivative of ``steer``, or 0 (held)."""
        if self.steer_rate is not None:
            return self.steer_rate
        return Constant(0.0) if self.steer is None else rate_of(self.steer)

    def check_vehicle(self, vehicle) -> None:
        """Refuse inputs the vehicle cannot take: a steering input without a steered front axle, or a yaw
        torque with one (spec §13), each naming the field and why."""
        if vehicle.steered:
            if not (self.torque.kind == "constant" and self.torque.value == 0):
                raise NTrailerError("`torque` with a steered tractor: its front axle's side force takes any yaw torque "
                                    "(spec §13); turn it with `steer` (the angle) or `steer_rate`", field="torque",
                                    value=getattr(self.torque, "value", self.torque.kind),
                                    allowed="0 with a wheelbase")
        elif self.steering:
            name = "steer" if self.steer is not None else "steer_rate"
            raise NTrailerError(f"`{name}` needs a steered tractor: give the vehicle a `wheelbase` (its front axle), or "
                                "turn this B0 with `torque`", field=name, value="given", allowed="a vehicle with wheelbase")

    def for_vehicle(self, n: int) -> "Inputs":
        """A copy with ``axle_drag`` and ``axle_force`` checked against (and expanded to) ``n + 1`` axles."""
        return Inputs(self.force, self.torque, _per_axle("axle_drag", self.axle_drag, n),
                      _per_axle("axle_force", self.axle_force, n), self.steer, self.steer_rate)

    @property
    def coasting(self) -> bool:
        """No force of any kind: the source's free motion (energy conserved)."""
        zero = lambda s: isinstance(s, Constant) and s.value == 0  # noqa: E731
        drags = [v for v in (self.axle_drag, self.axle_force) if v is not None]
        return zero(self.force) and zero(self.torque) and not any(
            (x != 0) for v in drags for x in (v if isinstance(v, tuple) else (v,)))

    @property
    def calls_python(self) -> bool:
        """Whether a signal is a Python callable (only engines that call Python can take it)."""
        return any(isinstance(s, Function) for s in (self.force, self.torque, self.steer_rate))

    def knots(self) -> tuple[float, ...]:
        """Times where a schedule changes slope: engines stop there and restart."""
        steering = set() if not self.steering else set(self.rate.knots())
        return tuple(sorted(set(self.force.knots()) | set(self.torque.knots()) | steering))

    def to_dict(self) -> dict[str, Any]:
        """A JSON/NetCDF-friendly description (callables shown by name)."""
        def desc(s):
            if isinstance(s, Constant):
                return s.value
            if isinstance(s, Sine):
                return {"offset": s.offset, "amplitude": s.amplitude, "period": s.period, "phase": s.phase}
            if isinstance(s, Schedule):
                return {"t": list(s.times), "value": list(s.values)}
            return f"python:{getattr(s.fn, '__name__', 'callable')}"
        out: dict[str, Any] = {"force": desc(self.force), "torque": desc(self.torque)}
        for name in ("steer", "steer_rate"):
            if getattr(self, name) is not None:
                out[name] = desc(getattr(self, name))
        for name in ("axle_drag", "axle_force"):
            v = getattr(self, name)
            if v is not None:
                out[name] = list(v) if isinstance(v, tuple) else v
        return out


#: No applied force: the source's coasting convoy.
COASTING = Inputs()


def from_schedule_csv(path: Any, *, field: str = "schedule") -> tuple[Schedule, Schedule]:
    """``(force, torque)`` schedules from a CSV with a header row ``t,force,torque``.

    Parameters
    ----------
    path : str or os.PathLike
        The CSV file.
    field : str
        The name errors call it by.

    Returns
    -------
    force, torque : Schedule

    Raises
    ------
    NTrailerError
        The file cannot be read, is empty, lacks a column or has a cell that is not a number; times that do
        not increase.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "s.csv"
    >>> _ = f.write_text("t,force,torque\\n0,0,0\\n2,1,0.5\\n")
    >>> F, T = from_schedule_csv(f)
    >>> float(F(1.0)), float(T(5.0))
    (0.5, 0.5)
    """
    cols = read_csv_columns(path, ("t", "force", "torque"), field=field)
    return Schedule(tuple(cols["t"]), tuple(cols["force"])), Schedule(tuple(cols["t"]), tuple(cols["torque"]))


def sine_parameters(s: Constant | Sine) -> tuple[float, float, float, float]:
    """``(offset, amplitude, 2 pi / period, phase)`` of a sine, a constant being a sine of amplitude 0: how the
    engines carry a smooth signal as runtime parameters (``offset + amplitude sin(omega t + phase)``).

    Parameters
    ----------
    s : Constant or Sine

    Returns
    -------
    offset, amplitude, angular_frequency, phase : float

    Examples
    --------
    >>> [round(x, 12) for x in sine_parameters(Sine(offset=1.0, amplitude=0.5, period=4.0))]
    [1.0, 0.5, 1.570796326795, 0.0]
    """
    if isinstance(s, Constant):
        return s.value, 0.0, 0.0, 0.0
    return s.offset, s.amplitude, 2 * math.pi / s.period, s.phase


def drag_force_arrays(inputs: Inputs, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``(c, f)`` as arrays of ``n + 1`` (zeros where not given): spec §11's axle loads.

    Parameters
    ----------
    inputs : Inputs
    n : int
        Trailers.

    Returns
    -------
    c, f : numpy.ndarray, shape (n + 1,)
        Axle drag coefficients and axle forces.

    Examples
    --------
    >>> [a.tolist() for a in drag_force_arrays(Inputs(axle_drag=0.1), 2)]
    [[0.1, 0.1, 0.1], [0.0, 0.0, 0.0]]
    """
    c = np.zeros(n + 1) if inputs.axle_drag is None else np.broadcast_to(np.asarray(inputs.axle_drag, float), (n + 1,))
    f = np.zeros(n + 1) if inputs.axle_force is None else np.broadcast_to(np.asarray(inputs.axle_force, float), (n + 1,))
    return np.array(c), np.array(f)
