"""Planning by flat outputs and inverse dynamics (spec §12), against independent references.

Expected values come from the saved poses themselves (knife edges and hitches checked by
high-order finite differences of the saved positions and headings), the first-principles solver in
maximal coordinates (ntrailer.verify.maximal: multipliers, virtual work; nothing of §11's recursion),
closed forms (straight lines, the a = 0 circles of §7), and the replay by an integrator.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ntrailer import Inputs, Vehicle
from ntrailer.errors import NTrailerError
from ntrailer.plan import (Curve, Waypoints, lane_change, motion_of, plan, replay, reverse_into_bay, summarize,
                           u_turn)
from ntrailer.plan.timing import TimeLaw
from ntrailer.verify.maximal import accelerations_and_multipliers, velocities_from_reduced


def truck(n=3):
    """A heterogeneous on-axle convoy: every body its own mass, inertia, centre of mass, drawbar."""
    return Vehicle(mass=[2.0, 1.0, 0.8, 1.2][: n + 1], inertia=[0.6, 0.2, 0.3, 0.25][: n + 1],
                   com=[0.4, 0.0, 0.1, -0.1][: n + 1], drawbar=[1.0, 1.3, 0.9][:n], hitch_offset=[0.0] * n)


# 8th-order central differences: truncation ~ dt^8, rounding ~ 1e-16 |x| / dt
_STENCIL = np.array([1 / 280, -4 / 105, 1 / 5, -4 / 5, 0.0, 4 / 5, -1 / 5, 4 / 105, -1 / 280])


def rate(x: np.ndarray, dt: float) -> np.ndarray:
    """d/dt of samples along axis 0, at the interior samples 4..-5."""
    return sum(c * x[j : len(x) - 8 + j] for j, c in enumerate(_STENCIL)) / dt


def smooth_step(x):  # the test's own C^inf step, psi(x) / (psi(x) + psi(1 - x)), psi = exp(-1/x)
    x = np.clip(x, 0, 1)
    with np.errstate(divide="ignore"):
        a = np.where(x > 0, np.exp(-1 / np.where(x > 0, x, 1)), 0.0)
        b = np.where(x < 1, np.exp(-1 / np.where(x < 1, 1 - x, 1)), 0.0)
    return a / (a + b)


@pytest.fixture(scope="module")
def lane():
    v = truck()
    drag = Inputs(axle_drag=[0.05, 0.02, 0.03, 0.04], axle_force=[0.0, -0.01, 0.0, 0.02])
    return v, drag, plan(v, lane_change(3.0, 30.0), duration=40.0, dt=0.004, inputs=drag)


def test_plan_satisfies_every_knife_edge_and_hitch_and_follows_the_path(lane):
    v, _, p = lane
    n, dt = v.n, 0.004
    X, Y, H = p.axle_x.values, p.axle_y.values, p.heading.values
    # knife edges: no axle slips sideways, l_k . pdot_k = 0 (velocities from the saved positions)
    Xd, Yd = rate(X, dt), rate(Y, dt)
    side = -np.sin(H[4:-4]) * Xd + np.cos(H[4:-4]) * Yd
    speed = np.hypot(Xd, Yd).max()
    assert np.max(np.abs(side)) < 1e-9 * speed
    # hitches: the saved axles are placed from B0's pose and the shape angles, backwards (bodies.axles); the
    # flat chain built every axle forwards from the last one, p_(k-1) = p_k + l_k e_k: the two must agree
    chain = motion_of(p).at(p.time.values)["points"]
    assert np.allclose(chain[..., 0], X, atol=1e-10) and np.allclose(chain[..., 1], Y, atol=1e-10)
    # the last axle runs on the lane change y = w S(x / L), from (0, 0) to (L, w), starting and ending at rest
    assert np.allclose(Y[:, n], 3.0 * smooth_step(X[:, n] / 30.0), atol=1e-10)
    assert np.allclose([X[0, n], Y[0, n], X[-1, n], Y[-1, n]], [0, 0, 30, 3], atol=1e-10)
    assert p.u[0] == 0 and abs(float(p.u[-1])) < 1e-12 and np.all(p.u >= -1e-12)
    # the saved speeds are those of the saved poses: u = e_0 . pdot_0, omega = thetadot_0, each body's too
    along = np.cos(H[4:-4]) * Xd + np.sin(H[4:-4]) * Yd
    assert np.max(np.abs(along - p.axle_speed.values[4:-4])) < 1e-9 * speed
    assert np.max(np.abs(rate(H, dt) - p.yaw_rate.values[4:-4])) < 1e-9
    # and the covered arc length is the distance the last axle travelled
    travelled = np.concatenate([[0], np.cumsum(np.hypot(np.diff(X[:, n]), np.diff(Y[:, n])))])
    assert np.allclose(travelled, p.arc_length, atol=1e-6)


def test_inverse_dynamics_against_first_principles(lane):
    """The first-principles accelerations under the plan's F and tau reproduce the plan's udot, omegadot."""
    v, drag, p = lane
    dt = 0.004
    U, W = p.u.values, p.omega.values
    Ud, Wd = rate(U, dt), rate(W, dt)
    scale = max(np.abs(Ud).max(), np.abs(Wd).max())
    for j in range(40, p.sizes["time"] - 40, 397):
        q = np.concatenate([[p.x[j], p.y[j]], p.heading[j]])
        qd = velocities_from_reduced(v, q, U[j], W[j])
        qdd, _ = accelerations_and_multipliers(v, q, qd, force=float(p.force[j]), torque=float(p.torque[j]),
                                               drag=drag.axle_drag, axle_force=drag.axle_force)
        th = q[2]
        udot = math.cos(th) * qdd[0] + math.sin(th) * qdd[1]  # e_0 . pddot_0 (the knife edge kills the rest)
        assert udot == pytest.approx(Ud[j - 4], abs=1e-8 * scale)
        assert qdd[2] == pytest.approx(Wd[j - 4], abs=1e-8 * scale)


def test_straight_line_at_constant_speed_needs_the_drag_only():
    v, V = truck(), 1.7
    c, f = [0.05, 0.02, 0.03, 0.04], [0.1, -0.2, 0.0, 0.05]
    p = plan(v, Waypoints([[0.0, 0.0], [8.0, 6.0]]), speed=V, ramp=0.0, dt=0.1,
             inputs=Inputs(axle_drag=c, axle_force=f))
    # every axle at V: F u = sum (c_i V - f_i) V
    assert np.allclose(p.force, V * sum(c) - sum(f), rtol=0, atol=1e-11)
    assert np.allclose(p.torque, 0.0, atol=1e-11)
    assert np.allclose(p.alpha, 0.0, atol=1e-12) and np.allclose(p.axle_speed, V, atol=1e-12)
    assert np.allclose(p.heading, math.atan2(6, 8), atol=1e-12)


def test_the_a0_circle_at_steady_speed_needs_the_drag_only():
    """The source's circles (spec §7): on-axle, a = 0, each body on its own circle; with drag c_i the traction
    is sum c_i u_i^2 / u and the torque 0; without drag both vanish (a relative equilibrium)."""
    import jax.numpy as jnp

    v = Vehicle(n=2, M=2.0, J0=0.7, a=0.0, m=1.1, J=0.3, ell=1.2)
    R, V = 4.0, 0.8  # the last axle's circle and speed

    def circle(s):
        return jnp.stack([R * jnp.sin(2 * jnp.pi * s), R * (1 - jnp.cos(2 * jnp.pi * s))])

    radii = [R]
    for _ in range(v.n):
        radii.insert(0, math.hypot(radii[0], v.ell))  # R_(k-1) = sqrt(R_k^2 + l^2), the axle ahead
    speeds = V * np.array(radii) / R
    c = [0.05, 0.1, 0.07]
    p = plan(v, Curve(circle), speed=V, ramp=0.0, dt=0.5, inputs=Inputs(axle_drag=c))
    assert np.allclose(p.axle_speed, speeds, atol=1e-11)
    assert np.allclose(p.alpha, [math.atan2(v.ell, r) for r in radii[1:]], atol=1e-11)  # a left turn
    assert np.allclose(p.force, np.sum(np.array(c) * speeds**2) / speeds[0], atol=1e-11)
    assert np.allclose(p.torque, 0.0, atol=1e-11)
    free = plan(v, Curve(circle), speed=V, ramp=0.0, dt=0.5)
    assert np.allclose(free.force, 0.0, atol=1e-11) and np.allclose(free.torque, 0.0, atol=1e-11)


@pytest.mark.parametrize("path", [lane_change(3.0, 30.0), Waypoints([[0, 0], [8, 0], [16, 2], [24, 2], [30, -1]]),
                                  u_turn(6.0)], ids=["lane-change", "waypoints", "u-turn"])
def test_replay_of_a_forward_maneuver_stays_on_the_path(path):
    """A curve by Taylor mode, a spline through waypoints (its knots are breaks of the inputs), a turn by its
    tangent: each replayed by scipy from the plan's initial state, within 1e-6 of the path's length."""
    p = plan(truck(), path, duration=60.0, inputs=Inputs(axle_drag=0.03))
    r = replay(p)
    length = float(p.arc_length[-1])
    assert r.attrs["input_interpolation_error"] < 1e-10
    assert r.attrs["max_deviation"] / length < 1e-6
    info = summarize(p, r)
    assert info.max_rel_deviation < 1e-6 and info.direction == "forward"
    # the replay's energy balance (scipy's own integration of the work) holds as for any forced run
    E, work = r.energy.values, r.work.values
    assert np.max(np.abs(E - E[0] - work)) < 1e-8 * max(np.abs(E).max(), 1e-3)


def test_replay_of_a_reversing_plan_drifts_and_says_so():
    """Backing into a bay is unstable without feedback: the replay's deviation grows by orders of magnitude."""
    p = plan(truck(), reverse_into_bay(6.0), speed=1.0)
    assert json.loads(p.attrs["plan"])["direction"] == "reverse" and np.all(p.u <= 1e-12)
    r = replay(p)
    dev = r.deviation.values
    t = r.time.values
    early = dev[t <= 0.3 * t[-1]].max()
    assert dev[-1] > 1e3 * max(early, 1e-15)
    assert r.attrs["max_deviation"] == pytest.approx(dev.max())


