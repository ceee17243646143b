"""Optimal-control planning (spec §14): the plan obeys the dynamics, its limits and the obstacles, and is optimal
where we can tell. Expected values: closed forms, independent replays (heyoka, scipy, the first-principles
solver) and exact polygon intersection by shapely, never the optimizer's own constraints.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import simpson
from shapely.geometry import Polygon

from ntrailer import Inputs, Schedule, State, Vehicle, simulate
from ntrailer.errors import NTrailerError
from ntrailer.plan import lane_change, plan
from ntrailer.plan.limits import Limits
from ntrailer.plan.optimal import Scene, default_footprints, footprint_polygons, optimal_plan, replay_controls, scene
from ntrailer.verify import integrate_maximal, maximal_coordinates

SLED = Vehicle(mass=[2.0], inertia=[0.5])
CAR_TRAILER = Vehicle(mass=[2.0, 1.0], inertia=[0.8, 0.4], com=[0.5, 0.2], drawbar=[1.5], hitch_offset=[0.4],
                      wheelbase=1.2, steer_max=0.6, steer_rate_max=1.0)


def test_a_single_body_moves_in_the_bang_bang_time():
    # minimum time over d under |F| <= F_max from rest to rest: accelerate half way, brake half way,
    # T = 2 sqrt(d m / F_max); no bounded control does better, and linear pieces cost one interval's ramp
    d, m, F = 6.0, 2.0, 1.5
    sc = Scene(start=State(u=0.0, omega=0.0), goal=(d, 0.0, 0.0), limits=Limits(max_force=F), effort_weight=0.0)
    ds = optimal_plan(SLED, sc, intervals=40)
    T, bang = float(ds.time[-1]), 2 * math.sqrt(d * m / F)
    assert bang * (1 - 1e-9) <= T <= bang * (1 + 1.0 / 40)
    assert float(np.max(np.abs(ds.force))) <= F
    assert float(ds.x[-1]) == pytest.approx(d, abs=1e-6) and abs(float(ds.u[-1])) < 1e-6


def test_a_progress_with_a_tick_hears_every_ipopt_iteration_and_a_line_per_mesh():
    """What a terminal's spinner shows while IPOPT works (cli.common.Stages.tick): one tick per iteration, numbered
    from 0, and after each mesh its line with the same count."""
    class Heard:
        def __init__(self):
            self.lines, self.ticks = [], []

        def __call__(self, line):
            self.lines.append(line)

        def tick(self, text):
            self.ticks.append(text)

    heard = Heard()
    sc = Scene(start=State(u=0.0, omega=0.0), goal=(6.0, 0.0, 0.0), limits=Limits(max_force=1.5), effort_weight=0.0)
    optimal_plan(SLED, sc, intervals=40, progress=heard)
    meshes = [line for line in heard.lines if line.startswith("mesh of ")]
    assert meshes and heard.ticks
    counted = sum(int(line.split(": ")[1].split(" IPOPT")[0]) for line in meshes)
    assert len(heard.ticks) >= counted  # IPOPT calls back at iteration 0 too
    assert heard.ticks[0].endswith("IPOPT iteration 0") and heard.ticks[0].startswith("mesh of ")


def _controls(ds):
    c = json.loads(ds.attrs["controls"])
    return np.array(c["U"]), float(c["T"])


def _start(ds):
    return State(**json.loads(ds.attrs["start"]))


def _length(ds):
    return float(np.sum(np.hypot(np.diff(ds.axle_x[:, -1]), np.diff(ds.axle_y[:, -1]))))


def _first_principles_last_axle(vehicle, state, force, rate, times):
    """The last axle's x under these controls (schedules), by the first-principles solver with the front axle."""
    inputs = Inputs(force=force, steer_rate=rate)
    q0, qd0 = maximal_coordinates(vehicle, state, inputs)
    Z, _ = integrate_maximal(vehicle, q0, qd0, times, tol=1e-11, inputs=inputs, steer0=state.steer)
    return Z[:, 0] - vehicle.hitch_offset[0] * np.cos(Z[:, 2]) - vehicle.drawbar[0] * np.cos(Z[:, 3])


