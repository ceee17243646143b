"""Commands that run the convoy: simulate, animate, explore, sweep, plot-sweep."""

from __future__ import annotations

import json
import os
import signal
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from ..errors import NTrailerError
from ..interrupts import Terminated, report
from .common import (Config, EngineName, Json, VehicleOptions, Preset, ProgressBar, app,
                     parse_floats, renamed, run_guarded, show_progress, value_of, vehicle_overrides)

#: simulate's vehicle flags, with the built-in vehicle's values in --help
DEMO = VehicleOptions("demo")

@app.command()
def simulate(
    config: Config = None,
    n: DEMO.n = None, M: DEMO.M = None, J0: DEMO.J0 = None, a: DEMO.a = None, m: DEMO.m = None, J: DEMO.J = None,
    ell: DEMO.ell = None,
    u: Annotated[Optional[float], typer.Option("--u", help="Initial speed of B0's axle midpoint. Default: 1.")] = None,
    omega: Annotated[Optional[float], typer.Option("--omega", help="Initial yaw rate of B0. Default: 0.6.")] = None,
    alpha: Annotated[Optional[str], typer.Option(
        "--alpha", help="Initial shape angles [2.9], comma-separated, pi-expressions allowed (0.1,0.2 or pi/2,0). "
        "Default: 0.3, -0.2, 0.3, ... (n values).")] = None,
    energy: Annotated[Optional[float], typer.Option(
        "--energy", help="Energy level E > 0, instead of u and omega [3.25]; with --beta, or with --omega for the "
        "forward state of that yaw rate. Default: none.")] = None,
    beta: Annotated[Optional[float], typer.Option(
        "--beta", help="Torus angle beta [3.25], with --energy. Default: 0.")] = None,
    x: Annotated[Optional[float], typer.Option("--x", help="Initial x of B0's axle midpoint. Default: 0.")] = None,
    y: Annotated[Optional[float], typer.Option("--y", help="Initial y of B0's axle midpoint. Default: 0.")] = None,
    theta: Annotated[Optional[float], typer.Option("--theta", help="Initial heading of B0. Default: 0.")] = None,
    t_final: Annotated[Optional[float], typer.Option("--t-final", help="Length of the run (> 0). Default: 40.")] = None,
    dt: Annotated[Optional[float], typer.Option(
        "--dt", help="Time between saved samples; the integrator's own steps are adaptive. Default: t_final / 1000.")] = None,
    engine: Annotated[Optional[EngineName], typer.Option(
        "--engine", help="auto: the engine the run needs (heyoka up to n = 100, jax above; scipy for a Python input). "
        "Default: auto.")] = None,
    tol: Annotated[Optional[float], typer.Option(
        "--tol", help="Integration tolerance. Default: machine epsilon for heyoka, 1e-12 for jax and scipy.")] = None,
    out: Annotated[Optional[Path], typer.Option(
        "--out", help="Write the trajectory to this NetCDF file (.nc). Default: not written.")] = None,
    plot: Annotated[Optional[Path], typer.Option(
        "--plot", help="Write a figure of the run (.png, .pdf or .svg). Default: not drawn.")] = None,
    overwrite: Annotated[bool, typer.Option("--overwrite", help="Replace existing output files.")] = False,
    json_: Json = False,
    quiet: Annotated[bool, typer.Option("--quiet", help="No progress bar.")] = False,
    lateral_forces: Annotated[bool, typer.Option("--lateral-forces", help="Also store lateral_force(time, body), the side force on each axle (positive to the left).")] = False,
    mass: Annotated[Optional[str], typer.Option(
        "--mass", help="Per body (spec §11), instead of --M/--m: masses of B0..Bn, comma-separated (1.5,1,0.8). "
        "Default: the source's form.")] = None,
    inertia: Annotated[Optional[str], typer.Option(
        "--inertia", help="Per body: moments of inertia of B0..Bn about their own centres of mass. Default: none.")] = None,
    com: Annotated[Optional[str], typer.Option(
        "--com", help="Per body: centres of mass ahead of each axle, B0..Bn. Default: 0 for every body.")] = None,
    drawbar: Annotated[Optional[str], typer.Option(
        "--drawbar", help="Per trailer: drawbar lengths l_1..l_n from each axle forward to its hitch. Default: none.")] = None,
    hitch_offset: Annotated[Optional[str], typer.Option(
        "--hitch-offset", help="Per trailer: hitch b_1..b_n behind the axle of the body in front (0: on the axle). "
        "Default: 0 for every hitch.")] = None,
    force: Annotated[Optional[float], typer.Option(
        "--force", help="Traction (> 0) or braking (< 0) force along B0's axis, constant. Default: 0.")] = None,
    torque: Annotated[Optional[float], typer.Option("--torque", help="Yaw torque on B0, constant. Default: 0.")] = None,
    axle_drag: Annotated[Optional[str], typer.Option(
        "--axle-drag", help="Viscous drag c_0..c_n on each axle (force -c_i u_i), comma-separated, or one value for "
        "all. Default: 0.")] = None,
    axle_force: Annotated[Optional[str], typer.Option(
        "--axle-force", help="Constant force f_0..f_n along each axle (brakes < 0, driven axles > 0), or one value for "
        "all. Default: 0.")] = None,
    schedule: Annotated[Optional[Path], typer.Option(
        "--schedule", help="CSV with columns t,force,torque: piecewise-linear force and torque, held after the last "
        "row (a steered tractor: t,force,steer or t,force,steer_rate). Default: none.")] = None,
    preset: Annotated[Optional[Preset], typer.Option(
        "--preset", help="A real vehicle in SI units (ntrailer.presets). Other vehicle flags change it. "
        "Default: none.")] = None,
    wheelbase: Annotated[Optional[float], typer.Option(
        "--wheelbase", help="A steered front axle this far ahead of B0's rear axle (spec §13): B0 is a car-like "
        "tractor, turned by --steer or --steer-rate instead of --torque. Default: none (torque-steered).")] = None,
    steer_max: Annotated[Optional[float], typer.Option(
        "--steer-max", help="With --wheelbase: the steering lock, below pi/2. Default: 0.73.")] = None,
    steer_rate_max: Annotated[Optional[float], typer.Option(
        "--steer-rate-max", help="With --wheelbase: the steering rate limit. Default: 0.8.")] = None,
    steer: Annotated[Optional[float], typer.Option(
        "--steer", help="A steered tractor's steering angle, held. Default: the initial angle.")] = None,
    steer_rate: Annotated[Optional[float], typer.Option(
        "--steer-rate", help="A steered tractor's steering rate, from --initial-steer. "
        "Default: 0.")] = None,
    s_front: Annotated[Optional[float], typer.Option(
        "--s", help="A steered tractor's initial front-wheel speed, instead of --u. Default: u = 1.")] = None,
    initial_steer: Annotated[Optional[float], typer.Option(
        "--initial-steer", help="A steered tractor's initial steering angle, with --steer-rate. "
        "Default: 0.")] = None,
) -> None:
    """Integrate the convoy from an initial state and save / plot / summarise the run.

    Built-in vehicle: n = 3, M = 2, J0 = 0.6, a = 0.4, m = 1, J = 0.2, ell = 1 (--preset, --config and the vehicle
    flags change it).

    Every value is optional: a flag overrides the --config file, which overrides the built-in
    scenario: that vehicle with u = 1, omega = 0.6, alpha = 0.3, -0.2, 0.3 and t_final = 40 (examples/demo.toml,
    make demo's, runs it for 25 at a finer dt). The vehicle may instead be given per body
    (--mass, --inertia, --com, --drawbar, --hitch-offset), and forces applied (--force, --torque,
    --axle-drag, --axle-force, --schedule); then the summary reports the energy balance E - E(0) = work.
    A steered tractor (--wheelbase, or a --preset of a real vehicle) is driven by --steer or --steer-rate
    and --force, from --u or --s.
    """
    from .. import scenario as sc
    from ..io import atomic_outputs, check_output, write_netcdf
    from ..simulation import simulate as run_sim, summary

    engine, preset = value_of(engine), value_of(preset)

    def body():
        file = sc.load_scenario(config) if config is not None else None
        def one_or_many(name, text):
            values = parse_floats(name, text)
            return values[0] if values is not None and len(values) == 1 and "," not in text else values

        overrides = {
            "vehicle": {**vehicle_overrides(n, M, J0, a, m, J, ell),
                        **{k: parse_floats(k, v) for k, v in (("mass", mass), ("inertia", inertia), ("com", com),
                                                              ("drawbar", drawbar), ("hitch_offset", hitch_offset))},
                        "preset": preset, "wheelbase": wheelbase, "steer_max": steer_max,
                        "steer_rate_max": steer_rate_max},
            "inputs": {"force": force, "torque": torque, "axle_drag": one_or_many("axle_drag", axle_drag),
                       "axle_force": one_or_many("axle_force", axle_force),
                       "schedule": None if schedule is None else str(schedule), "steer": steer,
                       "steer_rate": steer_rate},
            "initial": {"u": u, "omega": omega, "alpha": parse_floats("alpha", alpha), "energy": energy,
                        "beta": beta, "x": x, "y": y, "theta": theta, "s": s_front, "steer": initial_steer},
            "run": {"t_final": t_final, "dt": dt, "engine": engine, "tol": tol},
        }
        s = sc.build_scenario(file, overrides)
        check_output(out, overwrite=overwrite, suffixes=(".nc",), field="out")
        check_output(plot, overwrite=overwrite, suffixes=(".png", ".pdf", ".svg"), field="plot")
        if out is not None and plot is not None and out.resolve() == plot.resolve():
            raise NTrailerError("`out` and `plot` name the same file", field="plot", value=str(plot))
        bar = ProgressBar(s.t_final, enabled=show_progress(quiet))
        try:
            traj = run_sim(s.vehicle, s.state, s.t_final, dt=s.dt, engine=s.engine, tol=s.tol, progress=bar,
                           lateral_forces=lateral_forces, inputs=s.inputs)
        finally:
            bar.close()
        with atomic_outputs([out, plot], overwrite=overwrite, field=["out", "plot"]) as (tmp_out, tmp_plot):
            if tmp_out is not None:
                write_netcdf(traj, tmp_out)
            if tmp_plot is not None:
                from ..plot import plot_trajectory
                from ..plot.common import write_figure

                write_figure(plot_trajectory(traj), tmp_plot, plot.suffix)
        info = summary(traj)
        si = info["units"]["unit_system"] == "SI"  # an SI vehicle's text says s and J; a unit-free one's, nothing
        if json_:
            typer.echo(json.dumps({**info, "out": str(out) if out else None, "plot": str(plot) if plot else None}))
        else:
            typer.echo(
                f"n = {info['n']}, t = {info['t_final']:g}{' s' if si else ''}, engine {info['engine']} "
                f"(tol {info['tol']:.2g}): {info['steps']} steps in {info['wall_s']:.3g} s (+{info['compile_s']:.3g} s "
                f"compile); energy {info['energy_initial']:.12g} -> {info['energy_final']:.12g}"
                f"{' J' if si else ''}, "
                + (f"max relative error {info['max_rel_energy_error']:.2e}"
                   if info["max_rel_energy_balance_error"] is None else
                   f"energy balance E - E(0) - work: max relative error {info['max_rel_energy_balance_error']:.2e}")
            )
            for label, path in (("trajectory", out), ("figure", plot)):
                if path is not None:
                    typer.echo(f"{label}: {path}")

    run_guarded(body)


