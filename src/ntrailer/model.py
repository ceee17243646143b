"""The model object: one convoy in one form, naming its states, inputs and parameters (in the manner of
python-control's ``nlsys``).

A :class:`Model` is built once from a vehicle (:func:`model`) and is what planners, followers, the schema and the
engines' callers ask instead of deciding the form of B0 themselves. Its three forms are three implementations of
one interface:

* :class:`TorqueSteered`: the source's sleigh (spec §3, §11): states ``(u, omega, alpha_1..alpha_n, x, y,
  theta)``, inputs ``(force, torque)``;
* :class:`Steered`: a car-like tractor (spec §13): states ``(s, delta, alpha, x, y, theta)`` (the front wheels'
  speed and the steering angle; ``(u, omega) = w(delta) s``), inputs ``(force, steer_rate)``;
* :class:`Kinematic`: the no-slip constraints alone (spec §15): states ``(x, y, theta, alpha)``, inputs B0's
  rear-axle speed ``u`` and its steering angle ``steer`` (a steered tractor) or yaw rate ``omega``.

The decision itself is made once, in :func:`model`. The field's mathematics stays where it is defined
(:mod:`ntrailer.mechanics`, :mod:`ntrailer.kinematic`); a form says which of its variables are which.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from . import mechanics
from .errors import field_error
from .kinematic import chain_rates, yaw_rate
from .state import State
from .vehicle import Vehicle

__all__ = ["Model", "TorqueSteered", "Steered", "Kinematic", "model", "FORMS"]


class Model:
    """A convoy in one form: its named states, inputs and parameters, and the conversions between them.

    Parameters
    ----------
    vehicle : Vehicle
        The convoy.

    Raises
    ------
    NTrailerError
        ``vehicle`` is not a :class:`~ntrailer.Vehicle`; a kinematic model asked for a dynamic form's state or
        field.

    Examples
    --------
    >>> from ntrailer import convoy
    >>> m = model(convoy(1))
    >>> m.form, m.states, m.inputs
    ('torque-steered', ('u', 'omega', 'alpha_1', 'x', 'y', 'theta'), ('force', 'torque'))
    """

    #: the form's name (a key of :data:`FORMS`)
    form: ClassVar[str]
    #: the Trajectory's variables of the two states ahead of the shape (dynamic forms)
    speeds: ClassVar[tuple[str, str]]
    #: :class:`~ntrailer.State`'s keywords for them
    keywords: ClassVar[tuple[str, str]]
    #: the two inputs' names (in the Trajectory and :class:`~ntrailer.Inputs`)
    inputs: ClassVar[tuple[str, str]]
    #: the states that are zero when the convoy is at rest (indices of ``states``)
    rest: ClassVar[tuple[int, ...]]

    def __init__(self, vehicle: Vehicle) -> None:
        if not isinstance(vehicle, Vehicle):
            raise field_error("vehicle", vehicle, "a Vehicle")
        self.vehicle = vehicle
        self.n = vehicle.n

    def __repr__(self) -> str:
        return f"{type(self).__name__}(n={self.n})"

    @property
    def states(self) -> tuple[str, ...]:
        """The integrated state's names, in its order."""
        return (*self.keywords, *(f"alpha_{k}" for k in range(1, self.n + 1)), "x", "y", "theta")

    @property
    def parameters(self) -> dict[str, np.ndarray]:
        """The named parameters (spec §11): ``mass``, ``inertia``, ``com`` (n + 1 each), ``drawbar`` and
        ``hitch_offset`` (n each); :func:`ntrailer.mechanics.parameters` is their concatenation."""
        v = self.vehicle
        return {k: np.asarray(getattr(v, k), dtype=float) for k in ("mass", "inertia", "com", "drawbar", "hitch_offset")}

    @property
    def p(self) -> np.ndarray:
        """The engines' parameter vector (:func:`ntrailer.mechanics.parameters`)."""
        return mechanics.parameters(self.vehicle)

    def lock(self) -> float | None:
        """The steering lock (rad), or None where B0 is not steered by an angle."""
        return None

    def rate_limit(self) -> float | None:
        """The bound of the second input set by the vehicle (the steering rate's, rad/s), or None."""
        return None

    def turning_radius(self, share: float = 1.0) -> float:
        """The radius of the circle B0's axle is planned on at its tightest: a steered tractor's
        ``L / tan(share * steer_max)``; a torque-steered B0 turns on the spot, so the planners' choice for it,
        twice the mean drawbar (1 without a trailer), a circle its trailers follow without jack-knifing."""
        v = self.vehicle
        return 2.0 * (float(np.mean(v.drawbar)) if v.n else 1.0)

    def state(self, z: Any) -> State:
        """The :class:`~ntrailer.State` of an integrated state vector ``z`` (in :attr:`states`' order)."""
        n = self.n
        pose = dict(alpha=[float(a) for a in z[2 : 2 + n]], x=float(z[n + 2]), y=float(z[n + 3]),
                    theta=float(z[n + 4]))
        return State(**{k: float(z[i]) for i, k in enumerate(self.keywords)}, **pose)

    def rows(self, ds: Any) -> tuple[np.ndarray, np.ndarray]:
        """A Trajectory's integrated states ``(T, n + 5)`` (theta unwrapped) and its two inputs ``(T, 2)``."""
        n = self.n
        Y = np.column_stack([ds[self.speeds[0]].values, ds[self.speeds[1]].values,
                             *(ds.alpha.values.T if n else []), ds.x.values, ds.y.values, np.unwrap(ds.theta.values)])
        W = np.column_stack([ds[k].values for k in self.inputs])
        return Y, W

    def b0_speeds(self, first: Any, second: Any, xp: Any = np) -> tuple[Any, Any]:
        """B0's rear-axle speed and yaw rate ``(u, omega)`` from the two states ahead of the shape."""
        return first, second

    def steering(self, z: Any, lib: Any = np) -> tuple[Any, Any] | None:
        """``(cos delta, sin delta)`` of a planning state ``z`` where B0 has a steering angle (None: it has none)."""
        return None

    def field_keywords(self, second: Any) -> dict[str, Any]:
        """The keywords :func:`ntrailer.mechanics.field_expressions` takes for the second input's value."""
        return {"torque": second}

    #: the planner's controls (spec §14: the inputs; spec §15's kinematic planning: their rates)
    @property
    def controls(self) -> tuple[str, str]:
        return self.inputs

    def planning_rows(self, ds: Any) -> tuple[np.ndarray, np.ndarray]:
        """A Trajectory (a plan, a searched path) as the planner's states and controls: :meth:`rows`."""
        return self.rows(ds)

    def planning_vector(self, state: State) -> np.ndarray:
        """The planner's state of a :class:`~ntrailer.State`, in :attr:`states`' order (the engines' vector)."""
        return state.vector(self.vehicle)

    def planning_field(self, z: Any, w: Any, lib: Any, *, drag: Any = None, axle_force: Any = None,
                       p: Any = None) -> list:
        """The planner's ``dz/dt`` for scalar expressions (CasADi, floats): the dynamic forms' exact field
        (:func:`ntrailer.mechanics.field_expressions`, spec §11, §13) with controls ``w`` as inputs; the integrated
        work is left out. ``p``: the parameter vector (:attr:`p`'s layout) as expressions of the caller's (the
        identification's unknowns), by default the vehicle's numbers."""
        n = self.n
        p = [float(x) for x in self.p] if p is None else list(p)
        rhs = mechanics.field_expressions(z[0], z[1], [z[2 + i] for i in range(n)], z[n + 4],
                                          p, lib, force=w[0], drag=drag,
                                          axle_force=axle_force, **self.field_keywords(w[1]))
        return list(rhs[: n + 5])

    def control_bound(self, max_force: float) -> float:
        """The bound of the first control given the traction's: the traction itself (kinematic: the acceleration
        it gives the whole convoy, ``max_force / sum(mass)``)."""
        return float(max_force)