def test_a_forward_plan_replayed_open_loop_stays_on_it_on_every_engine_and_from_first_principles():
    start = State(s=0.0, steer=0.0, alpha=[0.0], x=0.0, y=0.0, theta=0.0)
    sc = Scene(start=start, goal=(12.0, 2.0, 0.0), direction="forward", limits=Limits(max_force=3.0))
    ds = optimal_plan(CAR_TRAILER, sc)
    length, (U, T) = _length(ds), _controls(ds)
    info = json.loads(ds.attrs["optimal"])
    assert info["accuracy"] <= 1e-3 * length and info["refinement"]
    for engine in ("heyoka", "scipy"):
        r = replay_controls(CAR_TRAILER, {"U": U, "T": T}, start, dt=float(ds.time[1] - ds.time[0]), engine=engine)
        assert np.max(np.hypot(r.axle_x[:, -1] - ds.axle_x[:, -1], r.axle_y[:, -1] - ds.axle_y[:, -1])) < 1e-3 * length
    t = tuple(np.linspace(0.0, T, U.shape[1]).tolist())
    times = ds.time.values[::25]
    x = _first_principles_last_axle(CAR_TRAILER, start, Schedule(t, tuple(U[0])), Schedule(t, tuple(U[1])), times)
    assert np.max(np.abs(x - ds.axle_x.values[::25, -1])) < 1e-3 * length
    assert float(ds.axle_x[-1, -1]) == pytest.approx(12.0, abs=1e-3 * length)