@app.command()
def animate(
    run: Annotated[Path, typer.Argument(metavar="RUN.nc", help="A trajectory written by `ntrailer simulate --out` (NetCDF).")],
    plot: Annotated[Optional[Path], typer.Option("--plot", help="Animation file: .gif or .mp4 (H.264, through imageio-ffmpeg's own ffmpeg). Default: run.gif.")] = None,
    follow: Annotated[bool, typer.Option("--follow/--fixed", help="Camera follows the convoy (default), or stays fixed on the whole run.")] = True,
    fps: Annotated[int, typer.Option("--fps", min=1, help="Frames per second.")] = 25,
    frames: Annotated[int, typer.Option("--frames", min=1, help="Number of frames, at most 1000 (samples picked evenly from the run).")] = 200,
    size: Annotated[str, typer.Option("--size", metavar="WxH", help="Frame size in pixels.")] = "1280x720",
    panel: Annotated[bool, typer.Option("--panel", help="A time-series panel beside the plane (speed, steering, shape angles) with a cursor.")] = False,
    overwrite: Annotated[bool, typer.Option("--overwrite", help="Replace an existing file.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", help="No progress bar.")] = False,
    out: Annotated[Optional[Path], typer.Option("--out", hidden=True)] = None,
) -> None:
    """Animate a saved run: every body to scale with axle and wheels, rods, B0's centre of mass, fading traces."""
    def body():
        from ..io import check_output, load_trajectory
        from ..plot.animate import animate as render

        target = renamed(plot, out, "--plot", "--out", default=Path("run.gif"))
        check_output(target, overwrite=overwrite, suffixes=(".gif", ".mp4"))
        parts = size.lower().split("x")
        if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
            raise NTrailerError(f"`size` = {size!r}: WIDTHxHEIGHT in pixels, e.g. 1280x720", field="size", value=size,
                                allowed="WIDTHxHEIGHT")
        ds = load_trajectory(run)
        bar = ProgressBar(frames, enabled=show_progress(quiet), label="frames", delay=0.0)
        try:
            render(ds, target, follow=follow, fps=fps, frames=frames, size=tuple(int(p) for p in parts), panel=panel,
                   overwrite=overwrite, progress=lambda j, total: bar(j))
        finally:
            bar.close()
        typer.echo(f"animation: {target}")

    run_guarded(body)


