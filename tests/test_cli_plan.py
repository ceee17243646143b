"""`ntrailer plan`: maneuvers and waypoints to a plan file, a figure and a replay; every bad input."""

import json

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

from ntrailer.cli import app

runner = CliRunner(env={"COLUMNS": "250", "NO_COLOR": "1"})


def run(*args):
    return runner.invoke(app, ["plan", *map(str, args)])


def test_lane_change_to_file_figure_and_replay(tmp_path):
    out, fig = tmp_path / "plan.nc", tmp_path / "plan.png"
    res = run("--maneuver", "lane-change", "--width", 3, "--length", 30, "--duration", 60, "--out", out,
              "--plot", fig, "--replay", "--json", "--quiet")
    assert res.exit_code == 0, res.output
    info = json.loads(res.stdout)
    assert info["n"] == 3 and info["duration"] == 60 and info["direction"] == "forward"
    assert 30 < info["path_length"] < 30.5  # longer than the road by the sideways shift
    assert len(info["max_abs_alpha"]) == 3 and info["max_abs_force"] > 0 and info["max_abs_torque"] > 0
    assert info["max_rel_deviation"] < 1e-6 and info["input_interpolation_error"] < 1e-10
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with xr.open_dataset(out) as ds:
        assert float(np.max(np.abs(ds.force))) == pytest.approx(info["max_abs_force"])
        assert float(ds.axle_y[-1, -1]) == pytest.approx(3.0, abs=1e-10)
    anim = tmp_path / "plan.gif"
    res = runner.invoke(app, ["animate", str(out), "--plot", str(anim), "--frames", "5", "--quiet"])
    assert res.exit_code == 0, res.output and anim.exists()


def test_waypoints_and_the_scenario_vehicle(tmp_path):
    (tmp_path / "path.csv").write_text("x,y\n0,0\n8,0\n16,2\n24,2\n")
    (tmp_path / "truck.toml").write_text(
        "[vehicle]\nmass = [2.0, 1.0]\ninertia = [0.6, 0.3]\ncom = [0.4, 0.0]\ndrawbar = [1.5]\n"
        "[inputs]\naxle_drag = 0.05\n")
    res = run("--config", tmp_path / "truck.toml", "--waypoints", tmp_path / "path.csv", "--speed", 2, "--json")
    assert res.exit_code == 0, res.output
    info = json.loads(res.stdout)
    assert info["n"] == 1 and info["max_deviation"] is None
    assert info["duration"] == pytest.approx(info["path_length"] / (2 * 0.75))  # ramps of 25 % at each end
    res = run("--config", tmp_path / "truck.toml", "--maneuver", "reverse-into-bay", "--replay")
    assert res.exit_code == 0, res.output
    assert "reverse" in res.output and "reversing is unstable without feedback" in res.output


def test_feedback_by_the_path_or_by_the_clock_replays_a_reversing_plan(tmp_path):
    """--feedback time (LQR at the plan's clock) brings the reversing convoy back onto its plan, which open loop
    does not; --feedback path (path following) keeps it within its offset, on a heavier vehicle than the plan's."""
    base = ["--maneuver", "reverse-into-bay", "--replay", "--offset", "0.1", "--json", "--quiet"]
    open_loop = json.loads(run(*base).stdout)
    by_clock = json.loads(run(*base, "--feedback", "time").stdout)
    res = run(*base, "--feedback", "path", "--model-error", "0.2")
    assert res.exit_code == 0, res.output
    by_path = json.loads(res.stdout)["replay"]
    assert by_path["feedback"] == "path" and by_path["model_error"] == 0.2 and by_path["offset"] == 0.1
    assert open_loop["final_deviation"] > 0.09  # open loop keeps (at least) the offset it started from
    assert by_clock["final_deviation"] < 1e-3
    assert by_path["max_path_deviation"] <= 0.1 + 1e-6 and by_path["final_position_error"] < 0.15
    text = run(*base[:-2], "--feedback", "path").output
    assert "replay (path following, offset 0.1, model error +0%)" in text