class TorqueSteered(Model):
    """B0 the source's sleigh, turned by a torque (spec §3, §11): states ``(u, omega, alpha, x, y, theta)``.

    Parameters
    ----------
    vehicle : Vehicle
        A convoy without a ``wheelbase``.

    Examples
    --------
    >>> from ntrailer import convoy
    >>> TorqueSteered(convoy(2)).state([1.0, 0.0, 0.1, 0.2, 0.0, 0.0, 0.0]).omega
    0.0
    """

    form = "torque-steered"
    speeds = ("u", "omega")
    keywords = ("u", "omega")
    inputs = ("force", "torque")
    rest = (0, 1)


class Steered(Model):
    """A car-like tractor (spec §13): states ``(s, delta, alpha, x, y, theta)``, inputs ``(force, steer_rate)``.

    Parameters
    ----------
    vehicle : Vehicle
        A convoy with a ``wheelbase``.

    Examples
    --------
    >>> from ntrailer import presets
    >>> m = model(presets.preset("car-caravan"))
    >>> m.form, m.states[:2], m.inputs[1], m.lock()
    ('steered', ('s', 'steer'), 'steer_rate', 0.6)
    """

    form = "steered"
    speeds = ("front_speed", "steer")
    keywords = ("s", "steer")
    inputs = ("force", "steer_rate")
    rest = (0,)  # the angle may stay turned at rest

    def lock(self) -> float | None:
        return self.vehicle.steer_max

    def rate_limit(self) -> float | None:
        return self.vehicle.steer_rate_max

    def turning_radius(self, share: float = 1.0) -> float:
        return float(self.vehicle.wheelbase / np.tan(share * self.vehicle.steer_max))

    def b0_speeds(self, first: Any, second: Any, xp: Any = np) -> tuple[Any, Any]:
        return mechanics.steered_speeds(first, second, self.vehicle.wheelbase, xp)

    def steering(self, z: Any, lib: Any = np) -> tuple[Any, Any] | None:
        return lib.cos(z[1]), lib.sin(z[1])

    def field_keywords(self, second: Any) -> dict[str, Any]:
        return {"steer_rate": second, "wheelbase": self.vehicle.wheelbase}


