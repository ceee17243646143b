"""Commands for the theory's answers: equilibria, circles, one-trailer, nonholonomy, figures, verify, derive."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Optional

import typer

from ..errors import NTrailerError
from .common import (Form, Json, ProgressBar, VehicleConfig, VehicleOptions, fmt_values, vehicle_from,
                     app, parse_floats, renamed, run_guarded, show_progress, value_of)

#: the vehicle flags of each command, with its built-in vehicle's values in --help
DEMO, CIRCLES, ONE = VehicleOptions("demo"), VehicleOptions("circles"), VehicleOptions("one-trailer")

@app.command()
def equilibria(
    energy: Annotated[float, typer.Option("--energy", help="Energy level E > 0.")],
    config: VehicleConfig = None,
    n: DEMO.n = None, M: DEMO.M = None, J0: DEMO.J0 = None, a: DEMO.a = None, m: DEMO.m = None, J: DEMO.J = None,
    ell: DEMO.ell = None,
    physical_only: Annotated[bool, typer.Option("--physical-only", help="Only sigma_1 = ... = sigma_n = +1 (no folded bodies).")] = False,
    stream: Annotated[bool, typer.Option("--stream", help="Write equilibria as they are computed (any n).")] = False,
    json_: Json = False,
) -> None:
    """The 2^(n+1) equilibria on an energy level [3.28], their eigenvalues and kind (spec §6).

    Built-in vehicle: simulate's, n = 3, M = 2, J0 = 0.6, a = 0.4, m = 1, J = 0.2, ell = 1 (--config and the vehicle
    flags change it).

    Eigenvalues come from the closed form and from a complex-step Jacobian of the torus field
    [3.26]-[3.27], which must agree. a > 0: one stable node (forward, unfolded), one unstable node
    (reversing), the rest saddles. a < 0: both physical equilibria are saddles; the nodes are
    folded (sigma_1 = -1). a = 0: omega is conserved, lambda_0 = 0: all are non-hyperbolic, lying
    on families of circles (see `ntrailer circles`). All 2^(n+1) are listed up to n = 12; beyond,
    use --physical-only or --stream. A general convoy (per-body [vehicle] in --config, spec §11)
    has the same straight-line equilibria; its eigenvalues come from the general field's Jacobian,
    in closed form when the hitches are on the axles and the trailers' centres of mass on theirs.
    """
    from ..analysis.equilibria import MAX_LISTED_N, closed_form_applies, iter_equilibria

    def body():
        v = vehicle_from(config, n, M, J0, a, m, J, ell)
        if v.n > MAX_LISTED_N and not (physical_only or stream):
            raise NTrailerError(
                f"`n` = {v.n} has 2^{v.n + 1} = {2 ** (v.n + 1):,} equilibria; listing all is allowed up to "
                f"n = {MAX_LISTED_N}: pass --physical-only, or --stream to write them one by one")
        import itertools

        items = iter_equilibria(v, energy, physical_only=physical_only)
        first = next(items, None)  # bad input fails here, before anything is printed
        items = itertools.chain([] if first is None else [first], items)
        closed = closed_form_applies(v)
        note = ("a = 0: omega is conserved and lambda_0 = 0; these equilibria are not isolated nodes but "
                "the omega = 0 members of families of relative equilibria") if v.a == 0 and closed else None
        if json_:
            head = {"energy": float(energy), "a": v.a, "n": v.n, "note": note}
            typer.echo(json.dumps(head)[:-1] + ', "equilibria": [', nl=False)
            for i, e in enumerate(items):
                typer.echo(("" if i == 0 else ", ") + json.dumps(e.to_dict()), nl=False)
            typer.echo("]}")
            return
        typer.echo(f"n = {v.n}, a = {v.a:g}, energy {energy:g}" + (f"\n{note}" if note else ""))
        width = min(v.n + 1, 24) + 2
        label = "closed form" if closed else "numerical: Jacobian of the general field"
        typer.echo(f"{'sigma':<{width}} {'u':>10}  kind            eigenvalues ({label})")
        for e in items:
            sig = "".join("+" if s > 0 else "-" for s in e.sigma)
            sig = sig if len(sig) <= 24 else f"{sig[:10]}...{sig[-10:]}"
            values = fmt_values(e.eigenvalues) if closed else "[" + ", ".join(
                f"{complex(z).real:+.4g}{complex(z).imag:+.4g}j" if isinstance(z, complex) else f"{z:+.4g}"
                for z in e.eigenvalues_numerical) + "]"
            typer.echo(f"{sig:<{width}} {e.u:>+10.5g}  {e.kind:<15} {values}")

    run_guarded(body)


@app.command()
def circles(
    u: Annotated[Optional[float], typer.Option("--u", help="Speed of B0 (either sign). Required.")] = None,
    omega: Annotated[Optional[float], typer.Option("--omega", help="Yaw rate of B0 (!= 0). Required.")] = None,
    config: VehicleConfig = None,
    n: CIRCLES.n = None, M: CIRCLES.M = None, J0: CIRCLES.J0 = None, a: CIRCLES.a = None, m: CIRCLES.m = None,
    J: CIRCLES.J = None, ell: CIRCLES.ell = None,
    physical_only: Annotated[bool, typer.Option("--physical-only", help="Only the branch with every cos(alpha_k) > 0.")] = False,
    plot: Annotated[Optional[Path], typer.Option("--plot", help="Also draw the families of circles for n = 1, 2, 3 over u (.png, .pdf or .svg). Default: not drawn.")] = None,
    overwrite: Annotated[bool, typer.Option("--overwrite", help="Replace an existing figure.")] = False,
    json_: Json = False,
    u0: Annotated[Optional[float], typer.Option("--u0", hidden=True)] = None,
    omega0: Annotated[Optional[float], typer.Option("--omega0", hidden=True)] = None,
    figure: Annotated[Optional[Path], typer.Option("--figure", hidden=True)] = None,
) -> None:
    """Circular motions of the a = 0 convoy [3.31]-[3.33] and their stability (spec §7).

    Built-in vehicle: n = 3, M = 2, J0 = 0.6, a = 0, m = 1, J = 0.2, ell = 1 (--config and the vehicle flags change it).

    Stability is that of the shape angles on the level set (E, omega_0):
    exactly one branch is asymptotically stable, the one in which every trailer's axle moves
    forward along its own axis (u0 * prod_{k<=i} cos(alpha_k) > 0 for every i); all others are
    unstable; at the least speed sqrt(n) ell |omega_0| branches merge and are non-hyperbolic.
    """
    from ..analysis.circles import circles as find

    def body():
        from ..vehicle import built_in

        speed = renamed(u, u0, "--u", "--u0", required=True)
        rate = renamed(omega, omega0, "--omega", "--omega0", required=True)
        picture = renamed(plot, figure, "--plot", "--figure")
        v = vehicle_from(config, n, M, J0, a, m, J, ell, defaults=built_in("circles").to_dict())
        cs = find(v, speed, rate, physical_only=physical_only)
        if picture is not None:
            from ..plot import save_figure
            from ..plot.circles import plot_circle_families
            from ..io import check_output

            check_output(picture, overwrite=overwrite, suffixes=(".png", ".pdf", ".svg"))
            save_figure(plot_circle_families(v, rate), picture, overwrite=overwrite)
        if json_:
            typer.echo(json.dumps(cs.to_dict()))
            return
        if not cs.exists:
            typer.echo(f"no circles: n ell^2 omega^2 > u^2 [3.31]; the least speed for omega = {rate:g} "
                       f"is {cs.min_speed:.6g}")
        else:
            typer.echo(f"n = {v.n}: B0 on a circle of radius {abs(speed / rate):.6g}; axle radii "
                       f"{fmt_values(cs.circles[0].axle_radii)}; least speed {cs.min_speed:.6g}")
            for c in cs.circles:
                sig = " ".join({1: "+", -1: "-", 0: "0"}[s] for s in c.cos_sign)
                typer.echo(f"cos signs {sig:<{2 * v.n}}  alpha {fmt_values(c.alpha)}  {c.stability}  "
                           f"eigenvalues {fmt_values(c.eigenvalues)}")
        if picture is not None:
            typer.echo(f"figure: {picture}")  # as every command that draws one says

    run_guarded(body)


@app.command("one-trailer")
def one_trailer_cmd(
    energy: Annotated[float, typer.Option("--energy", help="Energy E >= J0 omega^2 / 2.")],
    omega: Annotated[Optional[float], typer.Option("--omega", help="Yaw rate of B0 (either sign, != 0). Required.")] = None,
    config: VehicleConfig = None,
    M: ONE.M = None, J0: ONE.J0 = None, m: ONE.m = None, J: ONE.J = None, ell: ONE.ell = None,
    json_: Json = False,
    omega0: Annotated[Optional[float], typer.Option("--omega0", hidden=True)] = None,
) -> None:
    """The one-trailer convoy with a = 0 (spec §8): regime, period, rotation, planar motion.

    Built-in vehicle: n = 1, a = 0 (the only ones this analysis takes: no --n, --a), M = 1, J0 = 0.5, m = 1,
    J = 0.2, ell = 1 (--config and the vehicle flags change it).

    Regimes: periodic (J0 w^2/2 <= E < E_c),
    homoclinic (|E - E_c| <= 1e-12 E_c), asymptotic (E > E_c), with E_c = (J0 + J + M ell^2) w^2 / 2.
    """
    import warnings

    from ..analysis.one_trailer import PhysicalAssumptionWarning, one_trailer_analysis
    from ..vehicle import built_in

    def body():
        rate = renamed(omega, omega0, "--omega", "--omega0", required=True)
        v = vehicle_from(config, None, M, J0, None, m, J, ell, defaults=built_in("one-trailer").to_dict())
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PhysicalAssumptionWarning)
            r = one_trailer_analysis(v, energy, rate)
        if r.warning:
            typer.echo(f"warning: {r.warning}", err=True)
        d = r.to_dict()
        if json_:
            keys = ["E_c", "regime", "period", "rotation_number", "delta_theta", "delta_xy", "motion", "annulus",
                    "alpha_eq", "u_eq", "limit_radius"]
            typer.echo(json.dumps({k: d[k] for k in keys} | {k: d[k] for k in d if k not in keys}))
            return
        typer.echo(f"E = {r.E:g}, omega0 = {r.omega0:g}, E_c = {r.E_c:.10g}: {r.regime}")
        for k in ("period", "period_event", "rotation_number", "delta_theta", "delta_xy", "motion",
                  "periods_to_close", "rotation_center", "annulus", "alpha_eq", "u_eq", "stability", "limit_radius"):
            if d[k] is not None:
                typer.echo(f"  {k:<16} {d[k]}")

    run_guarded(body)


@app.command()
def figures(
    plot: Annotated[Optional[Path], typer.Option("--plot", help="Folder for the figures (created if missing). Default: figures.")] = None,
    pdf: Annotated[bool, typer.Option("--pdf", help="Also write PDF.")] = False,
    overwrite: Annotated[bool, typer.Option("--overwrite", help="Replace existing files.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", help="No progress bar.")] = False,
    out: Annotated[Optional[Path], typer.Option("--out", hidden=True)] = None,
) -> None:
    """Write the source's figures for n = 1 (figures 3.2a-b, 3.3, 3.5, 3.6, 3.7a-c) as PNG (and PDF)."""
    from ..plot.thesis import FIGURES, all_figures

    def body():
        folder = renamed(plot, out, "--plot", "--out", default=Path("figures"))
        bar = ProgressBar(len(FIGURES), enabled=show_progress(quiet), label="figures", delay=0.0)
        try:
            all_figures(folder, pdf=pdf, overwrite=overwrite, progress=bar)
        finally:
            bar.close()
        for name in FIGURES:
            typer.echo(f"figure: {folder / f'{name}.png'}")

    run_guarded(body)


