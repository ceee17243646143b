"""The kinematic model (spec §15) integrated: ``scipy.integrate.solve_ivp`` (DOP853) on
:func:`ntrailer.kinematic.kinematic_field` with the inputs as signals (constants, sines, schedules, Python
callables of ``(t, z)``). The model is small and smooth between a schedule's knots; the run steps through each knot
(a new solve per piece) so that a kink of an input is never stepped over."""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import IntegrationError
from ..kinematic import kinematic_field
from ..vehicle import Vehicle

__all__ = ["integrate_kinematic", "MAX_STEPS"]

#: The most integrator steps a kinematic run may take (a run that needs more ends in an IntegrationError).
MAX_STEPS = 200_000


def integrate_kinematic(vehicle: Vehicle, z0, times: np.ndarray, speed, second, *, tol: float = 1e-10,
                        knots=()) -> tuple[np.ndarray, int]:
    """The kinematic state at ``times`` from ``z0`` with B0's rear-axle ``speed(t, z)`` and ``second(t, z)`` (the
    steering angle, or the yaw rate).

    Parameters
    ----------
    vehicle : Vehicle
    z0 : array, shape (n + 3,)
        ``(x, y, theta_0, alpha_1..alpha_n)`` at ``times[0]``.
    times : array, shape (T,)
        Increasing sample times.
    speed, second : callable
        ``(t, z) -> float``.
    tol : float
        ``rtol = atol`` of DOP853.
    knots : sequence of float
        Times where an input has a kink (each piece is solved on its own).

    Returns
    -------
    states : numpy.ndarray, shape (T, n + 3)
    steps : int
        Right-hand-side evaluations.

    Raises
    ------
    IntegrationError
        A state that is not finite, or more than :data:`MAX_STEPS` evaluations.

    Examples
    --------
    >>> from ntrailer import Vehicle
    >>> sled = Vehicle(mass=[1.0], inertia=[1.0])
    >>> Z, _ = integrate_kinematic(sled, np.zeros(3), np.array([0.0, 1.0]), lambda t, z: 2.0, lambda t, z: 0.0)
    >>> Z[-1].round(12).tolist()    # 2 along x
    [2.0, 0.0, 0.0]
    """
    times = np.asarray(times, dtype=float)
    cuts = sorted({float(times[0]), float(times[-1]), *[float(k) for k in knots if times[0] < k < times[-1]]})
    out = np.empty((len(times), len(z0)))
    z, evaluations = np.asarray(z0, dtype=float), 0
    out[0] = z
    for a, b in zip(cuts[:-1], cuts[1:]):
        inside = (times > a) & (times <= b)
        if b == cuts[-1]:
            inside |= times == b

        def f(t, y):
            return kinematic_field(y, float(speed(t, y)), float(second(t, y)), vehicle)

        sol = solve_ivp(f, (a, b), z, method="DOP853", rtol=tol, atol=tol, dense_output=True)
        evaluations += int(sol.nfev)
        if sol.status < 0 or not np.all(np.isfinite(sol.y)):
            raise IntegrationError(f"the kinematic run stopped at t = {sol.t[-1]:.6g}: {sol.message}", time=float(sol.t[-1]))
        if evaluations > MAX_STEPS:
            raise IntegrationError(f"the kinematic run needed more than {MAX_STEPS} evaluations by t = {b:.6g}",
                                   time=float(b))
        if inside.any():
            out[inside] = sol.sol(times[inside]).T  # DOP853's 7th-order dense output
        z = sol.y[:, -1]
    return out, evaluations