@pytest.mark.parametrize("files, args, needle", [
    ({"p.csv": "x,z\n0,0\n1,1\n"}, ["--waypoints", "p.csv"], "lacks column(s) ['y']"),
    ({"p.csv": "x,y\n0,0\n1,1\n1,1\n"}, ["--waypoints", "p.csv"], "rows 1 and 2 are the same point"),
    ({"p.csv": "x,y\n0,0\nfar,1\n"}, ["--waypoints", "p.csv"], "line 3, column 'x' (column 1): 'far' is not a number"),
    ({"p.csv": "x,y\n0,0\n5,1\n"}, ["--waypoints", "p.csv", "--maneuver", "u-turn"], "not both"),
    ({"p.csv": "x,y\n0,0\n5,1\n"}, ["--waypoints", "p.csv", "--radius", "2"], "`radius` shapes a maneuver"),
    ({}, ["--maneuver", "parallel-park"], "'parallel-park' is not one of 'lane-change', 'u-turn', 'reverse-into-bay'"),
    ({}, ["--maneuver", "lane-change", "--depth", "3"], "`depth` does not apply to the lane-change maneuver"),
    ({}, ["--direction", "up"], "'up' is not one of 'forward', 'reverse'"),
    ({}, ["--maneuver", "loop"], "'loop' is not one of 'lane-change', 'u-turn', 'reverse-into-bay'"),
    ({}, ["--speed", "1", "--duration", "5"], "not given together with `speed`"),
    ({}, ["--feedback", "time"], "--feedback, --offset and --model-error shape the replay: add --replay"),
    ({}, ["--model-error", "0.2"], "--feedback, --offset and --model-error shape the replay: add --replay"),
    ({}, ["--replay", "--feedback", "time", "--model-error", "0.2"], "--model-error replays by path following"),
    ({}, ["--method", "optimal", "--replay", "--feedback", "time"], "--feedback time (LQR gains at the plan's clock)"),
    ({}, ["--maneuver", "u-turn", "--radius", "1", "--margin", "0.6"], "jack-knifes at t ="),
    ({"v.toml": "[vehicle]\nmass = [2, 1]\ninertia = [1, 1]\ncom = [0, 0]\ndrawbar = [1]\nhitch_offset = [0.5]\n"},
     ["--config", "v.toml"], "needs an on-axle convoy: hitch_offset[1] = 0.5"),
    ({"v.toml": "[inputs]\nforce = 2.0\n"}, ["--config", "v.toml"], "`inputs.force` sets what a plan finds"),
    ({"v.toml": "[inputs]\nschedule = 's.csv'\n"}, ["--config", "v.toml"], "`inputs.schedule` sets what a plan finds"),
    ({}, ["--width", "1e29"], "more than 1e+06 times as wide as it is long"),
    ({}, ["--search", "on"], "--search, --model and --time-limit plan with --method optimal"),
    ({}, ["--model", "kinematic"], "--search, --model and --time-limit plan with --method optimal"),
    ({}, ["--friction", "0.8"], "--friction, --search, --model and --time-limit plan with --method optimal"),
    ({}, ["--method", "optimal", "--preset", "car-caravan", "--friction", "-1"], "`friction`"),
    ({}, ["--method", "optimal", "--model", "bicycle"], "--model 'bicycle': inertial or kinematic"),
    ({}, ["--method", "optimal", "--model", "kinematic", "--replay"], "a kinematic plan has none"),
    ({}, ["--mu", "0.5"], "--mu checks the grip of a replay: add --replay"),
    ({}, ["--replay", "--feedback", "path", "--mu", "-1"], "--mu -1.0: the friction coefficient must be > 0"),
    ({}, ["--replay", "--mu", "0.5"], "--mu checks the grip of a replay by path following"),
    ({}, ["--sensor-noise", "0.1,0,0"], "shape the closed loop of a replay by path following"),
    ({}, ["--replay", "--feedback", "path", "--sensor-noise", "0.1"], "three standard deviations"),
    ({}, ["--replay", "--feedback", "path", "--steer-lag", "-1"], "`actuator.tau`"),
    ({}, ["--joints", "last"], "shape the closed loop of a replay by path following"),
    ({}, ["--replay", "--feedback", "path", "--joints", "lidar"], "'lidar' is not one of"),
    ({}, ["--geometry-error", "0.2"], "shape the closed loop of a replay by path following"),
    ({}, ["--predict"], "shape the closed loop of a replay by path following"),
    ({}, ["--control-period", "0.05"], "shape the closed loop of a replay by path following"),
    ({}, ["--replay", "--feedback", "path", "--predict"], "--predict turns the wheels as the steering servo does"),
    ({}, ["--replay", "--feedback", "path", "--control-period", "0"], "--control-period 0.0"),
    ({}, ["--replay", "--feedback", "path", "--antenna", "roof"], "'roof' is not one of"),
    ({}, ["--replay", "--feedback", "path", "--steering", "servo"], "a steering servo turns a steered tractor's"),
    ({}, ["--replay", "--feedback", "path", "--geometry-error", "1.5"], "`geometry_error`"),
    ({}, ["--method", "optimal", "--preset", "car-caravan", "--search", "maybe"], "--search 'maybe': one of auto, on, off"),
])
def test_bad_input_is_one_clear_line_and_nothing_is_written(tmp_path, files, args, needle):
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    args = [str(tmp_path / a) if a in files else a for a in args]
    out, fig = tmp_path / "plan.nc", tmp_path / "plan.png"
    res = run(*args, "--out", out, "--plot", fig)
    assert res.exit_code == 2, res.output
    assert needle in res.output, res.output
    assert not out.exists() and not fig.exists()
    assert [p.name for p in tmp_path.iterdir()] == sorted(files) or set(p.name for p in tmp_path.iterdir()) == set(files)