def test_u_turn_comes_back_on_the_parallel_lane():
    p = plan(truck(), u_turn(5.0), speed=1.5)
    n = 3
    X, Y, H = p.axle_x.values, p.axle_y.values, p.heading.values
    assert np.allclose([Y[-1, n], X[-1, n] - X[0, n]], [10.0, 0.0], atol=1e-12)  # 2 radius to the left, same x
    assert np.allclose(H[0], 0.0, atol=1e-12) and np.allclose(np.abs(H[-1]), math.pi, atol=1e-12)
    assert np.allclose(p.alpha[[0, -1]], 0.0, atol=1e-9)  # straight at both ends


def test_impossible_plans_say_where_and_why():
    v = truck()
    off = Vehicle(mass=[2, 1], inertia=[0.5, 0.2], com=[0.3, 0], drawbar=[1.0], hitch_offset=[0.4])
    with pytest.raises(NTrailerError, match=r"hitch_offset\[1\] = 0.4") as e:
        plan(off, lane_change())
    assert e.value.field == "hitch_offset[1]"
    # a turn too tight for the drawbars with a margin: the message names the time and the body
    with pytest.raises(NTrailerError, match=r"jack-knifes at t = [0-9.]+ .*body B[1-3]: \|alpha_[1-3]\|"):
        plan(v, u_turn(1.0), margin=0.6)
    # a path that turns back on itself has a cusp (or jack-knifes on the way into it)
    with pytest.raises(NTrailerError, match=r"B3's path has a cusp .* at t = 1.33333, 1 of 2 along the path"):
        plan(v, Curve(lambda s: __import__("jax").numpy.stack([1 - (2 * s - 1) ** 2, 0.0 * s])))
    with pytest.raises(NTrailerError, match="inputs.force"):
        plan(v, lane_change(), inputs=Inputs(force=1.0))
    with pytest.raises(NTrailerError, match="direction"):
        plan(v, lane_change(), direction="sideways")
    with pytest.raises(NTrailerError, match="rows 1 and 2 are the same point"):
        Waypoints([[0, 0], [1, 0], [1, 0]])
    with pytest.raises(NTrailerError, match="ramp"):
        plan(v, lane_change(), ramp=0.7)


