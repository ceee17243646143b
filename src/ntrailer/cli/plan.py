"""The command that plans a maneuver (spec §12): plan."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Annotated, Optional

import typer

from ..errors import NTrailerError
from ..units import spoken, unit
from .common import (Antenna, Direction, Feedback, Follower, Joints, Json, Maneuver, Method, PlanConfig, Preset,
                     ProgressBar, Scene, Stages, SteeringMode, app, run_guarded, show_progress, value_of)


@app.command()
def plan(
    config: PlanConfig = None,
    waypoints: Annotated[Optional[Path], typer.Option(
        "--waypoints", help="CSV with columns x,y: points the last axle passes through, joined by a smooth "
        "B-spline. Default: none (a maneuver).")] = None,
    maneuver: Annotated[Optional[Maneuver], typer.Option(
        "--maneuver", help="A built-in maneuver. Default: lane-change (when no --waypoints).")] = None,
    width: Annotated[Optional[float], typer.Option("--width", help="lane-change: sideways shift. Default: 3.")] = None,
    length: Annotated[Optional[float], typer.Option(
        "--length", help="lane-change: distance along the road. Default: 30.")] = None,
    radius: Annotated[Optional[float], typer.Option(
        "--radius", help="u-turn (half the sideways shift) and reverse-into-bay (the quarter turn). Default: 6.")] = None,
    lead: Annotated[Optional[float], typer.Option(
        "--lead", help="u-turn, reverse-into-bay: straight run before the turn. Default: the radius.")] = None,
    depth: Annotated[Optional[float], typer.Option(
        "--depth", help="reverse-into-bay: how far into the bay. Default: the radius.")] = None,
    direction: Annotated[Optional[Direction], typer.Option(
        "--direction", help="The sign of the speeds. Default: the maneuver's own (reverse for "
        "reverse-into-bay, forward otherwise).")] = None,
    speed: Annotated[Optional[float], typer.Option(
        "--speed", help="Cruise speed of the last axle (> 0). Default: 1, unless --duration is given.")] = None,
    duration: Annotated[Optional[float], typer.Option(
        "--duration", help="Duration of the maneuver, instead of --speed. Default: from the speed.")] = None,
    ramp: Annotated[Optional[float], typer.Option(
        "--ramp", help="Fraction of the duration spent speeding up from rest, and again slowing to rest "
        "(0 to 0.5). Default: 0.25.")] = None,
    margin: Annotated[Optional[float], typer.Option(
        "--margin", help="The jack-knife limit: refuse the plan where some |alpha_k| comes within this much "
        "of pi/2. Default: 0.2.")] = None,
    max_force: Annotated[Optional[float], typer.Option(
        "--max-force", help="Refuse the plan where the traction |F| exceeds this. Default: no limit.")] = None,
    max_speed: Annotated[Optional[float], typer.Option(
        "--max-speed", help="Refuse the plan where some axle's speed exceeds this. Default: no limit.")] = None,
    allow_infeasible: Annotated[bool, typer.Option(
        "--allow-infeasible", help="Write a plan that breaks a limit anyway, marked feasible = false "
        "(default: refuse it, naming the binding limit).")] = False,
    dt: Annotated[Optional[float], typer.Option(
        "--dt", help="Time between saved samples. Default: duration / 1000.")] = None,
    out: Annotated[Optional[Path], typer.Option(
        "--out", help="Write the plan (a trajectory with force and torque) to this NetCDF file (.nc); an optimal "
        "plan also to .xml: CommonRoad, one dynamic obstacle per body (into a copy of a CommonRoad scene file). "
        "Default: not written.")] = None,
    plot: Annotated[Optional[Path], typer.Option(
        "--plot", help="Figure of the path, snapshots of the convoy and F(t), tau(t) (.png, .pdf, .svg). "
        "Default: not drawn.")] = None,
    replay_: Annotated[bool, typer.Option(
        "--replay", help="Integrate the plan's own F(t), tau(t) forward (scipy) and report the last axle's "
        "deviation from the path.")] = False,
    feedback: Annotated[Optional[Feedback], typer.Option(
        "--feedback", help="With --replay, a controller that holds the convoy on the plan, as reversing needs: path "
        "(path following: the errors in the path's own coordinates, LQR gains along the path, indexed by the "
        "plan's progress, not its clock) or time (LQR gains on the linearised field at the plan's time, "
        "python-control; flat plans). Default: open loop (the plan's inputs as they are).")] = None,
    follower: Annotated[Follower, typer.Option(
        "--follower", help="With --replay --feedback path and a steered tractor: lqr (gains along the path), nmpc "
        "(model-predictive control on the kinematic model, CasADi and IPOPT, the steering's lock and rate as "
        "constraints; its solve times are printed) or rate-lqr (gains with the steering angle as a state and its "
        "rate as the input: commands a rate-limited steering can follow).")] = "lqr",
    offset: Annotated[float, typer.Option(
        "--offset", help="With --replay: start the replay this far to the left of the plan (the whole convoy moved "
        "sideways).")] = 0.0,
    overwrite: Annotated[bool, typer.Option("--overwrite", help="Replace existing output files.")] = False,
    json_: Json = False,
    quiet: Annotated[bool, typer.Option("--quiet", help="No progress bar.")] = False,
    method: Annotated[Method, typer.Option(
        "--method", help="flat (on-axle convoys, by flat outputs, spec §12) or optimal (any convoy: direct collocation "
        "with CasADi and IPOPT among obstacles, spec §14).")] = "flat",
    scene_name: Annotated[Optional[Scene], typer.Option(
        "--scene", help="With --method optimal: a built-in scene with its walls, sized from the vehicle. Default: "
        "reverse-into-bay.")] = None,
    preset: Annotated[Optional[Preset], typer.Option(
        "--preset", help="A real vehicle (ntrailer.presets) instead of --config's; its footprints are used. "
        "Default: none.")] = None,
    scene_file: Annotated[Optional[Path], typer.Option(
        "--scene-file", help="With --method optimal: a scene of your own (TOML: [start], [goal], [[obstacles]], "
        "[limits], [objective]; examples/scene-dock.toml), or a CommonRoad scenario (.xml: its static obstacles, "
        "its road's edges as walls, its first planning problem; the extra [commonroad]), instead of --scene. "
        "Default: none.")] = None,
    time_limit: Annotated[Optional[float], typer.Option(
        "--time-limit", help="With --method optimal: seconds the solver may take for the whole plan; a plan not "
        "done by then is an error. Default: 600.")] = None,
    search: Annotated[Optional[str], typer.Option(
        "--search", help="With --method optimal: search a path among the obstacles (hybrid A* on the kinematic model) "
        "and start the optimisation from it. auto: the straight-line start first, then the search where that plan "
        "fails or breaks a limit or a wall, or where an obstacle stands between start and goal (the better plan is "
        "kept); on: the search first; off: the straight-line start only. Default: auto.")] = None,
    model: Annotated[Optional[str], typer.Option(
        "--model", help="With --method optimal: the model planned on. inertial: the exact inertial field, its "
        "controls the traction and the steering rate (or yaw torque); kinematic: the no-slip constraints alone "
        "(spec §15), its controls B0's acceleration (bounded by --max-force over the convoy's mass) and steering "
        "rate, as the field's planners use. Default: inertial.")] = None,
    friction: Annotated[Optional[float], typer.Option(
        "--friction", help="With --method optimal: keep every axle's side force within this friction coefficient "
        "times its load, at every node and between them (0.8 is dry asphalt, 0.15 packed snow). Default: no bound (a "
        "scene file's [limits] friction).")] = None,
    steer_reserve: Annotated[Optional[float], typer.Option(
        "--steer-reserve", help="With --method optimal and a steered tractor: the fraction of the steering lock and "
        "rate the plan leaves unused, for the feedback that follows it (reversing a truck needs some: 0.2). "
        "Default: 0 (a scene file's [limits] steer_reserve).")] = None,
    sensor_noise: Annotated[Optional[str], typer.Option(
        "--sensor-noise", help="With --replay --feedback path: what the controller reads, as POSITION,HEADING,"
        "ARTICULATION standard deviations (e.g. 0.05,0.01,0.005: GNSS and encoders), seeded "
        "by --seed. Default: the exact state.")] = None,
    sensor_delay: Annotated[int, typer.Option(
        "--sensor-delay", help="With --replay --feedback path: samples between a reading and its use.")] = 0,
    joints: Annotated[Joints, typer.Option(
        "--joints", help="With --replay --feedback path: where the controller's joint angles come from: encoders (the "
        "ARTICULATION noise), pose (estimated from B0's pose alone) or last (from B0's pose and the last body's "
        "relative heading, a rear lidar with the ARTICULATION noise).")] = "encoders",
    steer_lag: Annotated[float, typer.Option(
        "--steer-lag", help="With --replay --feedback path: the steering actuator's first-order lag, its time "
        "constant (s or time; 0: none).")] = 0.0,
    actuator_delay: Annotated[int, typer.Option(
        "--actuator-delay", help="With --replay --feedback path: samples between a command and its start, for the "
        "traction and the steering.")] = 0,
    steering: Annotated[SteeringMode, typer.Option(
        "--steering", help="With --replay --feedback path and a steered tractor: what the steering takes from the "
        "follower: rate (a steering rate, through --steer-lag's first-order lag of the rate) or servo (an angle: a "
        "servo turns the wheels towards it as a first-order lag of time constant --steer-lag, within the rate limit "
        "and the lock, as a truck's power steering does).")] = "rate",
    antenna: Annotated[Antenna, typer.Option(
        "--antenna", help="With --replay --feedback path: where the position sensor rides: tractor (B0's pose) or "
        "last (the last axle's position and the last body's heading; B0's pose through the controller's "
        "geometry).")] = "tractor",
    filter_: Annotated[bool, typer.Option(
        "--filter", help="With --replay --feedback path: the controller reads the extended Kalman filter's estimate "
        "of the pose and the joint angles (the kinematic model fed by every reading), not the readings.")] = False,
    predict: Annotated[bool, typer.Option(
        "--predict", help="With --replay --feedback path --steering servo: the controller carries each reading "
        "forward through the sensor and actuator delays (a Smith predictor on the kinematic model).")] = False,
    control_period: Annotated[Optional[float], typer.Option(
        "--control-period", help="With --replay --feedback path: the controller's sample period (0.05: 20 Hz). "
        "Default: 20 Hz for an SI vehicle (a preset's), else the plan's sample spacing.")] = None,
    geometry_error: Annotated[float, typer.Option(
        "--geometry-error", help="With --replay --feedback path: the simulated vehicle's centres of mass, drawbars and "
        "hitch offsets each drawn within this share of the plan's (0.2: +-20 %), seeded by --seed.")] = 0.0,
    seed: Annotated[int, typer.Option("--seed", help="With --sensor-noise or --geometry-error: the draws' seed.")] = 0,
    mu: Annotated[float, typer.Option(
        "--mu", help="With --replay: the tyre-road friction coefficient of the grip check (every axle's side force "
        "against mu times its load; a warning where one skids); 0.8 is dry asphalt.")] = 0.8,
    model_error: Annotated[float, typer.Option(
        "--model-error", help="With --replay (open loop or --feedback path): the simulated vehicle's masses and "
        "inertias this much heavier (0.2: +20 %) than the plan's.")] = 0.0,
) -> None:
    """Plan a maneuver and find the traction and torque (or steering) that make it: by flat outputs, or optimal.

    Built-in vehicle: simulate's convoy (n = 3, M = 2, J0 = 0.6, a = 0.4, m = 1, J = 0.2, ell = 1); --preset or
    --config's [vehicle] change it.

    By flat outputs (the default; on-axle convoys, spec §12): the last axle's midpoint follows the path (a built-in maneuver or --waypoints); the time law starts
    and ends at rest. The vehicle and any axle_drag / axle_force come from the --config file's [vehicle]
    and [inputs] tables (default: the built-in convoy, n = 3, no drag). Every hitch must be on the axle in
    front (hitch_offset 0). An impossible plan (a cusp, a jack-knife) is an error saying when and which
    body; nothing is written. Every plan is checked against limits a truck has: the jack-knife margin
    (--margin, 0.2 rad), a steered tractor's steering lock and rate (its steer_max, steer_rate_max), and
    --max-force, --max-speed when given; an infeasible plan is refused naming the binding limit unless
    --allow-infeasible. A steered tractor ([vehicle] wheelbase) is planned with its steering angle and one
    traction force (spec §13).

    Optimal (any convoy, off-axle hitches too, spec §14): direct collocation with CasADi and IPOPT
    from the --scene's start to its goal among its walls, within the limits, free to change direction;
    a replay with path following starts from an offset, on a vehicle heavier than planned.
    """
    from .. import scenario as sc
    from ..io import atomic_outputs, check_output, write_netcdf
    from ..plan import plan as make_plan
    from ..plan import replay, summarize
    from ..plan.maneuvers import path_from

    maneuver, direction, feedback, method, scene_name, preset, follower, joints, steering, antenna = (
        value_of(x) for x in (maneuver, direction, feedback, method, scene_name, preset, follower, joints, steering,
                              antenna))

    looped = (sensor_noise is not None or sensor_delay or steer_lag or actuator_delay or geometry_error
              or joints != "encoders" or steering != "rate" or antenna != "tractor" or filter_ or predict
              or control_period is not None)

    def check_replay():
        if not (math.isfinite(mu) and mu > 0):
            raise NTrailerError(f"--mu {mu!r}: the friction coefficient must be > 0 (0.8 dry asphalt, 0.3 wet snow)",
                                field="mu", value=mu, allowed="> 0")
        if mu != 0.8 and not replay_:
            raise NTrailerError("--mu checks the grip of a replay: add --replay", field="mu", value=mu,
                                allowed="with --replay")
        if (feedback or offset or model_error) and not replay_:
            raise NTrailerError("--feedback, --offset and --model-error shape the replay: add --replay", field="replay",
                                value=False, allowed="--replay")
        if follower != "lqr" and not (replay_ and feedback == "path"):
            raise NTrailerError(f"--follower {follower}: the path follower of a replay: add --replay --feedback path",
                                field="follower", value=follower, allowed="--replay --feedback path")
        if looped and not (replay_ and feedback == "path"):
            raise NTrailerError("--sensor-noise, --sensor-delay, --joints, --antenna, --filter, --steering, "
                                "--steer-lag, --actuator-delay, --predict, --control-period and --geometry-error "
                                "shape the closed loop of a replay by path following: add --replay --feedback path",
                                field="sensor_noise",
                                value=sensor_noise, allowed="--replay --feedback path")

    def loop_settings() -> dict:
        """The closed loop's sensors and actuators from the flags (none given: the exact state, at once)."""
        if not looped:
            return {}
        from ..parsing import parse_floats
        from ..plan.closed_loop import Actuator, Sensors, Steering

        sigma = parse_floats("sensor_noise", sensor_noise) if sensor_noise is not None else [0.0, 0.0, 0.0]
        if len(sigma) != 3:
            raise NTrailerError(f"--sensor-noise {sensor_noise!r}: three standard deviations, POSITION,HEADING,"
                                "ARTICULATION", field="sensor_noise", value=sensor_noise, allowed="three numbers")
        if predict and steering != "servo":
            raise NTrailerError("--predict turns the wheels as the steering servo does: add --steering servo",
                                field="predict", value=True, allowed="with --steering servo")
        if control_period is not None and not (math.isfinite(control_period) and control_period > 0):
            raise NTrailerError(f"--control-period {control_period!r}: the controller's period must be > 0",
                                field="control_period", value=control_period, allowed="> 0 (time)")
        kind = Steering if steering == "servo" else Actuator
        return {"sensors": Sensors(position=sigma[0], heading=sigma[1], articulation=sigma[2], delay=sensor_delay,
                                   seed=seed, joints=joints, antenna=antenna, filtered=filter_),
                "steering": kind(tau=steer_lag, delay=actuator_delay), "traction": Actuator(delay=actuator_delay),
                "geometry_error": geometry_error, "seed": seed, "predict": predict, "dt": control_period}

    def body():
        if method not in ("flat", "optimal"):
            raise NTrailerError(f"`method` = {method!r}: flat or optimal", field="method", value=method,
                                allowed="flat, optimal")
        if method == "optimal":
            return optimal()
        if (scene_name is not None or preset is not None or scene_file is not None or steer_reserve is not None
                or time_limit is not None or search is not None or model is not None or friction is not None):
            raise NTrailerError("--scene, --scene-file, --preset, --steer-reserve, --friction, --search, --model and "
                                "--time-limit plan with --method optimal", field="method", value=method,
                                allowed="optimal")
        file = sc.load_scenario(config) if config is not None else None
        unread = [t for t in ("initial", "run") if (file or {}).get(t)]
        if unread:  # a plan starts from rest on its path, and its run is the plan's own: say so, do not ignore them
            raise NTrailerError(f"`config` has [{unread[0]}], which plan does not read (it plans the motion from rest "
                                "and takes [vehicle] and [inputs]'s axle_drag and axle_force); remove it or use another "
                                "file", field="config", value=str(config))
        vehicle = sc.build_vehicle(file)
        inputs = sc.build_inputs((file or {}).get("inputs"), vehicle.n, passive=True)
        path = path_from(waypoints=waypoints, maneuver=maneuver, width=width, length=length, radius=radius, lead=lead,
                         depth=depth)
        check_output(out, overwrite=overwrite, suffixes=(".nc",), field="out")
        check_output(plot, overwrite=overwrite, suffixes=(".png", ".pdf", ".svg"), field="plot")
        if out is not None and plot is not None and out.resolve() == plot.resolve():
            raise NTrailerError("`out` and `plot` name the same file", field="plot", value=str(plot))
        with Stages("planning", enabled=show_progress(quiet)) as said:  # the time law, then inverse dynamics
            said(f"planning n = {vehicle.n} by flat outputs (spec §12): the time law along the path, then the inputs "
                 "by inverse dynamics (a first run compiles for seconds)")
            ds = make_plan(vehicle, path, direction=direction, speed=speed, duration=duration,
                           ramp=0.25 if ramp is None else ramp, dt=dt, inputs=inputs, margin=margin,
                           max_force=max_force, max_speed=max_speed, allow_infeasible=allow_infeasible)
        run = followed = None
        check_replay()
        if mu != 0.8 and not (feedback == "path" or model_error):
            raise NTrailerError("--mu checks the grip of a replay by path following (--feedback path) or on a heavier "
                                "vehicle (--model-error); this replay plays the flat plan's inputs back as they are",
                                field="mu", value=mu, allowed="with --feedback path or --model-error")
        if replay_ and feedback == "time" and model_error:
            raise NTrailerError("--model-error replays by path following or open loop (--feedback path, or none); "
                                "the time LQR replays the plan's own vehicle", field="model_error", value=model_error,
                                allowed="--feedback path, or no --feedback")
        if replay_ and (feedback == "path" or model_error):  # path following, or open loop on a heavier vehicle
            from ..plan.following import follow

            if not quiet:
                typer.echo("  replay: " + ("following the path" if feedback == "path" else "open loop") +
                           " on the inertial model", err=True)
            followed = follow(ds, offset=offset, model_error=model_error, feedback=feedback == "path", mu=mu,
                              follower=follower, **loop_settings())
        elif replay_:
            bar = ProgressBar(float(ds.time[-1]), enabled=show_progress(quiet), label="replaying")
            try:
                run = replay(ds, progress=bar, feedback="lqr" if feedback == "time" else None, offset=offset)
            finally:
                bar.close()
        with atomic_outputs([out, plot], overwrite=overwrite, field=["out", "plot"]) as (tmp_out, tmp_plot):
            if tmp_out is not None:
                write_netcdf(ds, tmp_out)
            if tmp_plot is not None:
                from ..plot.common import write_figure
                from ..plot.plan import plot_plan

                write_figure(plot_plan(ds, run), tmp_plot, plot.suffix)
        info = summarize(ds, run).to_dict()
        info["replay"] = followed_report(followed)
        warnings = []
        if info["feasible"] is False:
            from ..plan.limits import Feasibility

            feas = Feasibility(False, info["limits"], info["binding"])
            warnings.append(feas.message() + " (written anyway: --allow-infeasible)")
        if json_:
            typer.echo(json.dumps({**info, "warnings": warnings, "out": str(out) if out else None,
                                   "plot": str(plot) if plot else None}))
            return
        alphas = ", ".join(f"{a:.3g}" for a in info["max_abs_alpha"]) or "none"
        u = info["units"]
        second = (f"max |steer| = {info['max_abs_steer']:.3g} rad, max |steer rate| = {info['max_abs_steer_rate']:.3g} "
                  f"{u['max_abs_steer_rate']}" if info["steered"] else
                  f"max |tau| = {info['max_abs_torque']:.4g} {u['max_abs_torque']}")
        push = (f"max |F| = {info['max_abs_force']:.4g} {u['max_abs_force']}" if info["max_abs_force"] is not None else
                f"kinematic model: max |acceleration| = {info['max_abs_acceleration']:.4g} {u['max_abs_acceleration']}")
        typer.echo(f"n = {info['n']}, {info['direction']}: path {info['path_length']:.6g} {u['path_length']} long in "
                   f"{info['duration']:.6g} {u['duration']}; {push}, {second}, max |alpha_k| = [{alphas}] rad")
        if info["binding"] is not None:
            b = info["limits"][info["binding"]]
            typer.echo(f"{'feasible' if info['feasible'] else 'INFEASIBLE'}: the closest limit is {info['binding']} "
                       f"({b['worst']:.4g} of {b['limit']:.4g} {b['units']}, at t = {b['time']:.4g})")
        for w in warnings:
            typer.echo(f"warning: {w}", err=True)
        if followed is not None:
            typer.echo(followed_line(followed))
            note = grip_line(followed)
            if note is not None:
                typer.echo(note, err=note.startswith("warning:"))
        if run is not None:
            how = "with LQR feedback" if feedback else "open loop"
            start = f" from an offset of {offset:g}" if offset else ""
            typer.echo(f"replay ({how}{start}): the last axle strays at most {info['max_deviation']:.3g} from the "
                       f"path ({info['max_rel_deviation']:.2e} of its length), {info['final_deviation']:.3g} at the end"
                       + ("; reversing is unstable without feedback" if info["direction"] == "reverse" and not feedback
                          else ""))
        for label, p in (("plan", out), ("figure", plot)):
            if p is not None:
                typer.echo(f"{label}: {p}")

    def optimal():
        from .. import presets as real
        from ..plan.optimal import scene
        from ..plan.pipeline import SEARCH_CHOICES, plan_scene

        # the flat planner's flags have no meaning here: refuse them rather than ignore them
        flat_only = {"--waypoints": waypoints, "--maneuver": maneuver, "--width": width, "--length": length,
                     "--radius": radius, "--lead": lead, "--depth": depth, "--direction": direction, "--speed": speed,
                     "--duration": duration, "--ramp": ramp, "--dt": dt}
        given = [flag for flag, value in flat_only.items() if value is not None]
        if given:
            raise NTrailerError(f"{given[0]} shapes a flat plan; --method optimal takes its path, speed and timing "
                                "from the scene (its [objective] and [limits])", field=given[0].lstrip("-").replace(
                                    "-", "_"), value=flat_only[given[0]], allowed="--method flat, or leave it out")
        if model is not None and model not in ("inertial", "kinematic"):
            raise NTrailerError(f"--model {model!r}: inertial or kinematic", field="model", value=model,
                                allowed="inertial, kinematic")
        file = sc.load_scenario(config) if config is not None else None
        if preset is not None and (file or {}).get("vehicle"):
            raise NTrailerError("give --preset or a --config with [vehicle], not both (which convoy would plan?)",
                                field="preset", value=preset, allowed="--preset, or --config's [vehicle]")
        vehicle = real.preset(preset) if preset is not None else sc.build_vehicle(file)
        passive = sc.build_inputs((file or {}).get("inputs"), vehicle.n, steered=vehicle.steered, passive=True)
        check_output(out, overwrite=overwrite, suffixes=(".nc", ".xml"), field="out")
        check_output(plot, overwrite=overwrite, suffixes=(".png", ".pdf", ".svg"), field="plot")
        commonroad = scene_file is not None and scene_file.suffix.lower() == ".xml"
        if scene_file is not None and scene_name is not None:
            raise NTrailerError("give --scene or --scene-file, not both", field="scene", value=scene_name,
                                allowed="one of them")
        if commonroad:
            from ..plan.commonroad import read_scenario

            problem = read_scenario(scene_file, vehicle)  # (a warning for dynamic obstacles it leaves out)
        elif scene_file is not None:
            from ..plan.optimal import load_scene

            problem = load_scene(scene_file, vehicle)
        else:
            problem = scene(scene_name or "reverse-into-bay", vehicle, margin=margin, max_force=max_force,
                            max_speed=max_speed, steer_reserve=steer_reserve, friction=friction)
        flags = {"margin": margin, "max_force": max_force, "max_speed": max_speed, "steer_reserve": steer_reserve,
                 "friction": friction}
        overrides = {k: float(v) for k, v in flags.items() if v is not None}
        if scene_file is not None and overrides:  # a flag overrides that key of the file's [limits]
            named = {"margin": "jackknife"}
            problem = dataclasses.replace(problem, limits=dataclasses.replace(
                problem.limits, **{named.get(k, k): v for k, v in overrides.items()}))
            if not quiet:
                typer.echo("limits from the command line over the scene file's: " + ", ".join(
                    f"{k} = {v:g}" for k, v in overrides.items()), err=True)
        if model is not None:  # the flag over a scene file's [objective] model
            problem = dataclasses.replace(problem, model=model)
        planned_on = problem.model
        if planned_on == "kinematic" and replay_:
            raise NTrailerError("--replay follows a plan with its own traction on the inertial model; a kinematic plan "
                                "has none (plan on --model inertial to replay it)", field="replay", value=True,
                                allowed="no --replay with a kinematic plan")
        if not quiet:
            typer.echo(f"planning {problem.name} for n = {vehicle.n} (IPOPT; a first solve takes seconds)", err=True)
        check_replay()
        if feedback == "time":
            raise NTrailerError("--feedback time (LQR gains at the plan's clock) replays flat plans; an optimal plan "
                                "is followed along its path: --feedback path", field="feedback", value="time",
                                allowed="path")
        mode = "auto" if search is None else search
        if mode not in SEARCH_CHOICES:
            raise NTrailerError(f"--search {mode!r}: one of {', '.join(SEARCH_CHOICES)}", field="search", value=mode,
                                allowed=", ".join(SEARCH_CHOICES))
        with Stages("planning", enabled=show_progress(quiet)) as said:  # each stage as it goes
            stage = None if quiet else said
            ds = plan_scene(vehicle, problem, search_mode=mode, inputs=passive, allow_infeasible=allow_infeasible,
                            progress=stage, **({} if time_limit is None else {"time_limit": time_limit}))
            if scene_file is not None:
                ds.attrs["limits_from_flags"] = json.dumps(overrides)  # what the command line set over the file
            followed = None
            if replay_:  # path following (--feedback path) or the controls open loop, from --offset, with --model-error
                from ..plan.following import follow

                if stage is not None:
                    stage(f"replay: {'following the path' if feedback == 'path' else 'the controls open loop'} on the "
                          f"inertial model ({float(ds.time[-1]):.4g} {spoken('time', vehicle.units)})")
                followed = follow(ds, offset=offset, model_error=model_error, feedback=feedback == "path", mu=mu,
                                  follower=follower, **loop_settings())
            if stage is not None and (out is not None or plot is not None):
                stage("writing " + " and ".join(str(p) for p in (out, plot) if p is not None))
            with atomic_outputs([out, plot], overwrite=overwrite, field=["out", "plot"]) as (tmp_out, tmp_plot):
                if tmp_out is not None and out.suffix.lower() == ".xml":
                    from ..plan.commonroad import write_plan

                    write_plan(ds, tmp_out, scenario=scene_file if commonroad else None, overwrite=True)
                elif tmp_out is not None:
                    write_netcdf(ds, tmp_out)
                if tmp_plot is not None:
                    from ..plot.common import write_figure
                    from ..plot.plan import plot_scene

                    write_figure(plot_scene(ds), tmp_plot, plot.suffix)
        info = json.loads(ds.attrs["optimal"])
        feas = json.loads(ds.attrs["feasibility"])
        replayed = followed_report(followed)
        stages = json.loads(ds.attrs["stages"])
        report = {"method": "optimal", "model": planned_on, "scene": problem.name, "n": vehicle.n, **info, **feas,
                  "replay": replayed,
                  "stages": stages,
                  "units": {k: unit(q, vehicle.units) for k, q in (
                      ("duration", "time"), ("accuracy", "length"), ("open_loop_deviation", "length"),
                      ("max_path_deviation", "length"), ("final_position_error", "length"),
                      ("final_heading_error", "angle"))},
                  "out": str(out) if out else None, "plot": str(plot) if plot else None}
        if json_:
            typer.echo(json.dumps(report))
            return
        typer.echo(f"{problem.name}, n = {vehicle.n}" + (" (kinematic model)" if planned_on == "kinematic" else "")
                   + f": {info['duration']:.4g} {spoken('time', vehicle.units)} on {info['intervals']} "
                   f"intervals ({info['iterations']} IPOPT iterations, {info['solve_s']:.2g} s); collocation error "
                   f"{info['accuracy']:.2g}, open loop the controls stray {info['open_loop_deviation']:.2g}"
                   + ("" if feas["feasible"] else "; INFEASIBLE (kept: --allow-infeasible)"))
        for st in stages:
            if st["stage"] == "straight":
                typer.echo(f"from the straight-line start: {st['failed'].split(';')[0]}" if "failed" in st else
                           f"from the straight-line start: objective {st['objective']:.4g} ({st['seconds']:.2g} s)")
            elif st["stage"] == "search" and "failed" in st:
                typer.echo(f"search: {st['failed'].split(';')[0]}")
            elif st["stage"] == "search":
                typer.echo(f"search: a path of {st['length']:.4g} with {st['cusps']} direction change(s), "
                           f"{st['expansions']} expansions, {st['seconds']:.2g} s"
                           + ("; the plan from it is kept" if "search" in ds.attrs else
                              "; the straight start's plan is kept (the better)"))
        if followed is not None:
            typer.echo(followed_line(followed))
            note = grip_line(followed)
            if note is not None:
                typer.echo(note, err=note.startswith("warning:"))
        for label, p in (("plan", out), ("figure", plot)):
            if p is not None:
                typer.echo(f"{label}: {p}")

    run_guarded(body)