@app.command()
def export(
    run: Annotated[Path, typer.Argument(metavar="RUN.nc", help="A trajectory written by `ntrailer simulate --out` (NetCDF).")],
    to: Annotated[str, typer.Option("--to", help="The table's format: csv, json or parquet (parquet: pyarrow, "
                                     "pip install \"ntrailer[parquet]\").")] = "csv",
    out: Annotated[Optional[Path], typer.Option("--out", help="The table file. Default: beside the run, with the "
                                                "format's suffix.")] = None,
    overwrite: Annotated[bool, typer.Option("--overwrite", help="Replace an existing file.")] = False,
) -> None:
    """Write a saved run as a table: one row per sample, a column per variable and body, each column's unit in its
    name (CSV: a header row of `name [unit]`; JSON: columns, units and rows; Parquet: `name [unit]` columns, each
    unit also in the field's metadata)."""
    def body():
        from ..io import check_output, export_trajectory, load_trajectory

        target = out or run.with_suffix(f".{to}")
        check_output(target, overwrite=overwrite, suffixes=(f".{to}",) if to in ("csv", "json", "parquet") else (),
                     field="out")
        ds = load_trajectory(run)
        export_trajectory(ds, target, fmt=to, overwrite=overwrite)
        typer.echo(f"table: {target}")

    run_guarded(body)