@pytest.mark.slow
def test_a_reverse_bay_plan_obeys_the_dynamics_and_its_limits_and_misses_the_walls():
    sc = scene("reverse-into-bay", CAR_TRAILER)
    ds = optimal_plan(CAR_TRAILER, sc, intervals=40, max_intervals=80)
    info, scene_ = json.loads(ds.attrs["optimal"]), json.loads(ds.attrs["scene"])
    length, (U, T) = _length(ds), _controls(ds)
    # the collocation's error (the sum of its intervals' local errors, measured by integrating each) is reported;
    # reversing a 1.5 m drawbar over a whole bay on 80 intervals keeps it within 2 % of the path
    assert info["accuracy"] <= 2e-2 * length, info["refinement"]
    gx, gy, gh = scene_["goal"]  # the goal is reached, at rest
    assert float(ds.axle_x[-1, -1]) == pytest.approx(gx, abs=1e-3 * length)
    assert float(ds.axle_y[-1, -1]) == pytest.approx(gy, abs=1e-3 * length)
    top = float(np.max(np.abs(ds.u)))
    assert abs(float(ds.u[-1])) < 1e-3 * top and float(ds.u[-ds.sizes["time"] // 10]) < 0  # at rest, backed in
    # every tenth interval, from the plan's own state at its node, by the first-principles solver: it ends at the
    # next node within the reported accuracy
    N = U.shape[1] - 1
    m = (ds.sizes["time"] - 1) // N
    h = T / N
    for k in range(0, N, 10):
        i = k * m
        st = State(s=float(ds.front_speed[i]), steer=float(ds.steer[i]), alpha=[float(ds.alpha[i, 0])],
                   x=float(ds.x[i]), y=float(ds.y[i]), theta=float(ds.theta[i]))
        x = _first_principles_last_axle(CAR_TRAILER, st, Schedule((0.0, h), (U[0, k], U[0, k + 1])),
                                        Schedule((0.0, h), (U[1, k], U[1, k + 1])), np.array([0.0, h]))
        assert abs(x[-1] - float(ds.axle_x[i + m, -1])) <= info["accuracy"], k  # the next node, within the accuracy
    # limits on the fine resampling, by the test's own arithmetic
    assert float(np.max(np.abs(ds.steer))) <= CAR_TRAILER.steer_max
    assert float(np.max(np.abs(ds.steer_rate))) <= CAR_TRAILER.steer_rate_max
    assert float(np.max(np.abs(ds.alpha))) <= math.pi / 2 - 0.2
    # every footprint misses every wall at every sample (exact polygons)
    walls = [Polygon(p) for p in scene_["obstacles"]]
    fp = np.array(scene_["footprints"])
    for i in range(ds.sizes["time"]):
        for b in footprint_polygons(fp, ds.axle_x.values[i], ds.axle_y.values[i], ds.heading.values[i]):
            assert not any(Polygon(b).intersects(w) for w in walls), i
    # without feedback the controls drift off the plan: the drift reported is the one a replay of the controls from
    # the start measures (here by scipy, not the plan's engine), and it is not zero
    t = ds.time.values
    tk = tuple(np.linspace(0.0, T, U.shape[1]))
    loop = simulate(CAR_TRAILER, _start(ds), float(t[-1]), dt=float(t[1] - t[0]), engine="scipy", tol=1e-11,
                    inputs=Inputs(force=Schedule(tk, tuple(U[0])), steer_rate=Schedule(tk, tuple(U[1]))))
    k = min(loop.sizes["time"], len(t))
    drift = float(np.max(np.hypot(loop.axle_x.values[:k, -1] - ds.axle_x.values[:k, -1],
                                  loop.axle_y.values[:k, -1] - ds.axle_y.values[:k, -1])))
    assert drift > 0 and info["open_loop_deviation"] == pytest.approx(drift, rel=0.02, abs=1e-7)


def test_the_minimum_effort_plan_costs_no_more_than_the_flat_plan_it_contains():
    v = Vehicle(mass=[2.0, 1.0], inertia=[0.6, 0.2], com=[0.4, 0.0], drawbar=[1.0], hitch_offset=[0.0])
    flat = plan(v, lane_change(2.0, 12.0), duration=16.0, dt=0.04)
    Fmax, Tmax = 50.0, 50.0  # loose: the flat plan is feasible for the same problem
    effort = simpson((flat.force.values / Fmax) ** 2 + (flat.torque.values / Tmax) ** 2, x=flat.time.values)
    start = State(u=0.0, omega=0.0, alpha=[0.0], x=float(flat.x[0]), y=float(flat.y[0]), theta=float(flat.theta[0]))
    goal = (float(flat.axle_x[-1, -1]), float(flat.axle_y[-1, -1]), float(flat.heading[-1, -1]))
    sc = Scene(start=start, goal=goal, limits=Limits(max_force=Fmax, jackknife=0.2), max_torque=Tmax, duration=16.0,
               time_weight=0.0, effort_weight=1.0, smoothness=0.0, guess=flat)
    ds = optimal_plan(v, sc, intervals=40)
    # the same functional, by the test, on the optimal plan's own samples
    mine = simpson((ds.force.values / Fmax) ** 2 + (ds.torque.values / Tmax) ** 2, x=ds.time.values)
    assert mine <= effort * (1 + 1e-3)
    assert float(ds.time[-1]) == pytest.approx(16.0) and float(ds.axle_x[-1, -1]) == pytest.approx(goal[0], abs=1e-3)


def test_bad_scenes_get_clear_errors():
    box = [[3.0, -1.0], [5.0, -1.0], [5.0, 1.0], [3.0, 1.0]]
    with pytest.raises(NTrailerError, match="goal .* is inside obstacles"):
        optimal_plan(SLED, Scene(start=State(u=0.0, omega=0.0), goal=(4.0, 0.0, 0.0), obstacles=[box]))
    with pytest.raises(NTrailerError, match="start is in collision"):
        optimal_plan(SLED, Scene(start=State(u=0.0, omega=0.0, x=4.0), goal=(8.0, 0.0, 0.0), obstacles=[box]))
    with pytest.raises(NTrailerError, match="no plan"):  # 6 units in 1 time unit with |F| <= 1.5 on 2 kg: impossible
        optimal_plan(SLED, Scene(start=State(u=0.0, omega=0.0), goal=(6.0, 0.0, 0.0), limits=Limits(max_force=1.5),
                                 duration=1.0, time_weight=0.0, effort_weight=1.0), intervals=10, max_iter=200)
    with pytest.raises(NTrailerError, match="obstacles\\[0\\]"):
        Scene(start=State(u=0.0, omega=0.0), goal=(6.0, 0.0, 0.0), obstacles=[[[0.0, 0.0], [1.0, 1.0]]])


def test_default_footprints_cover_the_drawn_bodies():
    fp = default_footprints(CAR_TRAILER)
    assert fp.shape == (2, 3) and fp[0, 0] >= CAR_TRAILER.wheelbase and np.all(fp > 0)


@pytest.mark.slow
def test_path_following_backs_into_the_bay_from_an_offset_with_a_heavier_load():
    # the plan is made for the nominal vehicle; the simulated one is 20 % heavier and starts 0.1 to the side
    from ntrailer.plan.following import follow

    ds = optimal_plan(CAR_TRAILER, scene("reverse-into-bay", CAR_TRAILER), intervals=40, max_intervals=80)
    held = follow(ds, offset=0.1, model_error=0.2)
    free = follow(ds, offset=0.1, model_error=0.2, feedback=False)
    assert held.attrs["max_path_deviation"] <= 0.1 * 1.05
    assert held.attrs["final_position_error"] < 0.15 and held.attrs["final_heading_error"] < 0.05
    # without feedback it leaves the path (reported, not hidden)
    assert free.attrs["max_path_deviation"] > 3 * held.attrs["max_path_deviation"]
    assert free.attrs["final_position_error"] > 5 * held.attrs["final_position_error"]
    assert float(np.max(np.abs(held.steer))) <= CAR_TRAILER.steer_max  # the wheel reaches the lock, never past it


def test_a_scene_file_plans_the_example_dock_and_names_bad_keys(tmp_path):
    from pathlib import Path

    from ntrailer import presets
    from ntrailer.plan.optimal import load_scene

    truck = presets.preset("general-2trailer")
    fp = np.array([(f.front, f.rear, f.width) for f in presets.FOOTPRINTS["general-2trailer"]])
    sc = load_scene(Path(__file__).resolve().parents[1] / "examples" / "scene-dock.toml", truck)
    ds = optimal_plan(truck, sc)  # the vehicle's own footprint: the preset's rectangles
    assert json.loads(ds.attrs["scene"])["footprints"] == fp.tolist()
    assert ds.attrs["feasible"] == 1
    assert float(ds.axle_x[-1, -1]) == pytest.approx(sc.goal[0], abs=0.05)
    assert float(np.max(np.abs(ds.axle_speed))) <= 3.0  # the file's max_speed, every axle
    walls = [Polygon(p) for p in sc.obstacles]
    for i in range(0, ds.sizes["time"], 5):
        for b in footprint_polygons(fp, ds.axle_x.values[i], ds.axle_y.values[i], ds.heading.values[i]):
            assert not any(Polygon(b).intersects(w) for w in walls), i
    bad = tmp_path / "bad.toml"
    bad.write_text("[goal]\nx = 1.0\ny = 0.0\nheading = 0.0\n[walls]\n")
    with pytest.raises(NTrailerError, match="unknown table"):
        load_scene(bad, truck)
    bad.write_text("[goal]\nx = 1.0\n")
    with pytest.raises(NTrailerError, match="needs x, y and heading"):
        load_scene(bad, truck)


@pytest.mark.slow
def test_the_off_axle_truck_backs_into_its_bay_by_path_following_from_an_offset_and_heavier():
    """The issue's truck: dolly and semitrailer, fifth wheel ahead of the axle (off-axle hitches), planned among the
    bay's walls within 80 % of its lock and rate (the rest left to the feedback) and 1.5 m/s; replayed from 0.3 m
    to the side, 20 % heavier than planned. Path following in path coordinates (LateralFollower) ends within 0.1 m
    and 0.05 rad of the goal and never strays beyond the offset it started from (+1 cm); open loop it leaves the
    path by metres (reported, not hidden). Distances from the plan's own path, computed in the test."""
    from ntrailer import presets
    from ntrailer.plan.following import follow

    truck = presets.preset("truck-dolly-semitrailer")
    assert any(b != 0 for b in truck.hitch_offset)  # off-axle: the flat planner refuses it
    ds = optimal_plan(truck, scene("reverse-into-bay", truck, steer_reserve=0.2, max_speed=1.5))
    assert json.loads(ds.attrs["scene"])["limits"]["steer_reserve"] == 0.2
    assert float(np.max(np.abs(ds.steer))) <= 0.8 * truck.steer_max + 1e-9
    held = follow(ds, offset=0.3, model_error=0.2)
    P = np.column_stack([ds.axle_x.values[:, -1], ds.axle_y.values[:, -1]])
    Q = np.column_stack([held.axle_x.values[:, -1], held.axle_y.values[:, -1]])
    assert float(np.hypot(*(Q[-1] - P[-1]))) < 0.1
    turn = float(held.heading[-1, -1] - ds.heading[-1, -1])
    assert abs((turn + math.pi) % (2 * math.pi) - math.pi) < 0.05
    seg = P[1:] - P[:-1]

    def distance(q):  # from the plan's path, by the segments between its samples
        s = np.clip(np.sum((q - P[:-1]) * seg, 1) / np.maximum(np.sum(seg * seg, 1), 1e-300), 0.0, 1.0)
        return float(np.min(np.hypot(*(P[:-1] + s[:, None] * seg - q).T)))
    assert max(distance(q) for q in Q[::5]) <= 0.31
    loose = follow(ds, offset=0.3, model_error=0.2, feedback=False)
    assert loose.attrs["max_path_deviation"] > 1.0


def test_a_warm_mesh_with_separating_lines_only_where_bodies_come_near_reaches_the_full_programs_optimum():
    # the continuation's warm meshes constrain only the (disc, obstacle) pairs near each other in the guess; the
    # reference is the same mesh with every pair constrained at every node (the full program), from the same guess
    from ntrailer.plan import optimal as opt

    sc = scene("reverse-into-bay", CAR_TRAILER)
    fp = default_footprints(CAR_TRAILER)
    coarse = opt._Transcription(CAR_TRAILER, sc, 10, fp)
    first = coarse.solve(opt._guess(CAR_TRAILER, sc, 10, None), 3000, 120.0)
    tr = opt._Transcription(CAR_TRAILER, sc, 20, fp)
    guess = opt._guess(CAR_TRAILER, sc, 20, first)
    near = opt.NEAR * float(np.sum(fp[:, :2]))
    mask = tr.clearance(guess["Z"]) < near
    assert 0 < mask.sum() < mask.size  # some pairs are left out: the pruning does something here
    full = tr.solve(guess, 3000, 120.0)
    pruned, solves = opt._solve_mesh(tr, guess, 3000, 120.0, near)
    assert full["ok"] and pruned["ok"]
    assert pruned["T"] == pytest.approx(full["T"], rel=1e-6)
    assert pruned["objective"] == pytest.approx(full["objective"], rel=1e-6)
    # and the pruned solution misses every wall at every node, by exact polygon distance (shapely)
    polys = [Polygon(p) for p in sc.obstacles]
    X, Y, H, *_ = (np.asarray(a) for a in tr.poses.map(21)(pruned["Z"]))
    for i in range(21):
        bodies = footprint_polygons(fp, X[:, i], Y[:, i], H[:, i])
        assert not any(Polygon(b).intersects(p) for b in bodies for p in polys)


def test_a_torque_steered_plan_keeps_the_jackknife_limit_where_the_free_optimum_folds_up():
    # the last axle a quarter turn and 2 to the side, behind: unconstrained, the trailer would swing past pi; the
    # limit |alpha| <= pi/2 - margin (spec §14) holds for a torque-steered B0 too, at every sample (plain arithmetic)
    v = Vehicle(mass=[2.0, 1.0], inertia=[0.6, 0.2], com=[0.4, 0.0], drawbar=[1.0], hitch_offset=[0.3])
    sc = Scene(start=State(u=0.0, omega=0.0, alpha=[0.0]), goal=(-2.0, 2.0, math.pi / 2),
               limits=Limits(jackknife=0.2, max_force=2.0), max_torque=2.0)
    ds = optimal_plan(v, sc, intervals=20)
    assert float(np.max(np.abs(ds.alpha))) <= math.pi / 2 - 0.2
    assert float(np.hypot(ds.axle_x[-1, -1] + 2.0, ds.axle_y[-1, -1] - 2.0)) < 1e-3


def test_a_mesh_started_from_its_own_solution_and_multipliers_is_solved_at_once():
    # the named constraint blocks carry every multiplier to where IPOPT expects it: a solution handed back with its
    # multipliers satisfies the optimality conditions already (0 iterations); from the point alone IPOPT must
    # rebuild the multipliers over many iterations
    from ntrailer.plan import optimal as opt

    sc = scene("reverse-into-bay", CAR_TRAILER)
    tr = opt._Transcription(CAR_TRAILER, sc, 10, default_footprints(CAR_TRAILER))
    cold = tr.solve(opt._guess(CAR_TRAILER, sc, 10, None), 3000, 100.0)
    again = tr.solve({**cold, "warm": True}, 3000, 100.0)
    point_only = tr.solve({k: v for k, v in cold.items() if k not in ("duals", "lines")} | {"warm": True}, 3000, 100.0)
    assert cold["ok"] and again["ok"] and again["iterations"] <= 2 < 10 <= point_only["iterations"]
    assert again["objective"] == pytest.approx(cold["objective"], rel=1e-9)