@app.command("nonholonomy")
def nonholonomy_cmd(
    n: Annotated[int, typer.Option("--n", min=0, help="Number of trailers.")],
    alpha: Annotated[Optional[str], typer.Option("--alpha", help="Shape angles, e.g. pi/2,0.3 (pi-expressions accepted). Default: every angle 0 (the convoy in "
        "a line, a regular configuration).")] = None,
    tol: Annotated[float, typer.Option("--tol", help="|cos alpha_k| below this counts as perpendicular.")] = 1e-9,
    plot: Annotated[Optional[Path], typer.Option(
        "--plot", help="Also draw the degree over the (alpha_1, alpha_2) torus for this n (>= 2), the other angles "
        "as given by --alpha, the configuration marked (.png, .pdf or .svg). Default: not drawn.")] = None,
    overwrite: Annotated[bool, typer.Option("--overwrite", help="Replace an existing figure.")] = False,
    json_: Json = False,
    figure: Annotated[Optional[Path], typer.Option("--figure", hidden=True)] = None,
) -> None:
    """Growth vector and degree of nonholonomy of the n-trailer at shape alpha (spec §9).

    Singular set: a configuration is singular exactly where some body B_(k-1) is perpendicular to
    B_k for k = 1..n-1 (cos alpha_k = 0); the last joint alpha_n, and x, y, theta, never matter.
    In front of a perpendicular joint, tan(alpha_k) = sin(alpha_(k+1)) is a tangency that raises the
    degree further. Degree n + 2 when no consecutive bodies are perpendicular; F_(n+3) when each
    body is perpendicular to the previous one.
    """
    from ..analysis.nonholonomy import nonholonomy as compute

    def body():
        from ..vehicle import MAX_N

        picture = renamed(plot, figure, "--plot", "--figure")
        angles = parse_floats("alpha", alpha) if alpha and alpha.strip() else [0.0] * min(n, MAX_N + 1)  # n checked below
        r = compute(n, angles, tol=tol)
        if picture is not None:
            from ..io import check_output
            from ..plot import save_figure
            from ..plot.nonholonomy import plot_degree_map

            check_output(picture, overwrite=overwrite, suffixes=(".png", ".pdf", ".svg"), field="plot")
            save_figure(plot_degree_map(n, angles)[0], picture, overwrite=overwrite)
        if json_:
            typer.echo(json.dumps(r.to_dict()))
        else:
            typer.echo(f"n = {n}, joints {r.code or '-'}: growth vector {list(r.growth_vector)}, degree {r.degree}, "
                       f"{'singular' if r.singular else 'regular'}")
            if picture is not None:
                typer.echo(f"figure: {picture}")  # as every command that draws one says

    run_guarded(body)