@app.command()
def explore(
    port: Annotated[int, typer.Option("--port", min=0, max=65535, help="Port on 127.0.0.1 (0: any free one).")] = 8765,
    verbose: Annotated[bool, typer.Option("--verbose", help="Log every request.")] = False,
) -> None:
    """Start the explorer: a local web page to set up a convoy, run it and watch it move.

    Bound to 127.0.0.1; prints the address, with a token that this launch's page needs (no other
    web page or host can drive the server); Ctrl-C stops it. Simulations run in Python through
    the public API; the page only draws. Limits per run: n <= 100 trailers, at most 20,000 saved
    samples, 30 s of computing; a run stops when its page closes or starts a new one.
    """
    from ..explorer import serve

    def body():
        try:
            httpd = serve(port, verbose=verbose)
        except OSError as exc:
            raise NTrailerError(f"`port` {port} cannot be used ({exc.strerror}); choose another with --port, "
                                "or --port 0 for any free one") from None
        typer.echo(f"ntrailer explorer: {httpd.url}  (Ctrl-C to stop)")
        try:
            httpd.serve_forever()
        except KeyboardInterrupt as exc:  # Terminated (SIGTERM) too
            if isinstance(exc, Terminated):
                code = report(signal.SIGTERM)
            else:  # Ctrl-C is how the banner says to stop it: a normal end, said in one line
                typer.echo("ntrailer explorer: stopped", err=True)
                code = 0
            httpd.server_close()
            sys.stdout.flush()
            # a request's thread may be inside a native integrator: finalizing the interpreter under it aborts
            # (C++ "terminate called without an active exception", exit 134); the explorer writes no files
            os._exit(code)
        finally:
            httpd.server_close()

    run_guarded(body)


