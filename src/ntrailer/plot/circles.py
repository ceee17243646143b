"""How the circles of the a = 0 convoy change with speed: shape angles and stability."""

from __future__ import annotations

import numpy as np

from . import common  # noqa: F401
from ..analysis.circles import STABLE, UNSTABLE, circles
from ..vehicle import Vehicle

__all__ = ["plot_circle_families"]


def plot_circle_families(vehicle: Vehicle, omega0: float = 1.0, ns=(1, 2, 3), *, speed_factor: float = 4.0,
                         samples: int = 160):
    """How the circles of the a = 0 convoy (spec §7) change with speed, for each n in ``ns``.

    Above: every branch's shape angles against ``u0 / u_min`` (``u_min = sqrt(n) ell |omega0|``, from [3.31]),
    solid where the circle is asymptotically stable within its energy level, dotted where unstable;
    below, the largest real part of the transverse eigenvalues.

    Parameters
    ----------
    vehicle : Vehicle
        The convoy of the source's form; its ``n`` and ``a`` are replaced by each n and 0.
    omega0 : float, optional
        The circles' yaw rate.
    ns : sequence of int, optional
        The numbers of trailers, one column each.
    speed_factor : float, optional
        The largest speed, as a multiple of u_min.
    samples : int, optional
        Speeds per column.

    Returns
    -------
    matplotlib.figure.Figure
        The figure, two rows by ``len(ns)`` columns.

    Examples
    --------
    >>> from ntrailer import convoy
    >>> fig = plot_circle_families(convoy(1), ns=(1, 2), samples=5)
    >>> len(fig.axes)
    4
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(ns), figsize=(4.6 * len(ns), 7), sharex=True, layout="constrained",
                             gridspec_kw={"height_ratios": [2, 1]})
    axes = np.atleast_2d(axes).reshape(2, len(ns))
    for col, n in enumerate(ns):
        v = vehicle.replace(n=n, a=0.0)
        umin = np.sqrt(n) * v.ell * abs(omega0)
        factors = np.linspace(1.0, speed_factor, samples)
        fam = [circles(v, f * umin, omega0) for f in factors]
        ax, ax2 = axes[0, col], axes[1, col]
        nb = len(fam[-1].circles)
        for b in range(nb):
            sign = fam[-1].circles[b].cos_sign
            pts = [(f, c) for f, cs in zip(factors, fam) for c in cs.circles if c.cos_sign == sign]
            if not pts:
                continue
            f = np.array([p[0] for p in pts])
            A = np.array([p[1].alpha for p in pts])
            st = np.array([p[1].stability == STABLE for p in pts])
            lam = np.array([max(e.real for e in p[1].eigenvalues) for p in pts])
            color = f"C{b % 10}"
            label = "cos signs " + "".join("+" if s > 0 else "-" for s in sign)
            for k in range(n):
                y = A[:, k]
                ax.plot(f, np.where(st, y, np.nan), "-", color=color, lw=2, label=label if k == 0 else None)
                ax.plot(f, np.where(~st, y, np.nan), ":", color=color, lw=1)
            ax2.plot(f, lam, "-" if st.any() else ":", color=color, lw=1.5 if st.any() else 1)
        ax.set_title(f"n = {n}, ω0 = {omega0:g}: shape angles of the circles")
        ax.set_ylabel("α_k (rad)")
        ax.legend(fontsize=7, ncol=2)
        ax2.axhline(0, color="k", lw=0.6)
        ax2.set_ylabel("max Re λ (1/time)")
        ax2.set_xlabel("u0 / u_min   (u_min = √n ℓ |ω0|)")
    fig.suptitle(f"Circles of the a = 0 convoy: solid = {STABLE}, dotted = {UNSTABLE}", fontsize=10)
    return fig