SHORT_SCENE = """name = "short"
[start]
x = 0.0
y = 0.0
theta = 0.0
alpha = [0.0]
[goal]
x = 12.0
y = 0.0
heading = 0.0
[limits]
max_force = 3000.0
max_speed = 2.0
margin = 0.3
steer_reserve = 0.0
"""


def test_every_limit_flag_overrides_its_key_of_a_scene_file_and_says_so(tmp_path):
    scene = tmp_path / "short.toml"
    scene.write_text(SHORT_SCENE)
    out = tmp_path / "plan.nc"
    flags = {"margin": 0.25, "max_force": 1500.0, "max_speed": 0.5, "steer_reserve": 0.1, "friction": 0.8}
    res = run("--method", "optimal", "--preset", "car-caravan", "--scene-file", scene, "--out", out, "--quiet",
              *[a for k, v in flags.items() for a in (f"--{k.replace('_', '-')}", v)])
    assert res.exit_code == 0, res.output
    with xr.open_dataset(out) as ds:
        limits = json.loads(ds.attrs["scene"])["limits"]
        assert json.loads(ds.attrs["limits_from_flags"]) == flags
        assert limits["margin"] == flags["margin"] and limits["max_force"] == flags["max_force"]
        assert limits["max_speed"] == flags["max_speed"] and limits["steer_reserve"] == flags["steer_reserve"]
        assert limits["friction"] == flags["friction"] and "grip" in json.loads(ds.attrs["feasibility"])["limits"]
        # the plan obeys them: every axle at most 0.5 m/s (the file said 2), the traction within 1500 N
        assert float(np.max(np.abs(ds.axle_speed))) <= 0.5 + 1e-6
        assert float(np.max(np.abs(ds.force))) <= 1500.0 + 1e-6
    res = run("--method", "optimal", "--preset", "car-caravan", "--scene-file", scene, "--out", tmp_path / "b.nc",
              "--quiet")
    assert res.exit_code == 0, res.output
    with xr.open_dataset(tmp_path / "b.nc") as ds:
        assert json.loads(ds.attrs["limits_from_flags"]) == {}
        assert json.loads(ds.attrs["scene"])["limits"]["max_speed"] == 2.0  # the file's own


@pytest.mark.parametrize("flag,value", [("--speed", 2), ("--width", 3), ("--waypoints", "nowhere.csv"), ("--dt", 0.1),
                                        ("--ramp", 0.2), ("--maneuver", "u-turn")])
def test_a_flat_plan_flag_is_refused_with_the_optimal_method(tmp_path, flag, value):
    res = run("--method", "optimal", "--preset", "car-caravan", flag, value, "--out", tmp_path / "p.nc", "--quiet")
    assert res.exit_code == 2 and res.output.strip().startswith(f"error: {flag} shapes a flat plan"), res.output
    assert not (tmp_path / "p.nc").exists()


def test_preset_and_a_config_vehicle_together_are_refused(tmp_path):
    cfg = tmp_path / "v.toml"
    cfg.write_text("[vehicle]\nn = 1\n")
    res = run("--method", "optimal", "--preset", "car-caravan", "--config", cfg, "--quiet")
    assert res.exit_code == 2 and "--preset or a --config with [vehicle]" in res.output


def test_a_margin_of_zero_is_zero():
    from ntrailer import presets
    from ntrailer.plan.optimal import scene

    assert scene("reverse-into-bay", presets.preset("car-caravan"), margin=0.0).limits.jackknife == 0.0


def test_an_optimal_plan_piped_says_each_stage_as_it_goes_and_quiet_says_none(tmp_path):
    """Piped (no terminal), every stage is one stderr line written before the result: stdout and stderr share one
    pipe here, so their order is the order the command wrote them in."""
    import subprocess
    import sys

    args = [sys.executable, "-m", "ntrailer.cli", "plan", "--method", "optimal", "--preset", "car-caravan",
            "--scene", "loading-dock", "--replay", "--feedback", "path", "--out", str(tmp_path / "p.nc")]
    res = subprocess.run(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300)
    assert res.returncode == 0, res.stdout
    lines = res.stdout.splitlines()
    result = next(i for i, line in enumerate(lines) if line.startswith("loading-dock, n = 1:"))
    stages = [i for i, line in enumerate(lines) if line.startswith("  ")]
    said = [lines[i].strip() for i in stages]
    assert any(s.startswith("optimal plan") for s in said) and any(s.startswith("mesh of ") for s in said)
    assert any(s.startswith("replay: following the path") for s in said) and said[-1].startswith("writing ")
    assert max(stages) < result  # every stage said before the result
    quiet = subprocess.run(args[:-2] + ["--quiet"], capture_output=True, text=True, timeout=300)
    assert quiet.returncode == 0 and quiet.stderr == "", quiet.stderr
