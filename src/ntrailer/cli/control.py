"""The commands that drive a plan as a truck is driven: ``montecarlo`` (many seeded closed-loop runs) and
``identify`` (the truck's inertial parameters and drag from a logged run)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Optional

import typer

from ..errors import NTrailerError
from ..units import unit
from .common import (Antenna, Follower, Joints, Preset, ProgressBar, Stages, SteeringMode, VehicleConfig, app,
                     parse_floats, run_guarded, show_progress, value_of)


@app.command()
def montecarlo(
    plan_file: Annotated[Path, typer.Argument(metavar="PLAN.nc", help="A plan written by `ntrailer plan --out` "
                                              "(flat or optimal, on the inertial model).")],
    runs: Annotated[int, typer.Option("--runs", help="How many seeded runs.")] = 100,
    sensor_noise: Annotated[Optional[str], typer.Option(
        "--sensor-noise", help="POSITION,HEADING,ARTICULATION standard deviations of the sensors (e.g. "
        "0.05,0.01,0.005: GNSS and encoders). Default: the exact state.")] = None,
    sensor_delay: Annotated[int, typer.Option("--sensor-delay", help="Samples between a reading and its use.")] = 0,
    joints: Annotated[Joints, typer.Option("--joints", help="Where the controller's joint angles come from: encoders "
                                        "(the ARTICULATION noise), pose (estimated from B0's pose alone) or last "
                                        "(from B0's pose and the last body's relative heading, a rear lidar with "
                                        "the ARTICULATION noise).")] = "encoders",
    steer_lag: Annotated[float, typer.Option("--steer-lag", help="The steering actuator's first-order lag, its "
                                             "time constant (0: none).")] = 0.0,
    actuator_delay: Annotated[int, typer.Option("--actuator-delay", help="Samples between a command and its start, "
                                                "for the traction and the steering.")] = 0,
    steering: Annotated[SteeringMode, typer.Option(
        "--steering", help="What a steered tractor's steering takes from the follower: rate (a steering rate, "
        "through --steer-lag's first-order lag of the rate) or servo (an angle: a servo turns the wheels towards it "
        "as a first-order lag of time constant --steer-lag, within the rate limit and the lock).")] = "rate",
    antenna: Annotated[Antenna, typer.Option(
        "--antenna", help="Where the position sensor rides: tractor (B0's pose) or last (the last axle's position "
        "and the last body's heading; B0's pose through the controller's geometry).")] = "tractor",
    filter_: Annotated[bool, typer.Option(
        "--filter", help="The controller reads the extended Kalman filter's estimate of the pose and the joint "
        "angles, not the readings.")] = False,
    predict: Annotated[bool, typer.Option(
        "--predict", help="With --steering servo: the controller carries each reading forward through the delays "
        "(a Smith predictor on the kinematic model).")] = False,
    control_period: Annotated[Optional[float], typer.Option(
        "--control-period", help="The controller's sample period (0.05: 20 Hz). Default: 20 Hz for an SI vehicle "
        "(a preset's), else the plan's sample spacing.")] = None,
    follower: Annotated[Follower, typer.Option(
        "--follower", help="The path follower: lqr (the LQR of the angle), nmpc, or rate-lqr (the LQR with the "
        "steering angle as a state and its rate as the input).")] = "lqr",
    mass_error: Annotated[float, typer.Option("--mass-error", help="Each run's masses and inertias off by a share "
                                              "drawn within +- this (0.2: +-20 %).")] = 0.0,
    geometry_error: Annotated[float, typer.Option("--geometry-error", help="Each run's centres of mass, drawbars and "
                                                  "hitch offsets each drawn within +- this share.")] = 0.0,
    offset: Annotated[float, typer.Option("--offset", help="The start moved sideways by a normal draw of this "
                                          "standard deviation.")] = 0.0,
    seed: Annotated[int, typer.Option("--seed", help="Run i's seed is SEED + i.")] = 0,
    mu: Annotated[float, typer.Option("--mu", help="The tyre-road friction coefficient of the grip check (a run "
                                      "that skids fails).")] = 0.8,
    tolerance: Annotated[str, typer.Option("--tolerance", help="DISTANCE,HEADING: the success criterion, the last "
                                           "axle's distance and heading error at the end.")] = "0.15,0.1",
    workers: Annotated[int, typer.Option("--workers", help="Worker processes of the local Dask cluster.")] = 2,
    scheduler: Annotated[Optional[str], typer.Option(
        "--scheduler", help="The address of a running Dask scheduler (tcp://host:port), or synchronous (in this "
        "process). Default: a local cluster of --workers processes.")] = None,
    out: Annotated[Optional[Path], typer.Option("--out", help="The runs' table (NetCDF, .nc). Default: none.")] = None,
    plot: Annotated[Optional[Path], typer.Option("--plot", help="A figure of the distributions (.png, .pdf, .svg). "
                                                 "Default: none.")] = None,
    overwrite: Annotated[bool, typer.Option("--overwrite", help="Replace existing output files.")] = False,
    json_: Annotated[bool, typer.Option("--json", help="Print the summary as JSON.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", help="No progress bar.")] = False,
) -> None:
    """Follow a saved plan many times as a real truck would be driven: each run with its own sensor noise, delays,
    steering lag, mass and geometry errors and start offset (seeded), on a Dask cluster; print how many succeed
    (the last axle within --tolerance of the plan's end, no jack-knife, no skid), the jack-knives, skids and the
    worst deviation from the path."""
    def body():
        from ..io import atomic_outputs, check_output, load_trajectory, write_figure, write_netcdf
        from ..plan.montecarlo import Spread, montecarlo as run_all

        sigma = parse_floats("sensor_noise", sensor_noise) if sensor_noise is not None else [0.0, 0.0, 0.0]
        if len(sigma) != 3:
            raise NTrailerError(f"--sensor-noise {sensor_noise!r}: three standard deviations, POSITION,HEADING,"
                                "ARTICULATION", field="sensor_noise", value=sensor_noise, allowed="three numbers")
        tol = parse_floats("tolerance", tolerance)
        if len(tol) != 2:
            raise NTrailerError(f"--tolerance {tolerance!r}: DISTANCE,HEADING", field="tolerance", value=tolerance,
                                allowed="two numbers")
        spread = Spread(position=sigma[0], heading=sigma[1], articulation=sigma[2], sensor_delay=sensor_delay,
                        steer_lag=steer_lag, actuator_delay=actuator_delay, mass_error=mass_error,
                        geometry_error=geometry_error, offset=offset, joints=value_of(joints),
                        servo=value_of(steering) == "servo", antenna=value_of(antenna), filtered=filter_,
                        predict=predict, period=control_period, follower=value_of(follower))
        if not mu > 0:
            raise NTrailerError(f"--mu {mu!r}: the friction coefficient must be > 0", field="mu", value=mu,
                                allowed="> 0")
        check_output(out, overwrite=overwrite, suffixes=(".nc",), field="out")
        check_output(plot, overwrite=overwrite, suffixes=(".png", ".pdf", ".svg"), field="plot")
        ds = load_trajectory(plan_file, field="plan_file")
        bar = ProgressBar(float(runs), enabled=show_progress(quiet), label="runs")
        try:
            mc = run_all(ds, runs, spread=spread, seed=seed, mu=mu, tolerance=(tol[0], tol[1]), scheduler=scheduler,
                         workers=workers, progress=lambda done, total: bar(float(done)))
        finally:
            bar.close()
        with atomic_outputs([out, plot], overwrite=overwrite, field=["out", "plot"]) as (tmp_out, tmp_plot):
            if tmp_out is not None:
                write_netcdf(mc, tmp_out)
            if tmp_plot is not None:
                from ..plot.montecarlo import plot_montecarlo

                write_figure(plot_montecarlo(mc), tmp_plot, plot.suffix)
        a = mc.attrs
        summary = {k: a[k] for k in ("runs", "successes", "success_rate", "jackknives", "skids", "failures",
                                     "worst_path_deviation")}
        summary |= {"tolerance": json.loads(a["tolerance"]), "spread": json.loads(a["spread"]), "seed": seed,
                    "out": str(out) if out else None, "plot": str(plot) if plot else None,
                    "units": {"worst_path_deviation": unit("length", a.get("unit_system", "unit-free")),
                              "tolerance": [unit("length", a.get("unit_system", "unit-free")), "rad"]}}
        if json_:
            typer.echo(json.dumps(summary))
            return
        typer.echo(f"{a['runs']} runs: {a['successes']} succeed ({a['success_rate']:.1%}: the last axle within "
                   f"{summary['tolerance'][0]:g} and {summary['tolerance'][1]:g} rad of the end), {a['jackknives']} "
                   f"jack-knife(s), {a['skids']} skid(s), {a['failures']} failed run(s); the worst deviation from the "
                   f"path {a['worst_path_deviation']:.3g}")
        for label, p in (("table", out), ("figure", plot)):
            if p is not None:
                typer.echo(f"{label}: {p}")

    run_guarded(body)


@app.command()
def identify(
    log_file: Annotated[Path, typer.Argument(metavar="LOG.nc", help="A logged run (NetCDF): time (s, evenly "
                                             "sampled), x, y, theta, alpha(time, trailer), optionally steer, and the "
                                             "commands force and steer_rate (or torque).")],
    preset: Annotated[Optional[Preset], typer.Option(
        "--preset", help="The nominal vehicle (ntrailer.presets): its geometry is used, its masses, inertias and "
        "centres of mass start the fit. Default: --config's [vehicle].")] = None,
    config: VehicleConfig = None,
    drag: Annotated[Optional[str], typer.Option(
        "--drag", help="C0,C1,...: the axles' nominal drag coefficients, one per axle. "
        "Default: 0 each.")] = None,
    sigma: Annotated[Optional[str], typer.Option(
        "--sigma", help="POSITION,HEADING,ARTICULATION[,STEER]: the sensors' standard deviations. "
        "Default: estimated from the fit's residuals.")] = None,
    time_limit: Annotated[float, typer.Option("--time-limit", help="Seconds the fit may take.")] = 300.0,
    out: Annotated[Optional[Path], typer.Option("--out", help="The fit as JSON (.json). Default: none.")] = None,
    overwrite: Annotated[bool, typer.Option("--overwrite", help="Replace an existing output file.")] = False,
    json_: Annotated[bool, typer.Option("--json", help="Print the fit as JSON.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", help="No progress (each round of the fit on stderr).")] = False,
) -> None:
    """Fit the convoy's masses, inertias, centres of mass and axle drag to a logged run (the exact model, multiple
    shooting with CasADi and IPOPT), with 95 % intervals; say which parameters the log does not determine (the
    zero directions of its Fisher information) and the combinations it does (the total mass and each body's
    inertia about its axle, as the kinetic energy holds them)."""
    def body():
        from .. import presets as real
        from .. import scenario as sc
        from ..analysis.identification import identify as fit_log
        from ..io import atomic_outputs, check_output, read_netcdf, write_json

        file = sc.load_scenario(config) if config is not None else None
        if preset is not None and (file or {}).get("vehicle"):
            raise NTrailerError("give --preset or a --config with [vehicle], not both (which vehicle is nominal?)",
                                field="preset", value=value_of(preset), allowed="--preset, or --config's [vehicle]")
        if preset is None and not (file or {}).get("vehicle"):
            raise NTrailerError("identify needs the nominal vehicle: --preset NAME or --config FILE with [vehicle]",
                                field="preset", value=None, allowed="a preset's name or a [vehicle] table")
        vehicle = real.preset(value_of(preset)) if preset is not None else sc.build_vehicle(file)
        c = parse_floats("drag", drag) if drag is not None else None
        s = None
        if sigma is not None:
            values = parse_floats("sigma", sigma)
            if len(values) not in (3, 4):
                raise NTrailerError(f"--sigma {sigma!r}: POSITION,HEADING,ARTICULATION[,STEER]", field="sigma",
                                    value=sigma, allowed="three or four numbers")
            s = dict(zip(("position", "heading", "articulation", "steer"), values))
            if len(values) == 3:
                s["steer"] = values[2]
        check_output(out, overwrite=overwrite, suffixes=(".json",), field="out")
        log = read_netcdf(log_file, field="log_file")
        if s is not None and not (vehicle.steered and "steer" in log):
            s.pop("steer")
        if s is not None and vehicle.n == 0:
            s.pop("articulation")
        with Stages("fitting", enabled=show_progress(quiet)) as said:
            fit = fit_log(log, vehicle, drag=c, sigma=s, time_limit=time_limit, progress=None if quiet else said)
        result = fit.to_json() | {"out": str(out) if out else None}
        with atomic_outputs([out], overwrite=overwrite, field=["out"]) as (tmp,):
            if tmp is not None:
                write_json(result, tmp)
        if json_:
            typer.echo(json.dumps(result))
            return
        typer.echo(fit.table())
        if fit.null_directions:
            typer.echo(f"the log does not determine {len(fit.null_directions)} direction(s) of the parameters (zero "
                       "directions of its Fisher information; --json lists them)")
        typer.echo(f"fitted in {fit.wall_s:.3g} s, {fit.iterations} iterations; noise "
                   + ", ".join(f"{k} {v:.3g}" for k, v in sorted(fit.sigma.items())))
        if out is not None:
            typer.echo(f"fit: {out}")

    run_guarded(body)