@app.command()
def sweep(
    spec: Annotated[Path, typer.Argument(metavar="SPEC.toml", help="Sweep TOML: [base.*] scenario, [vary] fields, [sweep] observables.")],
    out: Annotated[Path, typer.Option("--out", help="Zarr store for the results.")] = Path("results.zarr"),
    scheduler: Annotated[Optional[str], typer.Option(
        "--scheduler", help="Address of a running Dask scheduler. Default: a LocalCluster of --workers processes here.")] = None,
    workers: Annotated[int, typer.Option("--workers", min=1, help="Worker processes of the local cluster.")] = 2,
    overwrite: Annotated[bool, typer.Option("--overwrite", help="Discard a store that holds a different sweep.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", help="No progress bar.")] = False,
    json_: Json = False,
) -> None:
    """Run a parameter sweep on Dask, chunk by chunk, into a Zarr store (resumable).

    Re-running the same command after an interruption computes only the chunks not yet marked done.
    """
    from ..sweep import load_sweep, run_sweep

    def body():
        s = load_sweep(spec)
        bar = ProgressBar(len(s.blocks), enabled=show_progress(quiet), label="chunks", delay=0.0)
        try:
            res = run_sweep(s, out, scheduler=scheduler, workers=workers, overwrite=overwrite,
                            progress=lambda done, total: bar(done))
        except KeyboardInterrupt as exc:  # SIGTERM too (Terminated)
            signum = signal.SIGTERM if isinstance(exc, Terminated) else signal.SIGINT
            if not Path(out).exists():
                raise
            raise typer.Exit(report(signum, kept=f"{out} holds the chunks done so far: the same command "
                                                   "resumes it")) from None
        finally:
            bar.close()
        if json_:
            typer.echo(json.dumps({**res, "dims": dict(zip(s.dims, s.shape)), "observables": list(s.observables)}))
        else:
            typer.echo(f"{res['store']}: {res['blocks']} chunks, {res['computed']} computed now, "
                       f"{res['skipped']} already done; dims {dict(zip(s.dims, s.shape))}")

    run_guarded(body)


@app.command("plot-sweep")
def plot_sweep_cmd(
    store: Annotated[Path, typer.Argument(metavar="STORE.zarr", help="A Zarr store written by `ntrailer sweep`.")],
    plot: Annotated[Optional[Path], typer.Option("--plot", help="Figure file (.png, .pdf, .svg). Default: beside the store, .png.")] = None,
    var: Annotated[Optional[str], typer.Option("--var", help="Variable to draw. Default: the first observable.")] = None,
    overwrite: Annotated[bool, typer.Option("--overwrite", help="Replace an existing figure.")] = False,
    out: Annotated[Optional[Path], typer.Option("--out", hidden=True)] = None,
) -> None:
    """Draw a sweep's results: a map over the two swept fields (E/E_c for the rotation-number sweep)."""
    from ..plot import save_figure
    from ..plot.sweep import plot_sweep
    from ..sweep import open_results

    def body():
        target = renamed(plot, out, "--plot", "--out", default=store.with_suffix(".png"))
        ds = open_results(store)
        from ..io import check_output

        check_output(target, overwrite=overwrite, suffixes=(".png", ".pdf", ".svg"))
        try:
            fig = plot_sweep(ds, var)
        except ValueError as exc:
            raise NTrailerError(str(exc)) from None
        save_figure(fig, target, overwrite=overwrite)
        if ds.attrs.get("blocks_missing"):
            typer.echo(f"note: {ds.attrs['blocks_missing']} chunks are not computed yet (drawn as NaN)", err=True)
        typer.echo(f"figure: {target}")

    run_guarded(body)