@app.command()
def verify(
    n_max: Annotated[int, typer.Option("--n-max", min=0, help="Check n = 0..n_max.")] = 6,
    seed: Annotated[int, typer.Option("--seed", min=0, help="Seed of the random vehicles and states.")] = 0,
    t_final: Annotated[float, typer.Option("--t-final", help="Length of each run.")] = 10.0,
    threshold: Annotated[float, typer.Option("--threshold", help="Largest discrepancy allowed.")] = 1e-8,
    json_: Json = False,
    quiet: Annotated[bool, typer.Option("--quiet", help="No progress bar.")] = False,
) -> None:
    """Reduced model [3.1] against first-principles Lagrange–d'Alembert dynamics in maximal coordinates.

    For every n = 0..n_max, three random vehicles of the source's form (a > 0, a = 0, a < 0) and one
    random general convoy (spec §11: every body its own parameters, hitches of both signs) with every
    kind of applied force, each from a random state; prints the largest discrepancy of u, omega,
    alpha, x, y, theta, and exits 1 when any exceeds the threshold.
    """
    from ..verify import CASES, verify_suite

    def body():
        bar = ProgressBar(float((n_max + 1) * len(CASES)), enabled=show_progress(quiet), label="checks")
        try:
            report = verify_suite(n_max, seed=seed, t_final=t_final, threshold=threshold,
                                  progress=lambda done, total: bar(float(done)))
        finally:
            bar.close()
        rows, ok = report.rows, report.ok
        if json_:
            typer.echo(json.dumps(report.to_dict()))
        else:
            from rich.console import Console
            from rich.table import Table

            table = Table(title=f"reduced vs first-principles, t = {t_final:g}, seed {seed}")
            for col in ("n", "case", "u", "omega", "alpha", "x, y, theta", "max"):
                table.add_column(col, justify="right")
            for r in rows:
                pose = max(r["x"], r["y"], r["theta"])
                table.add_row(str(r["n"]), r["case"], *[f"{r[k]:.1e}" for k in ("u", "omega", "alpha")],
                              f"{pose:.1e}", f"{r['max']:.1e}", style=None if r["ok"] else "bold red")
            Console().print(table)
            typer.echo("all within" if ok else "FAILED: above", nl=False)
            typer.echo(f" {threshold:g}")
        if not ok:
            raise typer.Exit(1)

    run_guarded(body)


