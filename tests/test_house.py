"""The house (the architecture issue): library rules live in the library, and the names of the layout.

Each rule here used to be checked by one front-end only (the command line); the library now refuses the
same misuse from Python, the command line and the explorer alike.
"""

import warnings

import pytest

from ntrailer import NTrailerError, convoy
from ntrailer.plan import plan
from ntrailer.plan.maneuvers import path_from
from ntrailer.symbolic.display import derive_seconds, derived_equations


def test_a_path_is_waypoints_or_a_maneuver_not_both():
    with pytest.raises(NTrailerError, match="not both"):
        path_from(waypoints=[[0, 0], [5, 0]], maneuver="u-turn")
    with pytest.raises(NTrailerError, match="`radius` shapes a maneuver"):
        path_from(waypoints=[[0, 0], [5, 0]], radius=3.0)
    for bad in ("", ["u-turn"], 3):
        with pytest.raises(NTrailerError, match="`maneuver` must be one of"):
            path_from(maneuver=bad)
    with pytest.raises(NTrailerError, match="`radius` does not apply to the lane-change"):
        path_from(maneuver="lane-change", radius=3.0)
    assert path_from().describe()["maneuver"] == "lane-change"


def test_plan_takes_a_path_object_and_names_what_it_got():
    with pytest.raises(NTrailerError):
        plan(convoy(1, a=0.0), "lane-change")


def test_the_symbolic_forms_are_checked_by_the_library():
    for fn in (lambda: derived_equations(1, form="short"), lambda: derive_seconds(1, "short")):
        with pytest.raises(NTrailerError, match="`form` must be one of"):
            fn()


def test_the_deprecated_names_are_gone_and_io_saves_vehicles(tmp_path):
    # Vehicle.to_toml, Vehicle.params and the old module names were deprecated for a release (CHANGELOG.md)
    import importlib

    from ntrailer import Vehicle
    from ntrailer.io import save_vehicle

    v = convoy(2)
    assert not hasattr(v, "to_toml") and not hasattr(v, "params")
    for old in ("ntrailer.inputs", "ntrailer.forces", "ntrailer.signals", "ntrailer.explorer.drive"):
        with pytest.raises(ModuleNotFoundError):
            importlib.import_module(old)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        save_vehicle(v, tmp_path / "b.toml")
    assert Vehicle.from_toml(tmp_path / "b.toml") == v


def test_a_path_that_reverses_is_refused_saying_where(tmp_path):
    from typer.testing import CliRunner

    from ntrailer.cli import app
    from ntrailer.plan import Waypoints

    with pytest.raises(NTrailerError, match=r"reverses \(a cusp\) between t = .* near \(") as info:
        plan(convoy(3, a=0.0), Waypoints([[0, 0], [10, 0], [5, 0], [20, 0]]))
    assert info.value.field == "path"
    (tmp_path / "cusp.csv").write_text("x,y\n0,0\n10,0\n5,0\n20,0\n")
    res = CliRunner(env={"COLUMNS": "250"}).invoke(app, ["plan", "--waypoints", str(tmp_path / "cusp.csv"), "--replay",
                                                         "--out", str(tmp_path / "gc.nc")])
    assert res.exit_code == 2 and "reverses (a cusp)" in res.output, res.output
    assert not (tmp_path / "gc.nc").exists()
    # a path that bends but never reverses is planned
    ok = plan(convoy(3, a=0.0), Waypoints([[0, 0], [10, 0], [15, 3], [20, 3]]))
    assert ok.sizes["time"] > 1


def test_waypoints_that_are_not_numbers_are_refused_by_name():
    from ntrailer.plan import Waypoints

    with pytest.raises(NTrailerError, match="`waypoints` must be"):
        Waypoints([["a", "b"], [1, 2]])


def test_python_api_misuse_gets_a_clear_error():
    import numpy as np

    from ntrailer import Inputs, State, Vehicle, simulate
    from ntrailer.ensemble import ensemble

    for bad in (lambda: Vehicle(mass=np.array(1.0), inertia=[1.0]),
                lambda: Vehicle(mass={1.0, 2.0}, inertia=[1, 1], drawbar=[1]),
                lambda: Inputs(force={}), lambda: Inputs(force={"amplitude": 1.0}),
                lambda: simulate(convoy(1), State(1, 0, [0]), 0.5, engine="scipy",
                                 inputs=Inputs(force=lambda t, y: "x")),
                lambda: ensemble(convoy(1), "states", 1.0), lambda: ensemble("car", [[1, 0, 0, 0, 0, 0]], 1.0)):
        with pytest.raises(NTrailerError):
            bad()
    # a list of State objects is a list of states
    ds = ensemble(convoy(1), [State(1.0, 0.2, [0.1])] * 2, 1.0)
    assert ds.sizes["trajectory"] == 2


def test_per_body_flags_replace_a_source_form_vehicle_in_the_file(tmp_path):
    from ntrailer.scenario import build_vehicle

    file = {"vehicle": {"n": 2, "M": 1.0, "ell": 2.0}}
    v = build_vehicle(file, {"mass": [1.0, 1.0, 1.0], "inertia": [1.0, 1.0, 1.0], "drawbar": [1.0, 1.5]})
    assert v.mass == (1.0, 1.0, 1.0) and v.drawbar == (1.0, 1.5)
    w = build_vehicle({"vehicle": {"mass": [1.0, 2.0], "inertia": [1.0, 1.0], "drawbar": [1.0]}}, {"n": 1, "M": 3.0})
    assert w.M == 3.0


def test_plan_refuses_the_config_tables_it_does_not_read(tmp_path):
    from typer.testing import CliRunner

    from ntrailer.cli import app

    cfg = tmp_path / "s.toml"
    cfg.write_text("[vehicle]\nn = 1\na = 0.0\n[initial]\nu = 2.0\n")
    res = CliRunner(env={"COLUMNS": "250"}).invoke(app, ["plan", "--config", str(cfg), "--quiet"])
    assert res.exit_code == 2 and "[initial], which plan does not read" in res.output, res.output


def test_dir_of_the_package_is_its_api():
    import ntrailer

    names = dir(ntrailer)
    assert "simulate" in names and "simulate_kinematic" in names
    assert not {"sys", "importlib", "package_version"} & set(names)


def test_one_preset_function_and_the_canonical_vehicles_renamed():
    # ntrailer.presets.preset is the one preset(); the unit-free canonical vehicles are vehicle.BUILT_IN, and the old
    # names (the same words with another kind of value) warn for a release
    from ntrailer import presets, vehicle

    assert presets.preset("car-caravan").wheelbase == 2.7
    assert vehicle.built_in("circles") == convoy(3, a=0.0)
    with pytest.warns(DeprecationWarning, match="built_in"):
        old = vehicle.preset
    assert old is vehicle.built_in
    with pytest.warns(DeprecationWarning, match="BUILT_IN"):
        assert vehicle.PRESETS is vehicle.BUILT_IN
    with pytest.raises(NTrailerError, match="one of") as e:
        vehicle.built_in("car-caravan")
    assert e.value.field == "vehicle"
    with pytest.raises(AttributeError):
        vehicle.no_such_name
