"""Stepping the exact inertial model with inputs held over each step: one convoy on heyoka, a batch on JAX.

Environments and controllers step the model (spec §11, §13) in short pieces with the inputs held constant over
each piece (a zero-order hold): traction ``F`` and the second input (a steered tractor's steering rate, a
torque-steered B0's yaw torque). Both steppers take and return the engines' state ``(s, delta, alpha_1..alpha_n,
x, y, theta)`` (a torque-steered B0: ``(u, omega, ...)``):

* :class:`Stepper` -- one convoy, heyoka's Taylor integrator for the general field with the inputs as runtime
  parameters: built once per vehicle structure (the engines' caches), each step sets two parameters and
  propagates;
* :class:`BatchStepper` -- many convoys of one vehicle in one call: the array definition of the field
  (:func:`ntrailer.mechanics.vector_field` on ``jax.numpy``, batched over a leading axis) through one jitted
  diffrax solve (Dopri5, adaptive, one step size for the batch), compiled once per ``(n, batch size)``.

The two integrate the same field by different methods, so each checks the other (``tests/test_gym.py``).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from .. import mechanics
from ..applied import Inputs
from ..errors import IntegrationError, field_error
from ..vehicle import Vehicle
from .heyoka_system import build_general
from .jax_engine import array_namespace

__all__ = ["Stepper", "BatchStepper"]

#: Steps one batch step may take (a static bound of diffrax's loop); a step that needs more raises.
BATCH_MAX_STEPS = 4096


class Stepper:
    """One convoy stepped on heyoka with ``force`` and the second input held over each step.

    Parameters
    ----------
    vehicle : Vehicle
        Any convoy (a steered tractor's second input is its steering rate, a torque-steered B0's its torque).
    tol : float, optional
        The Taylor method's tolerance (default 1e-12).
    max_steps : int
        The most integrator steps one :meth:`step` may take (default 100,000).

    Examples
    --------
    >>> from ntrailer import presets
    >>> truck = presets.preset("tractor-semitrailer")
    >>> st = Stepper(truck)
    >>> y = st.step(np.zeros(truck.n + 5), 1000.0, 0.0, 1.0)     # 1000 N for 1 s from rest, straight
    >>> round(float(y[0]) * float(sum(truck.mass)) / 1000.0, 9)  # s = F t / total mass
    1.0
    """

    def __init__(self, vehicle: Vehicle, tol: float | None = None, max_steps: int = 100_000) -> None:
        self.vehicle = vehicle
        self.tol = 1e-12 if tol is None else float(tol)
        second = {"steer_rate": 1.0} if vehicle.steered else {"torque": 1.0}
        inputs = Inputs(force=1.0, **second)  # non-zero constants: both are live parameters of the system
        self.ta, self.system, self.compile_s = build_general(vehicle, inputs, self.tol)
        self.pars = self.system.pars(vehicle, inputs, 0.0)
        self.slots = (self.system.slot("force"), self.system.slot("steer_rate" if vehicle.steered else "torque"))
        self.size = vehicle.n + 5
        self.max_steps = int(max_steps)

    def step(self, y, force: float, second: float, dt: float) -> np.ndarray:
        """The state ``dt`` after ``y`` with ``force`` and ``second`` held.

        Parameters
        ----------
        y : array, shape (n + 5,)
        force, second : float
            Traction, and the steering rate (steered) or the yaw torque.
        dt : float
            > 0.

        Returns
        -------
        numpy.ndarray, shape (n + 5,)

        Raises
        ------
        IntegrationError
            A state that became non-finite, or more than ``max_steps`` steps.
        """
        ta = self.ta
        self.pars[self.slots[0]], self.pars[self.slots[1]] = force, second
        ta.pars[:] = self.pars[: len(ta.pars)]
        ta.state[: self.size] = y
        ta.state[self.size :] = 0.0  # the work of the forces, not kept between steps
        ta.time = 0.0
        outcome = str(ta.propagate_until(float(dt), max_steps=self.max_steps)[0])
        if "time_limit" not in outcome or not np.all(np.isfinite(ta.state)):
            raise IntegrationError(f"a step of {dt} did not complete: heyoka's outcome {outcome}", time=float(ta.time))
        return np.array(ta.state[: self.size])


@lru_cache(maxsize=None)
def _batch_solve(n: int, steered: bool):
    xp = array_namespace()  # JAX in float64, its cos and sin routed around XLA's CPU slow paths
    import diffrax
    import jax
    import jax.numpy as jnp

    k = mechanics.parameter_count(n)

    def field(t, y, args):
        p, force, second, wheelbase = args
        kw = {"steer_rate": second, "wheelbase": wheelbase} if steered else {"torque": second}
        return mechanics.vector_field(y, p[:k], xp=xp, force=force, **kw)

    term, solver = diffrax.ODETerm(field), diffrax.Dopri5()

    def solve(y0, p, force, second, wheelbase, dt, tol):
        sol = diffrax.diffeqsolve(term, solver, 0.0, dt, dt / 4, y0, args=(p, force, second, wheelbase),
                                  saveat=diffrax.SaveAt(t1=True),
                                  stepsize_controller=diffrax.PIDController(rtol=tol, atol=tol),
                                  max_steps=BATCH_MAX_STEPS, throw=False)
        ok = sol.result == diffrax.RESULTS.successful
        return sol.ys[0], jnp.where(ok, sol.stats["num_accepted_steps"], -1)

    return jax.jit(solve)


class BatchStepper:
    """Many copies of one convoy stepped in one call (JAX + diffrax), each with its own held inputs.

    Parameters
    ----------
    vehicle : Vehicle
        Any convoy.
    tol : float
        Relative and absolute tolerance of the adaptive step (default 1e-9).

    Raises
    ------
    NTrailerError
        A tolerance outside (0, 1).

    Examples
    --------
    >>> from ntrailer import presets
    >>> truck = presets.preset("tractor-semitrailer")
    >>> Y = BatchStepper(truck).step(np.zeros((3, truck.n + 5)), [0.0, 1000.0, 2000.0], [0.0] * 3, 1.0)
    >>> (Y[:, 0] * float(sum(truck.mass)) / 1000.0).round(9).tolist()    # s = F t / total mass
    [0.0, 1.0, 2.0]
    """

    def __init__(self, vehicle: Vehicle, tol: float = 1e-9) -> None:
        self.vehicle, self.tol = vehicle, float(tol)
        if not 0 < self.tol < 1:
            raise field_error("tol", tol, "in (0, 1)")
        self.params = mechanics.parameters(vehicle)
        self.wheelbase = vehicle.wheelbase if vehicle.steered else 0.0
        self._solve = _batch_solve(vehicle.n, vehicle.steered)
        self.steps = 0  #: integrator steps taken by the last :meth:`step`

    def step(self, Y, force, second, dt: float) -> np.ndarray:
        """The states ``dt`` after ``Y``, each with its own ``force`` and ``second`` held.

        Parameters
        ----------
        Y : array, shape (batch, n + 5)
        force, second : array, shape (batch,)
        dt : float

        Returns
        -------
        numpy.ndarray, shape (batch, n + 5)

        Raises
        ------
        IntegrationError
            When the solve fails (a state blew up, or more than ``BATCH_MAX_STEPS`` steps).
        """
        Y = np.asarray(Y, dtype=float)
        f = np.broadcast_to(np.asarray(force, dtype=float), Y.shape[:1])
        r = np.broadcast_to(np.asarray(second, dtype=float), Y.shape[:1])
        out, steps = self._solve(Y, self.params, f, r, self.wheelbase, float(dt), self.tol)
        self.steps = int(steps)
        out = np.array(out)  # a writable copy
        if self.steps < 0 or not np.all(np.isfinite(out)):
            raise IntegrationError(f"a batch step of {dt} did not complete (more than {BATCH_MAX_STEPS} steps, or a "
                                   "state that blew up)", time=math.nan)
        return out
