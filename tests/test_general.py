"""General convoys (spec §11): the general field against independent references.

Expected values come from the source's transcription (tests/reference.py), the first-principles
solver in maximal coordinates (ntrailer.verify.maximal: positions from the hitch geometry, energy
body by body, knife edges as multipliers), closed forms, and quadrature of saved speeds.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ntrailer import State, simulate
from ntrailer import mechanics as mk
from ntrailer.applied import Inputs, Schedule, Sine, from_schedule_csv
from ntrailer.errors import NTrailerError
from ntrailer.vehicle import Vehicle
from ntrailer.verify import maximal_coordinates, random_general_case, verify
from ntrailer.verify.maximal import accelerations_and_multipliers
from reference import direct_field


def source_vehicle(rng, n):
    return Vehicle(n=n, M=rng.uniform(0.5, 3), J0=rng.uniform(0.1, 1), a=rng.uniform(-0.8, 0.8),
                   m=rng.uniform(0.3, 2), J=rng.uniform(0.0, 0.5), ell=rng.uniform(0.5, 2))


@pytest.mark.parametrize("n", range(9))
def test_general_field_at_the_source_parameters_is_3_1(n):
    """Both representations of the general field equal [3.1] transcribed product by product, also at
    singular configurations (some cos alpha_k = 0), with structural zeros and without."""
    import heyoka as hy

    rng = np.random.default_rng(100 + n)
    for trial in range(4):
        v = source_vehicle(rng, n)
        alpha = rng.uniform(-3, 3, n)
        if n and trial >= 2:
            alpha[rng.integers(n)] = rng.choice([np.pi / 2, -np.pi / 2])
        u, w, th = rng.normal(), rng.normal(), rng.uniform(-3, 3)
        want = direct_field(u, w, list(alpha), v)[0]
        p = mk.parameters(v)
        arr = mk.vector_field(np.array([u, w, *alpha, 0.1, 0.2, th]), p)
        floats = mk.field_expressions(u, w, list(alpha), th, list(p), math)
        structural = mk.field_expressions(u, w, list(alpha), th, [0 if x == 0 else x for x in p], math)
        for got in (arr[: n + 2], floats[: n + 2], structural[: n + 2]):
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-13)
        # heyoka's form, evaluated by heyoka's own compiled function
        vs = list(hy.make_vars(*[f"z{i}" for i in range(n + 5)]))
        ex = mk.field_expressions(vs[0], vs[1], vs[2 : 2 + n], vs[-1], [hy.par[i] for i in range(len(p))], hy)
        cf = hy.cfunc(ex, vars=vs)
        got = cf(np.array([u, w, *alpha, 0.1, 0.2, th]), pars=p)
        np.testing.assert_allclose(got[: n + 2], want, rtol=1e-12, atol=1e-13)


def _first_principles_rhs(v, y, inputs, t=0.0):
    """(udot, omegadot, alphadot) from the multiplier system in maximal coordinates."""
    n = v.n
    s = State.from_vector(y)
    q, qd = maximal_coordinates(v, s)
    inputs = inputs.for_vehicle(n)
    qdd, _ = accelerations_and_multipliers(v, q, qd, force=float(inputs.force(t)), torque=float(inputs.torque(t)),
                                           drag=inputs.axle_drag, axle_force=inputs.axle_force)
    th, thd = q[2:], qd[2:]
    udot = qdd[0] * np.cos(th[0]) + qdd[1] * np.sin(th[0]) + thd[0] * (-qd[0] * np.sin(th[0]) + qd[1] * np.cos(th[0]))
    return np.concatenate([[udot, qdd[2]], thd[:-1] - thd[1:]])


@pytest.mark.parametrize("n", [0, 1, 2, 4, 7])
def test_general_field_equals_first_principles_at_random_points(n):
    rng = np.random.default_rng(7 + n)
    for _ in range(5):
        v, s, inputs = random_general_case(rng, n)
        y = s.vector()
        inputs = inputs.for_vehicle(n)
        c, f = np.array(inputs.axle_drag), np.array(inputs.axle_force)
        got = mk.vector_field(y, mk.parameters(v), force=float(inputs.force(0.0)), torque=float(inputs.torque(0.0)),
                              drag=c, axle_force=f)
        np.testing.assert_allclose(got[: n + 2], _first_principles_rhs(v, y, inputs), rtol=1e-11, atol=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("n", range(7))
def test_random_general_convoys_with_forces_agree_with_first_principles_over_t10(n):
    rng = np.random.default_rng(2024 + n)
    v, s, inputs = random_general_case(rng, n)
    d = verify(v, s, 10.0, inputs=inputs)
    assert d["max"] < 1e-8, d


def test_schedules_agree_with_first_principles():
    rng = np.random.default_rng(5)
    v, s, _ = random_general_case(rng, 2)
    inputs = Inputs(force=Schedule((0.0, 1.3, 4.0, 7.5), (0.0, 1.0, -0.5, 0.2)),
                    torque=Schedule((0.0, 2.2, 6.0), (0.1, -0.2, 0.0)), axle_drag=0.1)
    d = verify(v, s, 10.0, inputs=inputs)
    assert d["max"] < 1e-8, d


def _simpson(t, f):
    from scipy.integrate import cumulative_simpson

    return cumulative_simpson(f, x=t, initial=0.0)


def _geometric_speeds_and_energy(v, state):
    """Every axle's speed u_i, yaw rate omega_i and the kinetic energy, from the hitch geometry alone:
    thetadot_i from the knife edges (the first-principles solver's velocities_from_reduced), axle
    velocities pdot_i = pdot_(i-1) - b_i thetadot_(i-1) l_(i-1) - l_i thetadot_i l_i, centres of mass
    pdot_i + a_i thetadot_i l_i, energy summed body by body (nothing from ntrailer.mechanics)."""
    q, qd = maximal_coordinates(v, state)
    th, thd = q[2:], qd[2:]
    e = np.stack([np.cos(th), np.sin(th)], axis=1)
    left = np.stack([-np.sin(th), np.cos(th)], axis=1)
    pd = [qd[:2]]
    for i in range(1, v.n + 1):
        pd.append(pd[-1] - v.hitch_offset[i - 1] * thd[i - 1] * left[i - 1] - v.drawbar[i - 1] * thd[i] * left[i])
    pd = np.array(pd)
    speeds = np.einsum("ik,ik->i", e, pd)
    vc = pd + (np.array(v.com) * thd)[:, None] * left
    E = 0.5 * np.sum(np.array(v.mass) * np.sum(vc**2, axis=1) + np.array(v.inertia) * thd**2)
    return speeds, thd, E


def test_energy_balance_with_every_kind_of_input():
    """E(t) - E(0) = work(t), the work found by quadrature of the power the test computes from the saved
    per-body speeds and the inputs' own values (not from the code's `power` or `work`)."""
    rng = np.random.default_rng(11)
    v, s, _ = random_general_case(rng, 3)
    knots = (0.0, 1.0, 2.5, 4.0)
    inputs = Inputs(force=Sine(0.2, 0.6, 1.7, 0.3), torque=Schedule(knots, (0.2, -0.1, 0.3, 0.0)),
                    axle_drag=[0.1, 0.05, 0.2, 0.0], axle_force=[0.0, -0.1, 0.05, 0.1])
    dt = 1e-3
    traj = simulate(v, s, 5.0, dt=dt, inputs=inputs)
    t = traj.time.values
    us, ws = traj.axle_speed.values, traj.yaw_rate.values
    c, f = np.array(inputs.for_vehicle(3).axle_drag), np.array(inputs.for_vehicle(3).axle_force)
    P = inputs.force(t) * us[:, 0] + inputs.torque(t) * ws[:, 0] + np.sum((f - c * us) * us, axis=1)
    # Simpson piece by piece between the schedule's knots (the power has kinks there)
    work = np.zeros_like(t)
    edges = [np.searchsorted(t, k - dt / 2) for k in knots[1:]] + [len(t) - 1]
    start, base = 0, 0.0
    for end in edges:
        seg = _simpson(t[start : end + 1], P[start : end + 1])
        work[start : end + 1] = base + seg
        base, start = work[end], end
    E = traj.energy.values
    scale = np.max(np.abs(E))
    assert np.max(np.abs(E - E[0] - work)) / scale < 1e-10
    # the saved speeds and the energy against the hitch geometry, along the run
    for i in range(0, len(t), 250):
        st = State(float(traj.u[i]), float(traj.omega[i]), traj.alpha[i].values.tolist(), theta=float(traj.theta[i]))
        speeds, rates, E_geo = _geometric_speeds_and_energy(v, st)
        np.testing.assert_allclose(us[i], speeds, rtol=1e-12, atol=1e-13)
        np.testing.assert_allclose(ws[i], rates, rtol=1e-12, atol=1e-13)
        assert math.isclose(E[i], E_geo, rel_tol=1e-12)
    assert abs(E[-1] - E[0]) / scale > 1e-3  # the forces did work: the check above is not vacuous
    info = traj.ntrailer.summary()
    assert info["max_rel_energy_balance_error"] < 1e-10


def test_constant_traction_accelerates_a_single_body_as_F_over_m():
    v = Vehicle(mass=[2.5], inertia=[0.7], com=[0.0])
    traj = simulate(v, State(0.3, 0.0, [], theta=0.4), 4.0, dt=0.5, inputs=Inputs(force=1.5))
    t = traj.time.values
    np.testing.assert_allclose(traj.u.values, 0.3 + 1.5 / 2.5 * t, rtol=1e-13)
    np.testing.assert_allclose(traj.omega.values, 0.0, atol=1e-15)
    dist = 0.3 * t + 0.5 * 1.5 / 2.5 * t**2
    np.testing.assert_allclose(traj.x.values, dist * math.cos(0.4), rtol=1e-12)
    np.testing.assert_allclose(traj.y.values, dist * math.sin(0.4), rtol=1e-12)


@pytest.mark.parametrize("engine", ["heyoka", "scipy"])
def test_drag_alone_decays_the_sleigh_exponentially(engine):
    m, c = 1.7, 0.4
    v = Vehicle(mass=[m], inertia=[0.5], com=[0.0])
    traj = simulate(v, State(2.0, 0.0, []), 5.0, dt=0.25, engine=engine, inputs=Inputs(axle_drag=[c]))
    np.testing.assert_allclose(traj.u.values, 2.0 * np.exp(-c * traj.time.values / m), rtol=1e-10)


def test_off_axle_radii_when_the_trailer_turns_with_the_car():
    """At a shape where alphadot_1 = 0 the two axles run on concentric circles: with hitch b behind
    B0's axle and drawbar l, the centre O is on B0's axle line at distance r_0 and on B1's axle line at
    r_1; the hitch H is b behind B0's axle, so |OH|^2 = r_0^2 + b^2 = r_1^2 + l^2 (H is l ahead of B1's
    axle, on its axis, perpendicular to O's direction from that axle)."""
    from scipy.optimize import brentq

    b, ell = 0.6, 1.4
    v = Vehicle(mass=[2.0, 1.0], inertia=[0.5, 0.3], com=[0.2, 0.1], drawbar=[ell], hitch_offset=[b])
    u, w = 1.0, 0.3
    p = mk.parameters(v)
    alpha = brentq(lambda a: mk.vector_field(np.array([u, w, a, 0, 0, 0]), p)[2], 0.0, 1.5)
    us, ws = mk.body_speeds(u, w, np.array([alpha]), p)
    r0, r1 = us[0] / ws[0], us[1] / ws[1]
    assert math.isclose(ws[0], ws[1], rel_tol=1e-12)
    assert math.isclose(r1**2, r0**2 + b**2 - ell**2, rel_tol=1e-10)


