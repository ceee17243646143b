"""Units that follow the vehicle (ntrailer.units): an SI vehicle's files, figures, text and JSON say m, m/s, N, J, s;
a unit-free one's keep the base quantities' words; every NetCDF unit string parses as CF tools parse it (cf-units,
UDUNITS-2), and its dimension is the variable's."""

from __future__ import annotations

import csv
import json

import netCDF4
import numpy as np
import pytest
from typer.testing import CliRunner

from ntrailer import Inputs, State, convoy, simulate
from ntrailer.cli import app
from ntrailer.presets import preset
from ntrailer.schema import VARIABLES
from ntrailer.units import QUANTITIES, SI, UNIT_FREE, netcdf_attrs, system_of, unit

cf_units = pytest.importorskip("cf_units")

#: Each quantity's dimension written independently of ntrailer.units, in UDUNITS-2's base units.
DIMENSION = {"length": "m", "time": "s", "mass": "kg", "speed": "m s-1", "acceleration": "m s-2", "angle": "rad",
             "angular_rate": "s-1", "angular_acceleration": "s-2", "force": "kg m s-2", "torque": "kg m2 s-2",
             "energy": "kg m2 s-2", "power": "kg m2 s-3", "inertia": "kg m2", "curvature": "m-1",
             "damping": "kg s-1", "dimensionless": "1"}

runner = CliRunner(env={"COLUMNS": "250", "NO_COLOR": "1"})


def _words_as_si(words: str) -> str:
    """A unit-free unit's words read with the base quantities replaced by their SI units."""
    return words.replace("length", "m").replace("time", "s").replace("mass", "kg").replace("^", "")


@pytest.mark.parametrize("quantity", sorted(QUANTITIES))
def test_each_quantity_s_si_unit_and_words_have_its_dimension(quantity):
    si = cf_units.Unit(unit(quantity, SI))
    assert si.is_convertible(cf_units.Unit(DIMENSION[quantity])), quantity
    # the unit-free words name the same dimension (read with m, s, kg for length, time, mass)
    words = cf_units.Unit(_words_as_si(unit(quantity, UNIT_FREE)))
    assert words.is_convertible(si), quantity
    if quantity not in ("angle", "angular_rate", "angular_acceleration"):  # rad / s and 1 / s are convertible
        assert words.convert(1.0, si) == pytest.approx(1.0)


@pytest.fixture(scope="module")
def si_run():
    """A preset (SI) driven with traction and steering, side forces recorded."""
    return simulate(preset("car-caravan"), State(s=2.0, alpha=[0.0]), 3.0, dt=0.5,
                    inputs=Inputs(steer=0.1, force=400.0), lateral_forces=True)


def _netcdf_units(path):
    """Every variable's (and coordinate's) attributes as the netCDF4 library reads them from the file."""
    with netCDF4.Dataset(path) as nc:
        return {name: {k: var.getncattr(k) for k in var.ncattrs()} for name, var in nc.variables.items()}, \
            {k: nc.getncattr(k) for k in nc.ncattrs()}


def test_an_si_run_s_file_says_si_units_every_one_cf_valid_and_records_its_preset(si_run, tmp_path):
    path = si_run.ntrailer.save(tmp_path / "si.nc")
    variables, attrs = _netcdf_units(path)
    assert attrs["unit_system"] == "SI" and attrs["preset"] == "car-caravan"
    assert variables["time"]["units"] == "s"
    checked = 0
    for name, (_, _, quantity) in VARIABLES.items():
        if name not in variables:
            continue
        u = variables[name]["units"]
        assert cf_units.Unit(u).is_convertible(cf_units.Unit(DIMENSION[quantity])), (name, u)
        assert "quantity" not in variables[name]
        checked += 1
    assert checked >= 17 and {variables[k]["units"] for k in ("force", "lateral_force", "energy", "u", "x")} == \
        {"N", "J", "m/s", "m"}
    # the file reads back as the same SI preset
    from ntrailer.io import load_trajectory
    from ntrailer.schema import vehicle_of

    v = vehicle_of(load_trajectory(path))
    assert v.units == "SI" and v.preset == "car-caravan" and v == preset("car-caravan")


def test_a_unit_free_run_s_file_is_cf_valid_and_keeps_the_words(tmp_path):
    run = simulate(convoy(2), State(1.0, 0.2, [0.1, 0.0]), 1.0, dt=0.5, inputs=Inputs(force=0.1))
    variables, attrs = _netcdf_units(run.ntrailer.save(tmp_path / "free.nc"))
    assert attrs["unit_system"] == "unit-free" and "preset" not in attrs
    for name in run.data_vars:
        a = {k: v for k, v in variables[name].items() if k != "_FillValue"}
        cf_units.Unit(a["units"])  # parses
        quantity = VARIABLES[name][2]
        assert a == {"long_name": VARIABLES[name][1], **netcdf_attrs(quantity)}
        if a["units"] == "1":  # a scaled number whose words say what it is
            assert a["quantity"] == unit(quantity) and cf_units.Unit(_words_as_si(a["quantity"])).is_convertible(
                cf_units.Unit(DIMENSION[quantity]))
    assert variables["alpha"]["units"] == "rad" and variables["u"]["quantity"] == "length / time"


