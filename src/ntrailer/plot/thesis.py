"""The source's figures for n = 1 (spec §8, figure list), one function each.

Every function returns ``(figure, data)``: ``data`` (a record of :mod:`ntrailer.plot.figure_data`)
holds the numbers drawn (equilibria, levels, closure errors), so tests can check what the picture
shows. :func:`all_figures` writes them all.

Examples
--------
>>> fig, data = fig_3_2a()                 # the torus field of one trailer with a > 0
>>> len(data.equilibria)                   # its four equilibria, drawn and listed
4
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from . import common  # noqa: F401
from .common import write_figure
from ..analysis.equilibria import equilibria
from ..analysis.one_trailer import (Converging, circle_speed, critical_energy, energy_for_rotation_number, f_level,
                                    one_period, one_trailer_analysis)
from ..dynamics import torus_field
from ..errors import NTrailerError
from ..io import atomic_outputs, check_output
from ..simulation import simulate
from ..state import State
from ..vehicle import Vehicle, one_trailer
from .figure_data import (Annulus, CircleLevel, Closing, Cylinder, InvariantCircles, Level, LimitCircles, LimitPath,
                          LineLimit, Marked, Orbit, TorusPicture)

__all__ = ["fig_3_2a", "fig_3_2b", "fig_3_3", "fig_3_5", "fig_3_6", "fig_3_7a", "fig_3_7b", "fig_3_7c",
           "all_figures", "FIGURES"]

OMEGA0 = 1.0


def _a_pos() -> Vehicle:
    return one_trailer(a=0.5)


def _u_circle(v: Vehicle, E: float, w: float, alpha):
    return circle_speed(v, E, w, alpha)  # [3.37]


def fig_3_2a(vehicle: Vehicle | None = None, energy: float = 1.0):
    """Phase portrait on the torus (alpha_1, beta), n = 1, a > 0, with the four equilibria.

    Parameters
    ----------
    vehicle : Vehicle, optional
        One trailer (default: ``one_trailer(a=0.5)``).
    energy : float
        The energy level (default 1).

    Returns
    -------
    fig : matplotlib.figure.Figure
    data : ~ntrailer.plot.figure_data.TorusPicture
        The equilibria drawn.

    Examples
    --------
    >>> fig, data = fig_3_2a()
    >>> sorted({e.kind for e in data.equilibria})
    ['saddle', 'stable node', 'unstable node']
    """
    import matplotlib.pyplot as plt

    v = vehicle or _a_pos()
    a = np.linspace(-np.pi / 2, 3 * np.pi / 2, 60)
    A, B = np.meshgrid(a, a)
    bdot, adot = torus_field(B, A[..., None], energy, v.source_params)
    fig, ax = plt.subplots(figsize=(6.5, 6), layout="constrained")
    ax.streamplot(A, B, adot[..., 0], bdot, density=1.4, color=np.hypot(adot[..., 0], bdot), cmap="Greys",
                  linewidth=0.8, arrowsize=0.9)
    marks = {"stable node": ("o", "C2"), "unstable node": ("o", "C3"), "saddle": ("X", "C0")}
    drawn = []
    for e in equilibria(v, energy):
        al, be = e.alpha[0], e.beta
        m, c = marks[e.kind]
        ax.plot(al, be, m, color=c, ms=11, mec="k", zorder=5)
        ax.annotate(e.kind, (al, be), xytext=(8, 8), textcoords="offset points", fontsize=9,
                    bbox=dict(boxstyle="round", fc="w", alpha=0.8))
        drawn.append(Marked(al, be, e.kind, tuple(e.sigma)))
    ax.set_xlabel("α₁ (rad)")
    ax.set_ylabel("β (rad)")
    ax.set_title(f"Fig. 3.2a: torus (α₁, β), n = 1, a = {v.a:g}, E = {energy:g}")
    return fig, TorusPicture(tuple(drawn))


def fig_3_2b(vehicle: Vehicle | None = None, t_final: float = 40.0):
    """B0's path (n = 1, a > 0) tending to a straight line.

    Parameters
    ----------
    vehicle : Vehicle, optional
        One trailer (default: ``one_trailer(a=0.5)``).
    t_final : float
        Length of the run (default 40).

    Returns
    -------
    fig : matplotlib.figure.Figure
    data : ~ntrailer.plot.figure_data.LineLimit
        The final yaw rate and shape angle, and the heading's limit.

    Examples
    --------
    >>> fig, data = fig_3_2b()
    >>> abs(data.final_omega) < 1e-6
    True
    """
    import matplotlib.pyplot as plt

    v = vehicle or _a_pos()
    traj = simulate(v, State(1.0, 1.2, [0.8]), t_final, dt=t_final / 2000)
    fig, ax = plt.subplots(figsize=(7, 5), layout="constrained")
    ax.plot(traj.axle_x[:, 0], traj.axle_y[:, 0], "k", lw=1.5, label="B0 axle")
    ax.plot(traj.axle_x[:, 1], traj.axle_y[:, 1], "C1--", lw=1, label="B1 axle")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (length units)")
    ax.set_ylabel("y (length units)")
    ax.legend()
    ax.set_title("Fig. 3.2b: B0 tends to a straight line (a > 0)")
    return fig, LineLimit(float(traj.omega[-1]), float(traj.alpha[-1, 0]), float(traj.theta[-1]))


def fig_3_3(vehicle: Vehicle | None = None, energy: float = 1.2, omega0: float = OMEGA0):
    """f(alpha) = sin^2 alpha / R(alpha) and the level of [3.41] for E > E_c.

    Parameters
    ----------
    vehicle : Vehicle, optional
        One trailer (default: ``one_trailer()``, a = 0).
    energy : float
        Above ``E_c`` (default 1.2).
    omega0 : float
        B0's yaw rate (default 1).

    Returns
    -------
    fig : matplotlib.figure.Figure
    data : ~ntrailer.plot.figure_data.Level
        The level, the equilibria where ``f`` meets it, and ``f`` there.

    Examples
    --------
    >>> fig, data = fig_3_3()
    >>> [abs(f - data.level) < 1e-12 for f in data.f_at_eq]
    [True, True]
    """
    import matplotlib.pyplot as plt

    v = vehicle or one_trailer()
    f, level = f_level(v, energy, omega0)
    res = one_trailer_analysis(v, energy, omega0)
    a = np.linspace(0, np.pi, 400)
    fig, ax = plt.subplots(figsize=(7, 4.5), layout="constrained")
    ax.plot(a, f(a), "k", label="f(α) = sin²α / R(α)")
    ax.axhline(level, color="C3", label="ℓ²ω0² / (2E − J0ω0²)")
    for al, lab in zip(res.alpha_eq, ("α⁽¹⁾ (stable)", "α⁽²⁾ (unstable)")):
        ax.plot(al, level, "o", ms=8, label=f"{lab} = {al:.4f}")
    ax.axhline(v.ell**2 / (v.J + v.M * v.ell**2), color="0.6", ls=":", label="max f = ℓ²/(J + Mℓ²)")
    ax.set_xlabel("α (rad)")
    ax.set_ylabel("f (1/mass)")
    ax.legend(fontsize=8)
    ax.set_title(f"Fig. 3.3: f(α) and the level for E = {energy:g} > E_c = {res.E_c:g}")
    return fig, Level(level, res.alpha_eq, [float(f(x)) for x in res.alpha_eq])


def fig_3_5(vehicle: Vehicle | None = None, omega0: float = OMEGA0):
    """The invariant circles for E below, at and above E_c, drawn at radius u and angle alpha;
    equilibria lie on the line u sin(alpha) = ell omega0.

    Parameters
    ----------
    vehicle : Vehicle, optional
        One trailer (default: ``one_trailer()``, a = 0).
    omega0 : float
        B0's yaw rate (default 1).

    Returns
    -------
    fig : matplotlib.figure.Figure
    data : ~ntrailer.plot.figure_data.InvariantCircles
        The circles drawn, by regime.

    Examples
    --------
    >>> fig, data = fig_3_5()
    >>> data.below.alpha_eq is None, len(data.above.alpha_eq)
    (True, 2)
    """
    import matplotlib.pyplot as plt

    v = vehicle or one_trailer()
    Ec = critical_energy(v, omega0)
    a = np.linspace(0, 2 * np.pi, 800)
    fig, ax = plt.subplots(figsize=(6.5, 6), layout="constrained")
    levels = {"E < E_c": 0.8 * Ec, "E = E_c": Ec, "E > E_c": 1.3 * Ec}
    drawn = []
    for (lab, E), c in zip(levels.items(), ("C0", "k", "C3")):
        u = _u_circle(v, E, omega0, a)
        ax.plot(u * np.cos(a), u * np.sin(a), color=c, label=f"{lab} ({E:.3g})")
        r = one_trailer_analysis(v, E, omega0)
        eq = r.alpha_eq if isinstance(r, Converging) else None  # E >= E_c: equilibria on the circle
        for al in eq or []:
            ue = v.ell * omega0 / math.sin(al)
            ax.plot(ue * math.cos(al), ue * math.sin(al), "o", color=c, mec="k")
        drawn.append(CircleLevel(E, float(np.max(u * np.sin(a))), eq))
    ax.axhline(v.ell * omega0, color="0.5", ls="--", label="equilibria: u sin α = ℓω0")
    ax.set_aspect("equal")
    ax.set_xlabel("u cos α (length/time)")
    ax.set_ylabel("u sin α (length/time)")
    ax.legend(fontsize=8, loc="lower left")
    ax.set_title(f"Fig. 3.5: invariant circles, n = 1, a = 0, ω0 = {omega0:g}")
    return fig, InvariantCircles(*drawn)


def fig_3_6(vehicle: Vehicle | None = None, omega0: float = OMEGA0):
    """The cylinder omega = omega0: (alpha, u) with the curve of equilibria and one orbit per regime.

    Parameters
    ----------
    vehicle : Vehicle, optional
        One trailer (default: ``one_trailer()``, a = 0).
    omega0 : float
        B0's yaw rate (default 1).

    Returns
    -------
    fig : matplotlib.figure.Figure
    data : ~ntrailer.plot.figure_data.Cylinder
        The orbits drawn, by regime.

    Examples
    --------
    >>> fig, data = fig_3_6()
    >>> data.periodic.alpha_end > 2 * math.pi
    True
    """
    import matplotlib.pyplot as plt

    v = vehicle or one_trailer()
    Ec = critical_energy(v, omega0)
    a = np.linspace(0.02, np.pi - 0.02, 400)
    fig, ax = plt.subplots(figsize=(8, 5), layout="constrained")
    ax.plot(a, v.ell * omega0 / np.sin(a), "k--", label="equilibria u = ℓω0 / sin α")
    data = {}
    for lab, E, c in (("periodic", 0.8 * Ec, "C0"), ("homoclinic", Ec, "k"), ("asymptotic", 1.3 * Ec, "C3")):
        if lab == "homoclinic":
            al = np.linspace(0, 2 * np.pi, 600)
            ax.plot(al, _u_circle(v, E, omega0, al), color=c, lw=1, label="E = E_c (homoclinic)")
            continue
        s = State(float(_u_circle(v, E, omega0, np.array(0.0))), omega0, (0.0,))  # on the circle [3.37]
        traj = simulate(v, s, 60.0, dt=0.02)
        al = np.mod(traj.alpha[:, 0].values, 2 * np.pi)
        jumps = np.where(np.abs(np.diff(al)) > np.pi)[0] + 1
        for seg in np.split(np.arange(len(al)), jumps):
            ax.plot(al[seg], traj.u.values[seg], color=c, lw=1.5, label=f"{lab} (E = {E:.3g})" if seg[0] == 0 else None)
        data[lab] = Orbit(E, float(traj.alpha[-1, 0]))
    ax.set_ylim(0, 3 * v.ell * abs(omega0))
    ax.set_xlabel("α (rad, mod 2π)")
    ax.set_ylabel("u (length/time)")
    ax.legend(fontsize=8)
    ax.set_title(f"Fig. 3.6: the cylinder ω = ω0 = {omega0:g}, n = 1, a = 0")
    return fig, Cylinder(**data)


def _path_plot(title, paths, extra=None):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 6), layout="constrained")
    for x, y, kw in paths:
        ax.plot(x, y, **kw)
    if extra:
        extra(ax)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (length units)")
    ax.set_ylabel("y (length units)")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8)
    return fig


def fig_3_7a(vehicle: Vehicle | None = None, energy_fraction: float = 0.55, omega0: float = OMEGA0, periods: int = 40):
    """A quasi-periodic path of B0 (E < E_c) inside its annulus.

    Parameters
    ----------
    vehicle : Vehicle, optional
        One trailer (default: ``one_trailer()``, a = 0).
    energy_fraction : float
        ``E / E_c`` (default 0.55).
    omega0 : float
        B0's yaw rate (default 1).
    periods : int
        Periods drawn (default 40).

    Returns
    -------
    fig : matplotlib.figure.Figure
    data : ~ntrailer.plot.figure_data.Annulus
        The energy, the kind of motion, its annulus and the path's least and largest distance from its centre.

    Examples
    --------
    >>> fig, data = fig_3_7a()
    >>> data.motion
    'quasi-periodic'
    """
    v = vehicle or one_trailer()
    E = energy_fraction * critical_energy(v, omega0)
    r = one_trailer_analysis(v, E, omega0)
    _, st = one_period(v, E, omega0, r.period, periods=periods, samples=40 * periods)
    c = complex(*r.rotation_center)

    def rings(ax):
        t = np.linspace(0, 2 * np.pi, 300)
        for rad in r.annulus:
            ax.plot(c.real + rad * np.cos(t), c.imag + rad * np.sin(t), color="C3", ls=":", lw=1)

    fig = _path_plot(f"Fig. 3.7a: quasi-periodic (E = {E:.4g} < E_c, Δθ/2π = {r.rotation_number:.6f}), "
                     f"annulus [{r.annulus[0]:.3f}, {r.annulus[1]:.3f}]",
                     [(st[:, 3], st[:, 4], dict(color="k", lw=0.7, label=f"B0, {periods} periods"))], rings)
    dist = np.abs(st[:, 3] + 1j * st[:, 4] - c)
    return fig, Annulus(E, r.motion, r.annulus, float(dist.min()), float(dist.max()))


def fig_3_7b(vehicle: Vehicle | None = None, p: int = 7, q: int = 3, omega0: float = OMEGA0):
    """A closed periodic path: E chosen by root finding so that delta_theta / 2 pi = p/q; closes after q periods.

    Parameters
    ----------
    vehicle : Vehicle, optional
        One trailer (default: ``one_trailer()``, a = 0).
    p, q : int
        The rotation number ``p/q`` (default 7/3).
    omega0 : float
        B0's yaw rate (default 1).

    Returns
    -------
    fig : matplotlib.figure.Figure
    data : ~ntrailer.plot.figure_data.Closing
        The energy found, the rotation number, and how well the path closes after ``q`` periods.

    Examples
    --------
    >>> fig, data = fig_3_7b()
    >>> data.periods, data.closure < 1e-8
    (3, True)
    """
    v = vehicle or one_trailer()
    E = energy_for_rotation_number(v, omega0, p / q)
    r = one_trailer_analysis(v, E, omega0)
    _, st = one_period(v, E, omega0, r.period, periods=q, samples=600 * q)
    closure = float(np.hypot(st[-1, 3] - st[0, 3], st[-1, 4] - st[0, 4]))
    fig = _path_plot(f"Fig. 3.7b: periodic, Δθ/2π = {p}/{q} (E = {E:.10g}); closes after {q} periods "
                     f"(gap {closure:.1e})", [(st[:, 3], st[:, 4], dict(color="k", lw=1, label="B0"))])
    return fig, Closing(E, r.rotation_number, q, closure, float(abs(math.remainder(st[-1, 5] - st[0, 5], 2 * math.pi))),
                        float(abs(math.remainder(st[-1, 2] - st[0, 2], 2 * math.pi))))


def fig_3_7c(vehicle: Vehicle | None = None, omega0: float = OMEGA0, t_final: float = 60.0):
    """Paths tending to the limit circles (E > E_c), for two energies.

    Parameters
    ----------
    vehicle : Vehicle, optional
        One trailer (default: ``one_trailer()``, a = 0).
    omega0 : float
        B0's yaw rate (default 1).
    t_final : float
        Length of each run (default 60).

    Returns
    -------
    fig : matplotlib.figure.Figure
    data : ~ntrailer.plot.figure_data.LimitCircles
        The paths drawn, with their limit circles.

    Examples
    --------
    >>> fig, data = fig_3_7c()
    >>> len(data.paths)
    2
    """
    v = vehicle or one_trailer()
    Ec = critical_energy(v, omega0)
    paths, data = [], []
    circles_ = []
    for E, c in ((1.3 * Ec, "C0"), (2.5 * Ec, "C3")):
        r = one_trailer_analysis(v, E, omega0)
        u0 = float(_u_circle(v, E, omega0, np.array(0.0)))
        traj = simulate(v, State(u0, omega0, [0.0]), t_final, dt=t_final / 3000)
        paths.append((traj.x.values, traj.y.values, dict(color=c, lw=1, label=f"E = {E:.3g}: r = {r.limit_radius:.3f}")))
        # centre of the limit circle: limit_radius to the left of B0 at the end
        th = float(traj.theta[-1])
        cx, cy = float(traj.x[-1]) - r.limit_radius * math.sin(th), float(traj.y[-1]) + r.limit_radius * math.cos(th)
        circles_.append((cx, cy, r.limit_radius, c))
        tail = traj.isel(time=slice(-300, None))
        data.append(LimitPath(E, r.limit_radius, r.alpha_eq[0], float(traj.alpha[-1, 0]),
                              float(np.ptp(np.hypot(tail.x.values - cx, tail.y.values - cy)))))

    def rings(ax):
        t = np.linspace(0, 2 * np.pi, 300)
        for cx, cy, rad, c in circles_:
            ax.plot(cx + rad * np.cos(t), cy + rad * np.sin(t), color=c, ls=":", lw=1.5)

    fig = _path_plot("Fig. 3.7c: B0 tends to circles of radius ℓ / sin α⁽¹⁾ (E > E_c)", paths, rings)
    return fig, LimitCircles(tuple(data))


FIGURES = {"fig_3_2a": fig_3_2a, "fig_3_2b": fig_3_2b, "fig_3_3": fig_3_3, "fig_3_5": fig_3_5,
           "fig_3_6": fig_3_6, "fig_3_7a": fig_3_7a, "fig_3_7b": fig_3_7b, "fig_3_7c": fig_3_7c}


def all_figures(out_dir: str | Path, *, pdf: bool = False, overwrite: bool = False, progress=None) -> dict:
    """Write every figure as PNG (and PDF) into ``out_dir``; return ``{name: data}``.

    All or nothing: every target is checked before any figure is drawn, and the files are renamed
    into place only when all of them are written.

    Parameters
    ----------
    out_dir : str or os.PathLike
        The folder (made when missing).
    pdf : bool
        Also write PDFs.
    overwrite : bool
        Replace existing files (default: refuse, before drawing anything).
    progress : callable, optional
        Called with ``(done, total)``.

    Returns
    -------
    dict
        Every figure's data, by name.

    Raises
    ------
    NTrailerError
        ``out_dir`` is a file, or a target exists without ``overwrite``.

    Examples
    --------
    >>> import tempfile
    >>> all_figures(tempfile.NamedTemporaryFile(suffix=".png", delete=False).name)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ntrailer.errors.NTrailerError: `out` '...' is a file; the figures need a folder
    """
    out = Path(out_dir)
    check_output(out, overwrite=True, field="out", folder=True)  # a name the file system takes, a writable parent
    if out.exists() and not out.is_dir():
        raise NTrailerError(f"`out` {str(out)!r} is a file; the figures need a folder", field="out", value=str(out))
    created = not out.exists()
    if created and not out.parent.is_dir():
        raise NTrailerError(f"output folder {str(out.parent)!r} does not exist", field="out", value=str(out))
    targets = [out / f"{name}.{ext}" for name in FIGURES for ext in (("png", "pdf") if pdf else ("png",))]
    if not created:
        for t in targets:
            check_output(t, overwrite=overwrite)
    out.mkdir(parents=True, exist_ok=True)
    result = {}
    try:
        with atomic_outputs(targets, overwrite=overwrite) as temps:
            tmp = iter(temps)
            for i, (name, fn) in enumerate(FIGURES.items()):
                fig, data = fn()
                if pdf:
                    png, pdf_tmp = next(tmp), next(tmp)
                    write_figure(fig, pdf_tmp, ".pdf", close=False)
                else:
                    png = next(tmp)
                write_figure(fig, png, ".png")
                result[name] = data
                if progress is not None:
                    progress(i + 1)
    except BaseException:
        if created:
            try:
                out.rmdir()  # only if still empty
            except OSError:
                pass
        raise
    return result