def test_axle_positions_follow_the_hitch_geometry():
    v = Vehicle(mass=[2.0, 1.0, 1.0], inertia=[0.5, 0.3, 0.3], drawbar=[1.5, 1.0], hitch_offset=[0.5, -0.25])
    traj = simulate(v, State(0.0, 0.0, [np.pi / 2, 0.0]), 1.0, dt=1.0)
    x, y = traj.axle_x.values[0], traj.axle_y.values[0]
    # B0 at the origin heading +x; its hitch 0.5 behind: (-0.5, 0); B1 heads -y... theta_1 = -pi/2, so
    # its axle is 1.5 behind the hitch along e_1 = (0, -1): (-0.5, 1.5); hitch 2 is 0.25 ahead of B1's
    # axle: (-0.5, 1.25); B2 (theta_2 = -pi/2) 1.0 behind it: (-0.5, 2.25)
    np.testing.assert_allclose(x, [0.0, -0.5, -0.5], atol=1e-14)
    np.testing.assert_allclose(y, [0.0, 1.5, 2.25], atol=1e-14)


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 5), st.integers(0, 2**31 - 1), st.floats(-3, 3), st.floats(-5, 5), st.floats(-5, 5))
def test_the_general_field_is_se2_invariant(n, seed, dth, dx, dy):
    rng = np.random.default_rng(seed)
    v, s, inputs = random_general_case(rng, n)
    inputs = inputs.for_vehicle(n)
    p = mk.parameters(v)
    kw = dict(force=0.3, torque=-0.1, drag=np.array(inputs.axle_drag), axle_force=np.array(inputs.axle_force))
    y = s.vector()
    moved = y.copy()
    c, sn = math.cos(dth), math.sin(dth)
    moved[-3], moved[-2] = c * y[-3] - sn * y[-2] + dx, sn * y[-3] + c * y[-2] + dy
    moved[-1] = y[-1] + dth
    f, g = mk.vector_field(y, p, **kw), mk.vector_field(moved, p, **kw)
    np.testing.assert_allclose(g[: n + 2], f[: n + 2], rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(g[-3:-1], [c * f[-3] - sn * f[-2], sn * f[-3] + c * f[-2]], atol=1e-12)


@settings(max_examples=8, deadline=None)
@given(st.integers(1, 4), st.integers(0, 2**31 - 1))
def test_heyoka_and_scipy_agree_on_random_general_convoys(n, seed):
    v, s, inputs = random_general_case(np.random.default_rng(seed), n)
    a = simulate(v, s, 3.0, dt=0.5, engine="heyoka", inputs=inputs)
    b = simulate(v, s, 3.0, dt=0.5, engine="scipy", tol=1e-13, inputs=inputs)
    for name in ("u", "omega", "alpha", "x", "y", "theta", "work"):
        np.testing.assert_allclose(a[name].values, b[name].values, atol=1e-9)


def test_mass_matrix_is_the_energy_form_and_reduces_to_R():
    rng = np.random.default_rng(3)
    from ntrailer.dynamics import inertia_R

    for n in range(5):
        v = source_vehicle(rng, n)
        alpha = rng.uniform(-2, 2, n)
        m11, m12, m22 = mk.mass_matrix(alpha, mk.parameters(v))
        assert math.isclose(m11, float(inertia_R(alpha, v.source_params)), rel_tol=1e-13)
        assert m12 == 0 and math.isclose(m22, v.I0, rel_tol=1e-13)
        v, s, _ = random_general_case(rng, n)
        m11, m12, m22 = mk.mass_matrix(np.array(s.alpha), mk.parameters(v))
        E = 0.5 * (m11 * s.u**2 + 2 * m12 * s.u * s.omega + m22 * s.omega**2)
        assert math.isclose(E, _geometric_speeds_and_energy(v, s)[2], rel_tol=1e-12)  # the kinetic energy


# -- the vehicle's two forms and its errors --------------------------------------------------------
def test_the_source_form_means_the_per_body_lists():
    v = Vehicle(n=2, M=2.0, J0=0.6, a=0.4, m=1.0, J=0.2, ell=1.5)
    w = Vehicle(mass=[2.0, 1.0, 1.0], inertia=[0.6, 0.2, 0.2], com=[0.4, 0, 0], drawbar=[1.5, 1.5],
                hitch_offset=[0, 0])
    assert v == w and w.is_source and w.to_dict() == v.to_dict()
    assert Vehicle.from_dict(w.to_body_dict()) == v


@pytest.mark.parametrize("kwargs, text", [
    (dict(mass=[1, 1, -1], inertia=[1, 1, 1], drawbar=[1, 1]), "`mass[2]` = -1.0: must be > 0"),
    (dict(mass=[1, 1], inertia=[1, 1], drawbar=[-2.0]), "`drawbar[1]` = -2.0: must be > 0"),
    (dict(mass=[1, 1], inertia=[1, -0.5], drawbar=[1]), "`inertia[1]` = -0.5: must be >= 0"),
    (dict(mass=[1, 1], inertia=[1, 1], drawbar=[1, 1]), "`drawbar` must be a list of 1 real numbers"),
    (dict(mass=[1, 1], inertia=[1, 1, 1], drawbar=[1]), "`inertia` must be a list of 2 real numbers"),
    (dict(mass=[1, 1], inertia=[1, 1]), "missing vehicle field `drawbar`"),
    (dict(n=1, M=1, J0=1, a=0, m=1, J=0, ell=1, hitch_offset=[0.2]), "either in the source's form"),
])
def test_vehicle_errors_name_the_body_and_field(kwargs, text):
    with pytest.raises(NTrailerError) as e:
        Vehicle(**kwargs)
    assert text in str(e.value)


def test_source_only_quantities_say_which_assumption_fails():
    v = Vehicle(mass=[2, 1, 1], inertia=[0.5, 0.2, 0.2], drawbar=[1, 1], hitch_offset=[0, 0.3])
    with pytest.raises(NTrailerError, match=r"hitch_offset\[2\] = 0.3"):
        v.ell


def test_inputs_errors():
    with pytest.raises(NTrailerError, match="must increase"):
        Schedule((0.0, 2.0, 1.0), (0, 0, 0))
    with pytest.raises(NTrailerError, match=r"`period` must be > 0"):
        Sine(period=0.0)
    with pytest.raises(NTrailerError, match=r"axle_drag\[1\]` = -0.1"):
        Inputs(axle_drag=[0.0, -0.1])
    with pytest.raises(NTrailerError, match=r"n \+ 1 = 3"):
        Inputs(axle_drag=[0.0, 0.1]).for_vehicle(2)


def test_schedule_csv(tmp_path):
    good = tmp_path / "s.csv"
    good.write_text("t,force,torque\n0,0,0.1\n2,1.5,0\n")
    F, T = from_schedule_csv(good)
    assert F(1.0) == 0.75 and T(5.0) == 0.0
    bad = tmp_path / "b.csv"
    bad.write_text("t,force\n0,1\n")
    with pytest.raises(NTrailerError, match=r"lacks column\(s\) \['torque'\]"):
        from_schedule_csv(bad)


def test_engines_that_cannot_take_an_input_say_which_can():
    v = Vehicle(mass=[1.0], inertia=[0.5])
    with pytest.raises(NTrailerError, match="engine='scipy'"):
        simulate(v, State(1.0, 0.0, []), 1.0, engine="heyoka", inputs=Inputs(force=lambda t, y: 1.0))
    traj = simulate(v, State(1.0, 0.0, []), 1.0, dt=0.5, engine="scipy", inputs=Inputs(force=lambda t, y: 1.0))
    np.testing.assert_allclose(traj.u.values, [1.0, 1.5, 2.0], rtol=1e-12)
    with pytest.raises(NTrailerError, match="engine 'jax' takes .* not a Python callable; use engine='scipy'"):
        simulate(v, State(1.0, 0.0, []), 1.0, engine="jax", inputs=Inputs(force=lambda t, y: 1.0))
    # auto chooses the engine that takes a callable
    auto = simulate(v, State(1.0, 0.0, []), 1.0, dt=0.5, inputs=Inputs(force=lambda t, y: 1.0))
    assert auto.attrs["engine"] == "scipy" and "Python" in auto.attrs["engine_choice"]
    np.testing.assert_allclose(auto.u.values, [1.0, 1.5, 2.0], rtol=1e-12)


def test_the_jax_engine_integrates_general_convoys_with_constant_and_sine_inputs():
    v, s, inputs = random_general_case(np.random.default_rng(77), 3)
    a = simulate(v, s, 3.0, dt=0.5, engine="jax", tol=1e-13, inputs=inputs)
    b = simulate(v, s, 3.0, dt=0.5, engine="heyoka", inputs=inputs)
    for name in ("u", "omega", "alpha", "x", "y", "theta", "work"):
        np.testing.assert_allclose(a[name].values, b[name].values, atol=1e-9)


def test_a_general_trajectory_round_trips_through_netcdf(tmp_path):
    from ntrailer.io import load_trajectory

    v, s, inputs = random_general_case(np.random.default_rng(1), 2)
    traj = simulate(v, s, 1.0, dt=0.5, inputs=inputs)
    path = traj.ntrailer.save(tmp_path / "g.nc")
    back = load_trajectory(path)
    assert back.ntrailer.vehicle == v
    np.testing.assert_array_equal(back.work.values, traj.work.values)


@pytest.mark.parametrize("n", [0, 1, 3, 5])
def test_lateral_forces_of_general_convoys_with_forces_match_the_multipliers(n):
    """Newton–Euler from the last body forward against the first-principles knife-edge multipliers."""
    v, s, inputs = random_general_case(np.random.default_rng(40 + n), n)
    traj = simulate(v, s, 3.0, dt=0.1, lateral_forces=True, inputs=inputs)
    q0, qd0 = maximal_coordinates(v, s)
    from ntrailer.verify.maximal import integrate_maximal

    _, lam = integrate_maximal(v, q0, qd0, traj.time.values, inputs=inputs)
    np.testing.assert_allclose(traj.lateral_force.values, lam, atol=1e-8 * (1 + np.abs(lam).max()))
    # and at a singular shape (a trailer at right angles), pointwise
    if n:
        y = s.vector()
        y[2] = np.pi / 2
        st = State.from_vector(y)
        q, qd = maximal_coordinates(v, st)
        i = inputs.for_vehicle(n)
        _, lam0 = accelerations_and_multipliers(v, q, qd, force=float(i.force(0.0)), torque=float(i.torque(0.0)),
                                                drag=i.axle_drag, axle_force=i.axle_force)
        from ntrailer.lateral import lateral_forces

        got = lateral_forces(v, y[None, :], inputs=inputs, times=np.array([0.0]))[0]
        np.testing.assert_allclose(got, lam0, atol=1e-11 * (1 + np.abs(lam0).max()))


def _first_principles_jacobian(v, u, alpha, h=1e-6):
    """(omega, alpha) block of the Jacobian of the first-principles (udot, omegadot, alphadot), by central
    differences of the multiplier solver (nothing from ntrailer.mechanics)."""
    n = v.n
    x0 = np.array([0.0, *alpha])
    cols = []
    for j in range(n + 1):
        d = np.zeros(n + 1)
        d[j] = h
        f = [_first_principles_rhs(v, np.array([u, *(x0 + sgn * d), 0.0, 0.0, 0.0]), Inputs())[1:] for sgn in (1, -1)]
        cols.append((f[0] - f[1]) / (2 * h))
    return np.array(cols).T


@pytest.mark.parametrize("kind", ["on-axle heterogeneous", "off-axle"])
def test_equilibria_of_general_convoys_against_first_principles(kind):
    from ntrailer.analysis.equilibria import closed_form_applies, equilibria

    rng = np.random.default_rng(8)
    n = 3
    if kind == "on-axle heterogeneous":
        v = Vehicle(mass=rng.uniform(0.5, 2, n + 1), inertia=rng.uniform(0.1, 1, n + 1), com=[0.4, 0, 0, 0],
                    drawbar=rng.uniform(0.5, 2, n))
    else:
        v = Vehicle(mass=rng.uniform(0.5, 2, n + 1), inertia=rng.uniform(0.1, 1, n + 1), com=rng.uniform(-0.4, 0.4, n + 1),
                    drawbar=rng.uniform(0.5, 2, n), hitch_offset=rng.uniform(-0.4, 0.4, n))
    assert closed_form_applies(v) == (kind == "on-axle heterogeneous")
    eqs = equilibria(v, 1.3)
    assert len(eqs) == 2 ** (n + 1)
    for e in eqs:
        # on the level: E = m_total V^2 / 2 is checked through the first-principles energy of the state
        q, qd = maximal_coordinates(v, State(e.u, 0.0, list(e.alpha)))
        want = np.linalg.eigvals(_first_principles_jacobian(v, e.u, e.alpha))
        got = np.array(e.eigenvalues_numerical, dtype=complex)
        np.testing.assert_allclose(np.sort_complex(got), np.sort_complex(want), atol=1e-6)
        if kind == "on-axle heterogeneous":
            V = math.sqrt(2 * 1.3 / sum(v.mass))
            np.testing.assert_allclose(abs(e.u), V, rtol=1e-13)
    if kind == "on-axle heterogeneous":  # a > 0: forward unfolded is the one stable node, as for the source
        kinds = {e.sigma: e.kind for e in eqs}
        assert kinds[(1, 1, 1, 1)] == "stable node" and kinds[(-1, 1, 1, 1)] == "unstable node"


@pytest.mark.parametrize("engine", ["heyoka", "jax"])
def test_ensembles_of_general_convoys_match_single_runs(engine):
    """Batches of general convoys (different hitches, one of them zero) against single scipy runs."""
    from ntrailer.ensemble import ensemble

    rng = np.random.default_rng(31)
    cases = [random_general_case(rng, 2) for _ in range(5)]
    vs = [c[0] for c in cases]
    vs[1] = vs[1].replace(hitch_offset=[0.0, vs[1].hitch_offset[1]])  # a structural zero in one vehicle only
    Y0 = np.stack([c[1].vector() for c in cases])
    ds = ensemble(vs, Y0, 4.0, engine=engine, observables=("final_state", "time_average", "energy_error"))
    for i, (v, s, _) in enumerate(cases):
        ref = simulate(vs[i], s, 4.0, dt=0.01, engine="scipy", tol=1e-13)
        assert abs(float(ds.u_final[i]) - float(ref.u[-1])) < 1e-9
        np.testing.assert_allclose(ds.alpha_final[i].values, ref.alpha[-1].values, atol=1e-9)
        from scipy.integrate import simpson

        assert abs(float(ds.u_mean[i]) - simpson(ref.u.values, x=ref.time.values) / 4.0) < 1e-8
    assert float(ds.energy_error.max()) < 1e-9


def test_a_sweep_varies_a_per_body_field(tmp_path):
    from ntrailer.sweep import open_results, parse_sweep, run_sweep

    spec = parse_sweep({
        "base": {"vehicle": {"mass": [2.0, 1.0, 0.8], "inertia": [0.5, 0.2, 0.1], "com": [0.3, 0.0, 0.1],
                             "drawbar": [1.2, 1.0]},
                 "initial": {"u": 1.0, "omega": 0.3, "alpha": [0.2, -0.1]}, "run": {"t_final": 5.0}},
        "vary": {"vehicle.hitch_offset[1]": [-0.3, 0.0, 0.4], "vehicle.mass[2]": [0.8, 1.5]},
        "sweep": {"observables": ["final_state", "energy_error"], "chunk": 2}})
    assert spec.dims == ("hitch_offset_1", "mass_2")
    run_sweep(spec, tmp_path / "s.zarr", scheduler="synchronous")
    ds = open_results(tmp_path / "s.zarr")
    for i, b in enumerate([-0.3, 0.0, 0.4]):
        for j, m2 in enumerate([0.8, 1.5]):
            v = Vehicle(mass=[2.0, 1.0, m2], inertia=[0.5, 0.2, 0.1], com=[0.3, 0.0, 0.1], drawbar=[1.2, 1.0],
                        hitch_offset=[b, 0.0])
            ref = simulate(v, State(1.0, 0.3, [0.2, -0.1]), 5.0, dt=5.0, engine="scipy", tol=1e-13)
            assert abs(float(ds.u_final[i, j]) - float(ref.u[-1])) < 1e-9
            np.testing.assert_allclose(ds.alpha_final[i, j].values, ref.alpha[-1].values, atol=1e-9)
    assert float(ds.energy_error.max()) < 1e-10
    with pytest.raises(NTrailerError, match=r"hitch_offset\[k\] with k >= 1"):
        parse_sweep({**{"base": spec.base}, "vary": {"vehicle.hitch_offset[0]": [0.1]}})


def test_the_truck_example_runs_from_its_scenario_file(tmp_path):
    """examples/truck.toml: per-body vehicle, a schedule CSV found next to the file, drag; through the CLI."""
    import json
    from pathlib import Path

    from typer.testing import CliRunner

    from ntrailer.cli import app

    cfg = Path(__file__).parent.parent / "examples" / "truck.toml"
    out = tmp_path / "truck.nc"
    res = CliRunner().invoke(app, ["simulate", "--config", str(cfg), "--out", str(out), "--json", "--quiet"])
    assert res.exit_code == 0, res.output
    info = json.loads(res.stdout)
    assert info["n"] == 3 and info["max_rel_energy_balance_error"] < 1e-12
    from ntrailer.io import load_trajectory

    ds = load_trajectory(out)
    F, T = from_schedule_csv(cfg.parent / "truck-schedule.csv")
    np.testing.assert_allclose(ds.force.values, F(ds.time.values), atol=1e-15)
    np.testing.assert_allclose(ds.torque.values, T(ds.time.values), atol=1e-15)
    assert ds.ntrailer.vehicle.hitch_offset == (0.6, -0.2, 0.5)
    res = CliRunner().invoke(app, ["equilibria", "--config", str(cfg), "--energy", "1", "--physical-only"])
    assert res.exit_code == 0 and "numerical: Jacobian of the general field" in res.output


def test_ensembles_with_applied_forces_match_single_runs():
    """Per-trajectory forces (constants and sines mixed in one batch, drag on some axles) against scipy runs;
    energy_error is then the energy balance's."""
    from ntrailer.ensemble import ensemble

    rng = np.random.default_rng(12)
    cases = [random_general_case(rng, 2) for _ in range(4)]
    vs, Y0 = [c[0] for c in cases], np.stack([c[1].vector() for c in cases])
    per = [cases[0][2], Inputs(force=0.3), Inputs(torque=Sine(0.0, 0.2, 3.0, 0.0), axle_drag=[0.0, 0.1, 0.0]),
           Inputs()]
    ds = ensemble(vs, Y0, 4.0, inputs=per, observables=("final_state", "time_average", "energy_error"))
    for i in range(4):
        ref = simulate(vs[i], State.from_vector(Y0[i]), 4.0, dt=4.0, engine="scipy", tol=1e-13, inputs=per[i])
        assert abs(float(ds.u_final[i]) - float(ref.u[-1])) < 1e-9
        np.testing.assert_allclose(ds.alpha_final[i].values, ref.alpha[-1].values, atol=1e-9)
    assert float(ds.energy_error.max()) < 1e-10
    with pytest.raises(NTrailerError, match="constant and sine"):
        ensemble(vs, Y0, 1.0, inputs=Inputs(force=Schedule((0.0, 1.0), (0.0, 1.0))))


def test_a_sweep_varies_an_input_parameter(tmp_path):
    from ntrailer.sweep import open_results, parse_sweep, run_sweep

    base = {"vehicle": {"n": 1}, "initial": {"u": 1.0, "omega": 0.2, "alpha": [0.1]}, "run": {"t_final": 6.0},
            "inputs": {"force": {"offset": 0.1, "period": 2.0}, "axle_drag": 0.05}}
    spec = parse_sweep({"base": base, "vary": {"inputs.force.amplitude": [0.0, 0.5], "inputs.axle_drag[1]": [0.0, 0.3]},
                        "sweep": {"observables": ["final_state", "energy_error"]}})
    assert spec.dims == ("force_amplitude", "axle_drag_1")
    run_sweep(spec, tmp_path / "f.zarr", scheduler="synchronous")
    ds = open_results(tmp_path / "f.zarr")
    from ntrailer.scenario import DEFAULTS

    v = Vehicle.from_dict({**DEFAULTS["vehicle"], "n": 1})
    for i, amp in enumerate([0.0, 0.5]):
        for j, c1 in enumerate([0.0, 0.3]):
            inputs = Inputs(force=Sine(0.1, amp, 2.0, 0.0), axle_drag=[0.05, c1])
            ref = simulate(v, State(1.0, 0.2, [0.1]), 6.0, dt=6.0, engine="scipy", tol=1e-13, inputs=inputs)
            assert abs(float(ds.u_final[i, j]) - float(ref.u[-1])) < 1e-9
    assert float(ds.energy_error.max()) < 1e-10
    with pytest.raises(NTrailerError, match=r"inputs.force.<offset\|amplitude"):
        parse_sweep({"base": base, "vary": {"inputs.force.speed": [1.0]}})


def test_the_source_field_kept_as_the_special_case_agrees_with_the_general_field():
    """Coasting source vehicles integrate the source's field [3.1] (cheaper per step); both fields agree
    to rounding at random points, singular shapes included, in both representations."""
    from ntrailer import dynamics

    rng = np.random.default_rng(21)
    for n in range(0, 12):
        v = source_vehicle(rng, n)
        Y = np.column_stack([rng.normal(size=(20, 2)), rng.uniform(-3, 3, (20, n)), rng.normal(size=(20, 3))])
        if n:
            Y[::4, 2 + rng.integers(n)] = np.pi / 2
        a, b = dynamics.vector_field(Y, v.source_params), mk.vector_field(Y, mk.parameters(v))
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-13)
        for y in Y[:3]:
            e1 = dynamics.field_expressions(y[0], y[1], list(y[2 : 2 + n]), y[-1], tuple(v.source_params), math)
            e2 = mk.field_expressions(y[0], y[1], list(y[2 : 2 + n]), y[-1], list(mk.parameters(v)), math)
            np.testing.assert_allclose(np.array(e1, float), np.array(e2, float), rtol=1e-12, atol=1e-13)


