"""The real vehicles (ntrailer.presets): in SI units, with their sources, and the same as their example files."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from ntrailer import presets
from ntrailer.scenario import build_scenario, load_scenario
from ntrailer.simulation import simulate

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("name", sorted(presets.PRESETS))
def test_each_preset_is_its_example_file_and_runs(name):
    v = presets.preset(name)
    s = build_scenario(load_scenario(ROOT / "examples" / f"{name}.toml"))
    for field, want in v.to_dict().items():
        if field == "footprint":  # rows of (front, rear, width)
            assert [list(r) for r in s.vehicle.footprint] == want, field
            continue
        if field == "units":  # a preset is in SI, and its file says so
            assert want == s.vehicle.units == "SI"
            continue
        assert getattr(s.vehicle, field) == pytest.approx(want, rel=1e-9), field
    assert v.steered and 0 < v.steer_max < math.pi / 2 and name in presets.SOURCES and name in presets.FOOTPRINTS
    assert len(presets.FOOTPRINTS[name]) == v.n + 1
    # the example's run: the rear axle turns on the kinematic car's circle, and the energy balance holds
    run = simulate(s.vehicle, s.state, 10.0, inputs=s.inputs)
    assert float(abs(run.omega - run.u * math.tan(float(s.inputs.steer.value)) / v.wheelbase).max()) < 1e-9
    assert float(abs(run.energy - run.energy[0] - run.work).max()) < 1e-9 * float(run.energy.max())


def test_preset_numbers_that_a_regulation_fixes_hold():
    # Directive 96/53/EC: a 40 t articulated vehicle; the European Modular System's 60 t
    assert sum(presets.tractor_semitrailer().mass) == pytest.approx(40_000.0)
    assert sum(presets.truck_dolly_semitrailer().mass) == pytest.approx(60_000.0)
    # Ljungqvist et al. (2019), Table 1: the general 2-trailer's geometry and steering limits
    g = presets.general_2trailer()
    assert (g.wheelbase, g.hitch_offset, g.drawbar, g.steer_max, g.steer_rate_max) == (4.62, (1.66, 0.0), (3.87, 8.0),
                                                                                        0.73, 0.8)
    # the inertias are uniform boxes of the footprints' size order: m (l^2 + w^2) / 12
    assert presets.box_inertia(12.0, 3.0, 1.0) == pytest.approx(10.0)


def test_an_unknown_preset_names_the_known_ones():
    with pytest.raises(Exception, match="car-caravan"):
        presets.preset("bus")


def test_the_guide_lists_every_preset_with_its_sources():
    page = (ROOT / "docs" / "guide" / "steered.md").read_text()
    for name, source in presets.SOURCES.items():
        assert f"``{name}``" in page and source in page, name