class Kinematic(Model):
    """The kinematic model of the convoy (spec §15): states ``(x, y, theta, alpha)``; inputs B0's rear-axle
    speed ``u`` and its steering angle ``steer`` (a steered tractor) or its yaw rate ``omega``.

    Parameters
    ----------
    vehicle : Vehicle
        Any convoy.

    Examples
    --------
    >>> from ntrailer import presets
    >>> m = model(presets.preset("car-caravan"), "kinematic")
    >>> m.states, m.inputs
    (('x', 'y', 'theta', 'alpha_1'), ('u', 'steer'))
    """

    form = "kinematic"
    speeds = ()
    keywords = ()
    rest = (0,)  # the planner's: at rest, the speed is zero (the angle, or the yaw rate, may stay)

    def __init__(self, vehicle: Vehicle) -> None:
        super().__init__(vehicle)
        self.inputs = ("u", "steer") if vehicle.steered else ("u", "omega")

    @property
    def controls(self) -> tuple[str, str]:
        """The planner's controls (spec §15): B0's acceleration and the rate of its second input."""
        return ("acceleration", "steer_rate" if self.vehicle.steered else "yaw_acceleration")

    @property
    def planning_states(self) -> tuple[str, ...]:
        """The planner's state: B0's speed and second input ahead of the shape and pose (the dynamic forms'
        layout, so that one transcription serves every form)."""
        return (*self.inputs, *(f"alpha_{k}" for k in range(1, self.n + 1)), "x", "y", "theta")

    def planning_vector(self, state: State) -> np.ndarray:
        v = self.vehicle
        if v.steered:
            d = 0.0 if state.steer is None else float(state.steer)
            u = float(state.u) if state.u is not None else float(state.s or 0.0) * float(np.cos(d))
            second = d
        else:
            u, second = float(state.u or 0.0), float(state.omega or 0.0)
        return np.array([u, second, *state.alpha, state.x, state.y, state.theta], dtype=float)

    def planning_field(self, z: Any, w: Any, lib: Any, *, drag: Any = None, axle_force: Any = None,
                       p: Any = None) -> list:
        """``(udot, seconddot, alphadot, xdot, ydot, thetadot)`` = ``(w_0, w_1, ...)`` and spec §15's recursion
        (:func:`ntrailer.kinematic.chain_rates`, the scalar form of :func:`ntrailer.kinematic.kinematic_field`);
        passive forces (and ``p``'s masses) do not enter a kinematic model."""
        n = self.n
        u, omega = self.b0_speeds(z[0], z[1], lib)
        r = chain_rates(u, omega, [z[2 + i] for i in range(n)], z[n + 4], self.vehicle, lib)
        return [w[0], w[1], *r[3:], *r[:3]]

    def control_bound(self, max_force: float) -> float:
        return float(max_force) / float(sum(self.vehicle.mass))

    @property
    def states(self) -> tuple[str, ...]:
        return ("x", "y", "theta", *(f"alpha_{k}" for k in range(1, self.n + 1)))

    def lock(self) -> float | None:
        return self.vehicle.steer_max if self.vehicle.steered else None

    def rate_limit(self) -> float | None:
        return self.vehicle.steer_rate_max if self.vehicle.steered else None

    def turning_radius(self, share: float = 1.0) -> float:
        return (Steered if self.vehicle.steered else TorqueSteered)(self.vehicle).turning_radius(share)

    def state(self, z: Any) -> State:
        raise field_error("form", self.form, "a dynamic form: the kinematic state has no speeds (a State needs them)")

    def planning_rows(self, ds: Any) -> tuple[np.ndarray, np.ndarray]:
        """``(u, second, alpha, x, y, theta)`` and ``(udot, seconddot)`` of a Trajectory of either form (the rates
        by differences where the run does not hold them)."""
        n, t = self.n, ds.time.values
        u = ds.u.values if "u" in ds else ds.front_speed.values * np.cos(ds.steer.values)
        second = ds[self.inputs[1]].values
        rate = ds.steer_rate.values if "steer_rate" in ds else np.gradient(second, t)
        Y = np.column_stack([u, second, *(ds.alpha.values.T if n else []), ds.x.values, ds.y.values,
                             np.unwrap(ds.theta.values)])
        return Y, np.column_stack([np.gradient(u, t), rate])

    def rows(self, ds: Any) -> tuple[np.ndarray, np.ndarray]:
        n = self.n
        Y = np.column_stack([ds.x.values, ds.y.values, np.unwrap(ds.theta.values), *(ds.alpha.values.T if n else [])])
        W = np.column_stack([ds.u.values, ds[self.inputs[1]].values])
        return Y, W

    def b0_speeds(self, first: Any, second: Any, xp: Any = np) -> tuple[Any, Any]:
        return first, yaw_rate(self.vehicle, first, second, xp)

    def field_keywords(self, second: Any) -> dict[str, Any]:
        raise field_error("form", self.form, "a dynamic form: the kinematic model has no forces")


