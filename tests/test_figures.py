"""The source's figures: the numbers they draw, not only that files appear."""

import math

import numpy as np
import pytest
from typer.testing import CliRunner

from ntrailer.analysis.equilibria import equilibria
from ntrailer.cli import app
from ntrailer.plot import thesis


def test_fig_3_2a_marks_the_computed_equilibria():
    fig, data = thesis.fig_3_2a()
    kinds = {(round(e["alpha"], 12), round(e["beta"], 12)): e["kind"] for e in data["equilibria"]}
    pi = round(math.pi, 12)
    assert kinds == {(0.0, 0.0): "stable node", (0.0, pi): "unstable node", (pi, 0.0): "saddle", (pi, pi): "saddle"}
    assert len(data["equilibria"]) == len(equilibria(thesis._a_pos(), 1.0))


def test_fig_3_2b_tends_to_a_straight_line():
    _, data = thesis.fig_3_2b()
    assert abs(data["final_omega"]) < 1e-8 and abs(data["final_alpha"]) < 1e-8


def test_fig_3_3_level_crosses_f_at_the_equilibria():
    _, data = thesis.fig_3_3()
    np.testing.assert_allclose(data["f_at_eq"], data["level"], rtol=1e-13)
    a1, a2 = data["alpha_eq"]
    assert a1 < math.pi / 2 < a2 and a1 + a2 == pytest.approx(math.pi)  # f symmetric about pi/2


def test_fig_3_5_circles_below_at_and_above_E_c():
    _, data = thesis.fig_3_5()
    ell_w = 1.0
    assert data.below.max_u_sin_alpha < ell_w and data.below.alpha_eq is None
    assert data.at.max_u_sin_alpha == pytest.approx(ell_w, abs=1e-4)
    assert data.above.max_u_sin_alpha > ell_w and len(data.above.alpha_eq) == 2


def test_fig_3_6_orbits():
    _, data = thesis.fig_3_6()
    assert data["periodic"]["alpha_end"] > 4 * math.pi  # turns round
    assert data["asymptotic"]["alpha_end"] < math.pi / 2


def test_fig_3_7a_stays_in_its_annulus():
    _, data = thesis.fig_3_7a()
    assert data["motion"] == "quasi-periodic"
    assert data["annulus"][0] - 1e-6 <= data["min_dist"] and data["max_dist"] <= data["annulus"][1] + 1e-6


def test_fig_3_7b_closes_after_q_periods():
    _, data = thesis.fig_3_7b(p=7, q=3)
    assert data["rotation_number"] == pytest.approx(7 / 3, abs=1e-10)
    assert data["closure"] < 1e-8 and data["heading_closure"] < 1e-8 and data["alpha_closure"] < 1e-8


def test_fig_3_7c_tends_to_the_limit_circles():
    _, data = thesis.fig_3_7c()
    for p in data["paths"]:
        assert p["alpha_end"] == pytest.approx(p["alpha_limit"], abs=1e-8)
        assert p["radius_spread"] < 1e-6


@pytest.mark.slow
def test_cli_figures_writes_every_figure(tmp_path):
    res = CliRunner().invoke(app, ["figures", "--plot", str(tmp_path), "--pdf", "--quiet"])
    assert res.exit_code == 0, res.output
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == sorted([f"{n}.png" for n in thesis.FIGURES] + [f"{n}.pdf" for n in thesis.FIGURES])
    res = CliRunner().invoke(app, ["figures", "--plot", str(tmp_path), "--quiet"])
    assert res.exit_code == 2 and "--overwrite" in res.output


def test_nonholonomy_figure_is_drawn_for_the_given_n_and_alpha(tmp_path):
    """The map honours --n and --alpha (alpha_3 matters for n = 4: B_2 perpendicular to B_3), marks the
    point, and keeps an existing figure without --overwrite."""
    import math

    from typer.testing import CliRunner

    from ntrailer.analysis.nonholonomy import nonholonomy
    from ntrailer.cli import app
    from ntrailer.plot.nonholonomy import plot_degree_map

    alpha = [0.3, 0.2, math.pi / 2, 0.1]
    fig, data = plot_degree_map(4, alpha, samples=16)
    g, D = data["grid"], data["degree"]
    assert data["rest"] == alpha[2:] and data["point"] == (0.3, 0.2)
    for i, j in ((0, 0), (3, 7), (8, 12), (15, 4)):
        assert D[j, i] == nonholonomy(4, [g[i], g[j], math.pi / 2, 0.1]).degree
    _, other = plot_degree_map(4, [0.3, 0.2, 0.3, 0.1], samples=16)
    assert (other["degree"] != D).any(), "alpha_3 = pi/2 must change the map for n = 4"
    out = tmp_path / "deg.png"
    res = CliRunner().invoke(app, ["nonholonomy", "--n", "4", "--alpha", "0.3,0.2,pi/2,0.1", "--plot", str(out)])
    assert res.exit_code == 0, res.output
    before = out.read_bytes()
    res = CliRunner().invoke(app, ["nonholonomy", "--n", "4", "--alpha", "0.3,0.2,0.3,0.1", "--plot", str(out)])
    assert res.exit_code == 2 and "--overwrite" in res.output and out.read_bytes() == before
    res = CliRunner().invoke(app, ["nonholonomy", "--n", "1", "--alpha", "0.3", "--plot", str(tmp_path / "x.png")])
    assert res.exit_code == 2 and "n >= 2" in res.output


def test_snapshots_are_spaced_by_distance_none_covering_another_labels_off_the_bodies_and_a_legend_of_bodies():
    """A truck driven round and round: its snapshots must not pile up where the path repeats itself."""
    import shapely
    from matplotlib.patches import Polygon as Patch

    from ntrailer import Inputs, State, simulate
    from ntrailer.bodies import footprint_polygons
    from ntrailer.plot.common import SNAPSHOT_OVERLAP, snapshot_indices
    from ntrailer.presets import preset

    v = preset("tractor-semitrailer")
    run = simulate(v, State(s=3.0, alpha=[0.0]), 120.0, dt=0.2, inputs=Inputs(steer=0.3))  # about four laps
    idx = snapshot_indices(run, v.footprints, 12)
    assert idx[0] == 0 and idx[-1] == run.sizes["time"] - 1 and 3 <= len(idx) <= 12
    shapes = [shapely.union_all([shapely.Polygon(p) for p in footprint_polygons(
        v.footprints, run.axle_x.values[i], run.axle_y.values[i], run.heading.values[i])]) for i in idx]
    for a in range(1, len(shapes) - 1):  # (the first and the last are always drawn)
        for b in range(a):
            assert shapes[a].intersection(shapes[b]).area <= SNAPSHOT_OVERLAP * shapes[a].area + 1e-9, (a, b)
    from ntrailer.plot import plot_trajectory

    fig = plot_trajectory(run, snapshots=12)
    plane = fig.axes[0]
    bodies = [shapely.Polygon(p.get_xy()) for p in plane.patches if isinstance(p, Patch)]
    for text in plane.texts:  # every time label sits off every body
        assert text.get_text().startswith("t = ")
        assert not any(b.contains(shapely.Point(text.xy)) for b in bodies), text.get_text()
    labels = plane.get_legend_handles_labels()[1]
    assert {"B0 (the car)", "B1"} <= set(labels)
    rods = [line for line in plane.lines if line.get_linewidth() >= 1.8]
    assert len(rods) == len(idx) * v.n + sum(b != 0 for b in v.hitch_offset) * len(idx)  # drawbars and hitch arms
    import matplotlib.pyplot as plt

    plt.close(fig)
