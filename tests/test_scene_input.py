"""A scene file's typos and absurd values: one error naming the key, exit 2, nothing written, before any solve
(each case the reported input, on the reported base scene)."""

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from ntrailer import presets
from ntrailer.cli import app
from ntrailer.errors import NTrailerError
from ntrailer.plan.optimal import load_scene, optimal_plan

BASE = """name = "probe"
[start]
x = 0.0
y = 0.0
theta = 0.0
alpha = [0.0]
[goal]
x = 25.0
y = 0.0
heading = 0.0
alpha = [0.0]
[limits]
max_force = 3000.0
max_speed = 2.0
[objective]
time_weight = 1.0
effort_weight = 0.1
[[obstacles]]
vertices = [[0.0, 5.0], [20.0, 5.0], [20.0, 7.0], [0.0, 7.0]]
"""
GOAL = "[goal]\nx = 25.0\ny = 0.0\nheading = 0.0\nalpha = [0.0]"
START = "theta = 0.0\nalpha = [0.0]"
WALL = "vertices = [[0.0, 5.0], [20.0, 5.0], [20.0, 7.0], [0.0, 7.0]]"
CAR = presets.preset("car-caravan")

CASES = {  # what the file says -> the key the error must name
    "goal alpha of length 3": (GOAL, GOAL.replace("alpha = [0.0]", "alpha = [0.0, 0.0, 0.0]"), "goal.alpha"),
    "start alpha of length 2": (START, "theta = 0.0\nalpha = [0.0, 0.0]", "alpha"),  # the start State's own check
    "goal alpha a string": (GOAL, GOAL.replace("alpha = [0.0]", 'alpha = "zero"'), "goal.alpha"),
    "goal alpha nan": (GOAL, GOAL.replace("alpha = [0.0]", "alpha = [nan]"), "goal.alpha[1]"),
    "goal x a list": (GOAL, GOAL.replace("x = 25.0", "x = [1.0]"), "goal.x"),
    "goal y a list": (GOAL, GOAL.replace("y = 0.0", "y = [1.0]"), "goal.y"),
    "heading a list": (GOAL, GOAL.replace("heading = 0.0", "heading = [1.0]"), "goal.heading"),
    "heading 1e20": (GOAL, GOAL.replace("heading = 0.0", "heading = 1e20"), "goal.heading"),
    "vertices a string": (WALL, 'vertices = "square"', "obstacles[0]"),
    "a vertex at 1e300": (WALL, WALL.replace("[0.0, 7.0]]", "[0.0, 1e300]]"), "obstacles[0]"),
    "5000-digit integer": ("max_force = 3000.0", "max_force = " + "9" * 5000, "scene"),
    "max_torque -1": ("max_speed = 2.0", "max_speed = 2.0\nmax_torque = -1", "max_torque"),
    "max_torque nan": ("max_speed = 2.0", "max_speed = 2.0\nmax_torque = nan", "max_torque"),
    "max_torque for a steered tractor": ("max_speed = 2.0", "max_speed = 2.0\nmax_torque = 500.0", "max_torque"),
    "start alpha 1e300": (START, "theta = 0.0\nalpha = [1e300]", "start.alpha[1]"),
    "both s and u": (START, START + "\ns = 1.0\nu = 1.0", "start.u"),
    "time_weight 1e-300": ("time_weight = 1.0", "time_weight = 1e-300", "time_weight"),
    "a 100,000-character name": ('name = "probe"', 'name = "' + "n" * 100_000 + '"', "name"),
    "1,000 boxes": (WALL, WALL + "".join(f"\n[[obstacles]]\nvertices = [[{x}, 50.0], [{x + 0.5}, 50.0], [{x + 0.5}, "
                                         f"50.5], [{x}, 50.5]]" for x in range(1000)), "obstacles"),
    "a 10,000-vertex circle": (WALL, "vertices = [" + ", ".join(
        f"[{30 + 2 * math.cos(a):.6f}, {20 + 2 * math.sin(a):.6f}]" for a in np.linspace(0, 6.28, 10000)) + "]",
        "obstacles"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_each_bad_scene_value_is_named_before_any_solve(tmp_path, case):
    old, new, key = CASES[case]
    assert old in BASE
    f = tmp_path / "s.toml"
    f.write_text(BASE.replace(old, new))
    with pytest.raises(NTrailerError) as err:
        optimal_plan(CAR, load_scene(f, CAR), max_iter=1)  # max_iter 1: a check that let it through fails fast
    assert err.value.field == key, (err.value.field, str(err.value))


@pytest.mark.parametrize("case", ["goal alpha of length 3", "vertices a string", "5000-digit integer"])
def test_the_command_line_says_one_line_and_writes_nothing(tmp_path, case):
    old, new, key = CASES[case]
    f = tmp_path / "s.toml"
    f.write_text(BASE.replace(old, new))
    out = tmp_path / "plan.nc"
    res = CliRunner().invoke(app, ["plan", "--method", "optimal", "--preset", "car-caravan", "--scene-file", str(f),
                                   "--out", str(out), "--quiet"])
    assert res.exit_code == 2 and res.output.startswith("error:") and len(res.output.strip().splitlines()) == 1
    assert not out.exists()


def test_a_goal_heading_of_two_pi_is_the_goal_straight_ahead(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text("[goal]\nx = 12.0\ny = 0.0\nheading = 6.283185307179586\n[limits]\nmax_speed = 2.0\n")
    ds = optimal_plan(CAR, load_scene(f, CAR))
    assert json.loads(ds.attrs["scene"])["goal"][2] == 0.0
    turned = np.unwrap(ds.heading.values[:, -1])
    assert float(np.max(np.abs(turned))) < 0.1  # no loop: the last body never turns away


@pytest.mark.parametrize("text,field", [("[vehicle]\npreset = []\n", "preset"),
                                        ("[vehicle]\nmass = [[1.0], 1.0]\ninertia = [1.0, 1.0]\ndrawbar = [1.0]\n",
                                         "mass[0]")])
def test_a_scenario_s_vehicle_typo_is_one_line(tmp_path, text, field):
    f = tmp_path / "v.toml"
    f.write_text(text)
    res = CliRunner().invoke(app, ["simulate", "--config", str(f), "--t-final", "1", "--quiet"])
    assert res.exit_code == 2 and res.output.startswith(f"error: `{field}`"), res.output


def test_a_plan_ends_at_its_time_limit_with_one_line(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(BASE)
    res = CliRunner().invoke(app, ["plan", "--method", "optimal", "--preset", "car-caravan", "--scene-file", str(f),
                                   "--time-limit", "0.05", "--out", str(tmp_path / "p.nc"), "--quiet"])
    assert res.exit_code == 2 and res.output.startswith("error: no plan within time_limit = 0.05 s"), res.output
    assert not (tmp_path / "p.nc").exists()