@pytest.mark.parametrize("args, text", [
    (["--mass", "2,-1", "--inertia", "0.5,0.2", "--drawbar", "1"], "`mass[1]` = -1.0: must be > 0"),
    (["--mass", "2,1", "--inertia", "0.5,0.2", "--drawbar", "1,1"], "`drawbar` must be a list of 1 real numbers"),
    (["--mass", "2,1", "--inertia", "0.5,0.2", "--drawbar", "1", "--axle-drag", "0.1,0.1,0.1"], "n + 1 = 2"),
    (["--mass", "2,1", "--inertia", "0.5,0.2", "--drawbar", "1", "--M", "3"], "not both"),
    (["--schedule", "SCHED"], "must increase"),
    (["--schedule", "NOCOLS"], "lacks column(s) ['torque']"),
])
def test_cli_errors_for_general_convoys_write_nothing(tmp_path, args, text):
    from typer.testing import CliRunner

    from ntrailer.cli import app

    (tmp_path / "s.csv").write_text("t,force,torque\n0,0,0\n2,1,0\n1,0,0\n")
    (tmp_path / "c.csv").write_text("t,force\n0,1\n")
    args = [str(tmp_path / "s.csv") if a == "SCHED" else str(tmp_path / "c.csv") if a == "NOCOLS" else a for a in args]
    out = tmp_path / "out"
    out.mkdir()
    res = CliRunner().invoke(app, ["simulate", *args, "--out", str(out / "r.nc"), "--plot", str(out / "r.png")])
    assert res.exit_code == 2 and text in res.output, res.output
    assert list(out.iterdir()) == []