#: The forms by name.
FORMS: dict[str, type[Model]] = {"torque-steered": TorqueSteered, "steered": Steered, "kinematic": Kinematic}


def model(vehicle: Vehicle, form: str | None = None) -> Model:
    """The model of ``vehicle`` in ``form``: by default its dynamic form (:class:`Steered` with a ``wheelbase``,
    :class:`TorqueSteered` without), the one place that decides it.

    Parameters
    ----------
    vehicle : Vehicle
        The convoy.
    form : {"torque-steered", "steered", "kinematic"}, optional
        ``"kinematic"`` for the kinematic model (spec §15); a dynamic form must be the vehicle's own.

    Returns
    -------
    Model

    Raises
    ------
    NTrailerError
        An unknown form, or a dynamic form the vehicle does not have.

    Examples
    --------
    >>> from ntrailer import convoy
    >>> model(convoy(2)).rest, model(convoy(2), "kinematic").inputs
    ((0, 1), ('u', 'omega'))
    """
    own = "steered" if getattr(vehicle, "steered", False) else "torque-steered"
    if form is None:
        form = own
    if not isinstance(form, str) or form not in FORMS:
        raise field_error("form", form, f"one of {sorted(FORMS)}")
    if form != "kinematic" and form != own:
        raise field_error("form", form, f"{own!r} (the vehicle's own B0) or 'kinematic'")
    return FORMS[form](vehicle)
