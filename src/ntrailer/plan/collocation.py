"""Hermite–Simpson collocation (spec §14's transcription), written once for every fit and plan that uses it.

Separated form, fourth order: on intervals of length ``h`` between nodes ``Z[:, k]`` with midpoints ``Zm[:, k]``
and the field's values ``F`` at the nodes and ``Fm`` at the midpoints, a trajectory satisfies the dynamics where
both residuals of :func:`hermite_simpson` vanish. The optimal planner (:mod:`ntrailer.plan.optimal`) and the fit
to a log (:mod:`ntrailer.analysis.identification`) constrain them to zero.
"""

from __future__ import annotations

from typing import Any

__all__ = ["hermite_simpson"]


def hermite_simpson(Z: Any, Zm: Any, F: Any, Fm: Any, h: Any) -> tuple[Any, Any]:
    """The two residuals of Hermite–Simpson collocation, column ``k`` for interval ``k``:

    ``midpoint = Zm - (Z_k + Z_(k+1)) / 2 - h / 8 (F_k - F_(k+1))`` (the cubic's value at the midpoint) and
    ``defect = Z_(k+1) - Z_k - h / 6 (F_k + 4 Fm_k + F_(k+1))`` (Simpson's rule for its integral).

    Parameters
    ----------
    Z, F : matrix, shape (states, N + 1)
        The nodes and the field there (CasADi or NumPy).
    Zm, Fm : matrix, shape (states, N)
        The midpoints and the field there.
    h : scalar or matrix
        The intervals' lengths (a scalar, or one per column).

    Returns
    -------
    midpoint, defect : matrix, shape (states, N)

    Examples
    --------
    ``zdot = z`` over one interval of 0.1 from ``z = 1``: the defect is Simpson's error, fourth order.

    >>> import numpy as np
    >>> h = 0.1
    >>> Z, Zm = np.array([[1.0, np.exp(h)]]), np.array([[np.exp(h / 2)]])
    >>> mid, defect = hermite_simpson(Z, Zm, Z, Zm, h)
    >>> bool(abs(defect[0, 0]) < 1e-7), bool(abs(mid[0, 0]) < 1e-5)
    (True, True)
    """
    midpoint = Zm - (Z[:, :-1] + Z[:, 1:]) / 2 - h / 8 * (F[:, :-1] - F[:, 1:])
    defect = Z[:, 1:] - Z[:, :-1] - h / 6 * (F[:, :-1] + 4 * Fm + F[:, 1:])
    return midpoint, defect