def test_time_law_starts_and_ends_at_rest_and_covers_the_length():
    law = TimeLaw(length=12.0, duration=10.0, ramp=0.3)
    t = np.linspace(0, 10, 200001)
    s, sd, sdd = law(t)
    assert s[0] == 0 and s[-1] == pytest.approx(12.0, abs=1e-12) and sd[0] == 0 and sd[-1] == 0
    assert sd.max() == pytest.approx(12.0 / (10 * 0.7))
    assert np.allclose(np.gradient(s, t), sd, atol=1e-8) and np.allclose(np.gradient(sd, t), sdd, atol=1e-7)
    assert np.allclose(law.inverse(s[::997]), t[::997], atol=1e-9)


@settings(max_examples=8, deadline=None)
@given(angle=st.floats(-math.pi, math.pi), shift=st.tuples(st.floats(-50, 50), st.floats(-50, 50)))
def test_forces_do_not_depend_on_where_the_maneuver_is(angle, shift):
    """SE(2) invariance: rotating and translating the waypoints changes no force, torque or shape angle."""
    pts = np.array([[0.0, 0.0], [6.0, 0.5], [12.0, 2.5], [18.0, 3.0]])
    c, s = math.cos(angle), math.sin(angle)
    moved = pts @ np.array([[c, s], [-s, c]]) + np.array(shift)
    a = plan(truck(2), Waypoints(pts), duration=20.0, dt=0.5)
    b = plan(truck(2), Waypoints(moved), duration=20.0, dt=0.5)
    for var in ("force", "torque", "alpha", "u", "omega"):
        assert np.allclose(a[var], b[var], atol=1e-9), var