@app.command()
def derive(
    n: Annotated[int, typer.Option("--n", min=0, help="Number of trailers.")] = 1,
    latex: Annotated[bool, typer.Option("--latex", help="Print LaTeX instead of plain text.")] = False,
    form: Annotated[Form, typer.Option("--form", help="reduced (the c_k, s_k normal form), cse (common "
                                       "subexpressions, fast for any n), or auto (reduced for n <= 2, else cse).")] = "auto",
    general: Annotated[bool, typer.Option(
        "--general", help="The general convoy of spec §11 (every body its own mass, inertia, centre of mass, "
        "drawbar, hitch offset), n <= 2, in the cse form.")] = False,
) -> None:
    """Derive the reduced equations [3.1] with Hamel's method (SymPy) from the hitch geometry.

    The Lagrangian is built body by body, the knife edges give the constraints, the frame is
    Z1, Z2 of [3.4]; brackets are projected orthogonally for the kinetic-energy metric [1.30].
    Shown at x = y = theta = 0 with c_k = cos(alpha_k), s_k = sin(alpha_k). The derivation's
    cost grows quickly with n (on a 2-core machine: n = 2 reduced about 25 s, n = 5 about 13 s,
    n = 7 about 45 s); n is limited to 8.
    """
    form = value_of(form)

    def body():
        from ..symbolic.display import MAX_DERIVE_N, MAX_GENERAL_N, check_form, derived_equations, derive_seconds

        check_form(form)
        if n > MAX_DERIVE_N:
            raise NTrailerError(f"`n` = {n}: deriving the equations symbolically is limited to n <= {MAX_DERIVE_N} "
                                f"(n = {MAX_DERIVE_N} takes about {derive_seconds(MAX_DERIVE_N, form):.0f} s and the "
                                "cost more than doubles with each trailer); the O(n) field of any n is "
                                "ntrailer.dynamics.field_expressions", field="n", value=n)
        if general and n > MAX_GENERAL_N:
            raise NTrailerError(f"`n` = {n}: the general convoy is derived symbolically for n <= {MAX_GENERAL_N} "
                                "(n = 2 takes about 50 s); the O(n) field of any convoy is "
                                "ntrailer.mechanics.field_expressions", field="n", value=n)
        import sympy as sp

        seconds = {0: 1.0, 1: 4.0, 2: 60.0}[n] if general else derive_seconds(n, form)
        if seconds > 5:
            typer.echo(f"deriving the equations for n = {n} (about {seconds:.0f} s on a 2-core machine)...",
                       err=True)
        rows, subs = derived_equations(n, "cse" if general else form, general=general)
        show = sp.latex if latex else sp.sstr
        what = "the general convoy (spec §11), " if general else ""
        typer.echo(f"# {what}n = {n}: Hamel's equations in the quasi-velocities (u, omega)")
        for sym, e in subs:
            typer.echo(f"{show(sym)} = {show(e)}")
        for name, e in rows:
            typer.echo(f"{name} = {show(e)}")

    run_guarded(body)