def followed_report(followed) -> dict | None:
    """The replay's record for --json: how it was driven and how far it strayed (None: no such replay)."""
    if followed is None:
        return None
    out = {k: followed.attrs[k] for k in ("feedback", "offset", "model_error", "geometry_error", "max_path_deviation",
                                          "final_position_error", "final_heading_error")}
    if "loop" in followed.attrs:
        out["loop"] = json.loads(followed.attrs["loop"])
    if "mu" in followed.attrs:  # the grip check
        out["grip"] = {"mu": followed.attrs["mu"], "max_utilisation": followed.attrs["max_utilisation"],
                       "first_skid": json.loads(followed.attrs["first_skid"]),
                       "skid_speed_factor": followed.attrs.get("skid_speed_factor")}
    return out


def followed_line(followed) -> str:
    a = followed.attrs
    how = "path following" if a["feedback"] == "path" else "open loop"
    if a.get("geometry_error"):
        how += f", geometry error +-{a['geometry_error']:.0%}"
    if "loop" in a:  # the closed loop's sensors and actuators
        lp = json.loads(a["loop"])
        se, st = lp["sensors"], lp["steering"]
        how += (f", sensors sigma {se['position']:g}/{se['heading']:g}/{se['articulation']:g} delay {se['delay']}, "
                + (f"joints estimated from {'the pose' if se['joints'] == 'pose' else 'the pose and the last body'}, "
                   if se.get("joints", "encoders") != "encoders" else "")
                + ("antenna on the last body, " if se.get("antenna") == "last" else "")
                + ("filtered, " if se.get("filtered") else "")
                + f"steering {'servo' if lp.get('servo') else 'lag'} {st['tau']:g} delay {st['delay']}"
                + (", readings carried through the delays" if lp.get("predict") else "")
                + f", controller every {lp['period']:g}")
    if a.get("follower") not in (None, "lqr", "none"):
        how += f", follower {a['follower']}"
    if "nmpc" in a:
        t = json.loads(a["nmpc"])
        how += (f", NMPC over {t['horizon']:g} of travel in {t['steps']} steps: {t['solves']} solves, median "
                f"{1e3 * t['median_s']:.1f} ms, worst {1e3 * t['worst_s']:.1f} ms, {t['fallbacks']} fallback(s)")
    return (f"replay ({how}, offset {a['offset']:g}, model error {a['model_error']:+.0%}): the last axle strays at most "
            f"{a['max_path_deviation']:.3g} from the path and ends {a['final_position_error']:.3g} and "
            f"{a['final_heading_error']:.3g} rad from the goal")


def grip_line(followed) -> str | None:
    """The replay's grip in one line: a ``warning:`` where an axle skids, else how much grip it used (None: no
    check)."""
    a = followed.attrs
    if "mu" not in a:
        return None
    skid = json.loads(a["first_skid"])
    if skid is not None:
        return (f"warning: {skid['axle']}'s axle skids at t = {skid['time']:.4g} (its side force {skid['utilisation']:.3g} "
                f"times mu = {a['mu']:g} times its load)")
    faster = a.get("skid_speed_factor")
    return (f"grip: at most {a['max_utilisation']:.0%} of mu = {a['mu']:g} times each axle's load"
            + (f" (the same maneuver {faster:.3g} times faster would skid)" if faster else ""))