def test_linearisation_is_the_fields_derivative():
    """The complex-step Jacobians equal central differences of the array form of the field (spec §11)."""
    from ntrailer import mechanics
    from ntrailer.plan.feedback import linearisation

    v = truck()
    y = np.array([-0.8, 0.3, 0.2, -0.1, 0.15, 1.0, 2.0, 0.4])
    drag = np.array([0.05, 0.02, 0.03, 0.04])
    A, B = linearisation(v, y, 0.7, -0.2, drag)
    p = mechanics.parameters(v)
    f = lambda y_, F, T: mechanics.vector_field(y_, p, force=F, torque=T, drag=drag)  # noqa: E731
    h = 1e-6
    Afd = np.stack([(f(y + h * e, 0.7, -0.2) - f(y - h * e, 0.7, -0.2)) / (2 * h) for e in np.eye(8)], axis=1)
    Bfd = np.stack([(f(y, 0.7 + h, -0.2) - f(y, 0.7 - h, -0.2)) / (2 * h),
                    (f(y, 0.7, -0.2 + h) - f(y, 0.7, -0.2 - h)) / (2 * h)], axis=1)
    assert np.allclose(A, Afd, atol=1e-8) and np.allclose(B, Bfd, atol=1e-8)


@pytest.mark.slow
def test_lqr_feedback_holds_a_reversing_convoy_on_its_plan():
    """Backing into the bay from 0.05 l to the side of the plan: open loop the offset stays (or grows); with
    the scheduled LQR gains it dies out."""
    v = truck()
    offset = 0.05 * v.drawbar[-1]
    p = plan(v, reverse_into_bay(6.0), speed=1.0)
    free = replay(p, offset=offset)
    held = replay(p, offset=offset, feedback="lqr")
    assert free.attrs["final_deviation"] > 0.9 * offset
    dev = held.deviation.values
    assert dev[0] == pytest.approx(offset, rel=1e-9)
    assert held.attrs["final_deviation"] < 1e-3 * offset and dev[len(dev) // 2] < 0.2 * offset
    assert held.attrs["feedback"] == "lqr" and summarize(p, held).final_deviation == held.attrs["final_deviation"]


def test_a_sampled_controller_holds_its_correction_and_ramps_its_feedforward():
    """A digital controller on a lone sled (u' = F / M): the correction -k u read at each sample and held gives
    the recursion u_{k+1} = (1 - k h / M) u_k exactly; a feedforward c t goes on linearly between samples, so
    on its own it gives u = c t^2 / (2 M) exactly (closed forms, not the code under test)."""
    from ntrailer import State
    from ntrailer.plan.sampled import sampled_run

    M, gain, h = 2.0, 3.0, 0.1
    sled = Vehicle(mass=[M], inertia=[1.0])
    times = np.arange(0.0, 2.0 + h / 2, h)
    run = sampled_run(sled, State(u=1.0, omega=0.0), lambda t, y: (-gain * y[0], 0.0), times)
    assert np.allclose(run.u.values, (1 - gain * h / M) ** np.arange(len(times)), rtol=1e-9, atol=1e-12)
    assert np.allclose(run.force.values[:-1], -gain * run.u.values[:-1], rtol=1e-12)  # what was held, recorded
    c = 0.5
    ramp = sampled_run(sled, State(u=0.0, omega=0.0), lambda t, y: (c * t, 0.0), times,
                       feedforward=lambda t: (c * t, 0.0))
    assert np.allclose(ramp.u.values, c * times**2 / (2 * M), rtol=1e-9, atol=1e-12)
    held = sampled_run(sled, State(u=0.0, omega=0.0), lambda t, y: (c * t, 0.0), times)  # without: a staircase
    assert held.u.values[-1] == pytest.approx(c * h * h * np.arange(len(times) - 1).sum() / M, rel=1e-9)
    assert ramp.attrs["sampled"] == pytest.approx(h)


def test_the_plan_figure_draws_the_maneuvers_road_and_every_body():
    """The lane change's road: edges half a lane outside both lanes' centres (the shift apart), the centre
    line dashed between them; the bay holds the last body's footprint at the end (shapely); the panels say
    their units."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon as Patch
    from shapely.geometry import Polygon

    from ntrailer.plan.optimal import default_footprints, footprint_polygons
    from ntrailer.plot.plan import plot_plan

    v = truck()
    fig = plot_plan(plan(v, lane_change(width=3.0), speed=1.0, dt=0.5))
    plane = fig.axes[0]
    flat = {round(float(l.get_ydata()[0]), 9): l.get_linestyle() for l in plane.lines
            if len(l.get_ydata()) == 2 and np.ptp(l.get_ydata()) == 0}
    assert {-1.5, 4.5} <= set(flat) and flat[1.5] == "--" and flat[-1.5] == "-"
    bodies = [p for p in plane.patches if isinstance(p, Patch) and p.get_zorder() == 2]
    assert len({p.get_facecolor()[:3] for p in bodies}) == v.n + 1  # every body its own colour
    assert len(bodies) % (v.n + 1) == 0 and len(bodies) >= 5 * (v.n + 1)  # at every snapshot
    assert "mass length / time^2" in fig.axes[1].get_ylabel() and "time units" in fig.axes[-1].get_xlabel()
    plt.close(fig)
    ds = plan(v, reverse_into_bay(6.0), speed=1.0, dt=0.5)
    fig = plot_plan(ds)
    fp = default_footprints(v)
    last = Polygon(footprint_polygons(fp, ds.axle_x.values[-1], ds.axle_y.values[-1], ds.heading.values[-1])[-1])
    bays = [Polygon(p.get_xy()) for p in fig.axes[0].patches if isinstance(p, Patch) and p.get_zorder() == 0]
    assert any(b.contains(last) and b.area < 30 * last.area for b in bays)  # a bay (16 times it), not the road (600)
    plt.close(fig)