def test_a_changed_preset_stays_si_but_is_no_longer_the_preset():
    v = preset("car-caravan").replace(mass=[1700.0, 1300.0])
    assert v.units == "SI" and v.preset is None
    run = simulate(v, State(s=1.0, alpha=[0.0]), 0.5, dt=0.5)
    assert run.attrs["unit_system"] == "SI" and "preset" not in run.attrs and system_of(run) == "SI"


def test_figures_say_si_units_for_an_si_run_and_the_words_for_a_unit_free_one(si_run):
    import matplotlib.pyplot as plt

    fig = si_run.ntrailer.plot()
    labels = [a.get_xlabel() for a in fig.axes] + [a.get_ylabel() for a in fig.axes]
    assert "x (m)" in labels and "u (m/s)" in labels and "time (s)" in labels
    assert not any("length" in s for s in labels)
    plt.close(fig)
    fig = simulate(convoy(1), State(1.0, 0.2, [0.1]), 1.0, dt=0.5).ntrailer.plot()
    labels = [a.get_xlabel() for a in fig.axes] + [a.get_ylabel() for a in fig.axes]
    assert "x (length units)" in labels and "u (length / time)" in labels
    plt.close(fig)


def test_the_command_line_says_s_and_j_for_a_preset_and_its_json_names_the_system(tmp_path):
    res = runner.invoke(app, ["simulate", "--preset", "car-caravan", "--t-final", "1", "--steer", "0.1", "--force", "100",
                              "--out", str(tmp_path / "c.nc"), "--quiet"])
    assert res.exit_code == 0, res.output
    line = res.output.splitlines()[0]
    assert "t = 1 s," in line and line.split("energy ")[1].split(",")[0].endswith(" J"), line
    res = runner.invoke(app, ["simulate", "--preset", "car-caravan", "--t-final", "1", "--json", "--quiet"])
    info = json.loads(res.output)
    assert info["units"] == {"t_final": "s", "energy_initial": "J", "energy_final": "J", "unit_system": "SI"}
    res = runner.invoke(app, ["simulate", "--n", "1", "--t-final", "1", "--quiet"])
    assert res.exit_code == 0 and " J" not in res.output and "t = 1," in res.output, res.output
    # the table says the units too
    res = runner.invoke(app, ["export", str(tmp_path / "c.nc"), "--to", "csv"])
    assert res.exit_code == 0, res.output
    with open(tmp_path / "c.csv", newline="") as fh:
        header = next(csv.reader(fh))
    assert header[:2] == ["time [s]", "u [m/s]"] and "force [N]" in header and "energy [J]" in header


def test_an_si_plan_s_json_and_text_say_si_units(tmp_path):
    from ntrailer.plan import plan, summarize
    from ntrailer.plan.maneuvers import lane_change

    on_axle = preset("car-caravan").replace(hitch_offset=[0.0])  # flat outputs (spec §12) need it; still SI
    ds = plan(on_axle, lane_change(width=3.0, length=30.0), speed=2.0, dt=0.5)
    info = summarize(ds).to_dict()
    assert info["units"]["path_length"] == "m" and info["units"]["max_abs_force"] == "N"
    assert info["units"]["duration"] == "s" and info["units"]["max_abs_steer_rate"] == "rad/s"
    feas = json.loads(ds.attrs["feasibility"])
    assert {row["units"] for row in feas["limits"].values()} <= {"rad", "rad/s", "N", "m/s", "m"}
    assert np.isfinite(info["path_length"])


def test_a_vehicle_file_states_its_system_and_a_wrong_one_is_named(tmp_path):
    from ntrailer import Vehicle
    from ntrailer.errors import NTrailerError

    path = tmp_path / "v.toml"
    path.write_text('[vehicle]\nunits = "SI"\nmass = [1000.0]\ninertia = [500.0]\n')
    assert Vehicle.from_toml(path).units == "SI"
    path.write_text('[vehicle]\nunits = "imperial"\nmass = [1000.0]\ninertia = [500.0]\n')
    with pytest.raises(NTrailerError, match=r"`units` must be one of 'unit-free', 'SI'; got 'imperial'"):
        Vehicle.from_toml(path)
    res = runner.invoke(app, ["simulate", "--config", str(path), "--t-final", "1", "--quiet"])
    assert res.exit_code == 2 and res.output.startswith("error:") and "units" in res.output, res.output
