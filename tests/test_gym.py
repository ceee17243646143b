"""ntrailer.gym: Gymnasium's own checker, seeded episodes, the physics of a step against independent values (a
closed form, the scipy engine, the other stepper), termination, the vector env and the batched variant."""

import math

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

import ntrailer.gym  # noqa: E402  (registers the environments)
from ntrailer import Inputs, State, presets, simulate  # noqa: E402
from ntrailer.errors import NTrailerError  # noqa: E402
from ntrailer.gym import OUTCOMES, BackIntoBayEnv, BackIntoBayVectorEnv  # noqa: E402

CAR = "car-caravan"


@pytest.fixture(scope="module")
def env():
    e = BackIntoBayEnv(preset=CAR, render_mode="rgb_array")
    yield e
    e.close()


def straight_at_goal(task):
    """A straight convoy at rest whose last axle sits on the goal: B0's axle lies sum(l_k + b_k) ahead of it along
    the goal heading (spec §11's hitch recursion with every alpha_k = 0)."""
    gx, gy, gh = task.goal
    reach = sum(task.vehicle.drawbar) + sum(task.vehicle.hitch_offset)
    n = task.n
    y = np.zeros(n + 5)
    y[n + 2 : n + 5] = gx + reach * math.cos(gh), gy + reach * math.sin(gh), gh
    return y


# the spaces are physical on purpose (N, rad/s, m): the checker's advice to normalise them is a warning, and
# gymnasium.wrappers.RescaleAction gives [-1, 1] to whoever wants it
@pytest.mark.filterwarnings("ignore:.*(normalized space|Box observation space):UserWarning")
def test_gymnasium_s_checker_passes():
    from gymnasium.utils.env_checker import check_env

    made = gymnasium.make("ntrailer/BackIntoBay-v0", preset=CAR, render_mode="rgb_array")
    check_env(made.unwrapped, skip_render_check=False)
    made.close()


def test_make_registers_the_environment_with_its_episode_limit():
    e = gymnasium.make("ntrailer/BackIntoBay-v0", preset=CAR)
    assert e.spec.max_episode_steps == 1000
    obs, _ = e.reset(seed=0)
    assert e.observation_space.contains(obs)
    e.close()


def test_a_seed_reproduces_an_episode_and_another_seed_does_not(env):
    rng = np.random.default_rng(7)
    actions = rng.uniform(env.action_space.low, env.action_space.high, size=(30, 2))

    def episode(seed):
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for a in actions:
            obs, *_ = env.step(a)
            out.append(obs)
        return np.array(out)

    a, b, c = episode(11), episode(11), episode(12)
    assert np.array_equal(a, b)
    assert not np.allclose(a[0], c[0])


def test_traction_from_rest_accelerates_the_whole_convoy_as_one_mass(env):
    # straight, steering held at 0: every axle moves at u, E = (sum m_i) u^2 / 2, so u = F t / sum m_i
    env.reset(seed=0)
    env.state = env.task.start.copy()
    F, steps = -800.0, 10
    for _ in range(steps):
        obs, *_ = env.step(np.array([F, 0.0]))
    n, m = env.task.n, sum(env.task.vehicle.mass)
    assert obs[n + 3] == pytest.approx(F * steps * env.dt / m, rel=1e-10)
    assert obs[n + 4] == pytest.approx(0.0, abs=1e-12) and np.allclose(obs[3 : 3 + n], 0.0, atol=1e-12)


def test_a_step_is_the_scipy_engine_s_run_with_the_inputs_held(env):
    env.reset(seed=5)
    actions = [np.array([-600.0, 0.4]), np.array([-900.0, -0.3]), np.array([200.0, 0.8])]
    v, n = env.task.vehicle, env.task.n
    y = env.state.copy()
    for a in actions:
        st = State(s=y[0], steer=y[1], alpha=list(y[2 : 2 + n]), x=y[n + 2], y=y[n + 3], theta=y[n + 4])
        run = simulate(v, st, env.dt, dt=env.dt, engine="scipy", inputs=Inputs(force=a[0], steer_rate=a[1]))
        last = run.isel(time=-1)
        y = np.array([float(last.front_speed), float(last.steer), *np.atleast_1d(last.alpha.values), float(last.x),
                      float(last.y), float(last.theta)])
        env.step(a)
        assert np.allclose(env.state, y, rtol=1e-9, atol=1e-9)


def test_the_batched_variant_steps_as_the_single_environment_does(env):
    envs = BackIntoBayVectorEnv(3, preset=CAR, tol=1e-11)
    obs_v, _ = envs.reset(seed=4)
    singles = []
    for k in range(3):
        e = BackIntoBayEnv(preset=CAR)
        e.reset(seed=0)
        e.state = envs.states[k].copy()
        singles.append(e)
    rng = np.random.default_rng(1)
    for _ in range(15):
        A = rng.uniform(envs.single_action_space.low, envs.single_action_space.high, size=(3, 2))
        obs_v, r_v, *_ = envs.step(A)
        for k, e in enumerate(singles):
            obs, r, *_ = e.step(A[k])
            assert np.allclose(obs, obs_v[k], rtol=1e-7, atol=1e-7)  # heyoka's Taylor method against diffrax
            assert r == pytest.approx(r_v[k], abs=1e-6)


def test_the_rewards_terms_add_up_and_success_ends_the_episode(env):
    env.reset(seed=0)
    env.state = straight_at_goal(env.task)
    obs, reward, terminated, truncated, info = env.step(np.zeros(2))
    assert info["outcome"] == "success" and terminated and not truncated
    assert reward == pytest.approx(sum(info["reward_terms"].values()))
    assert info["reward_terms"]["success"] == env.task.weights.success
    n = env.task.n
    assert np.allclose(obs[-3:], 0.0, atol=1e-9)  # the goal, seen from the last axle, is where it stands


@pytest.mark.parametrize("outcome", ["jackknife", "collision", "left_yard"])
def test_each_failure_ends_the_episode_with_its_penalty(env, outcome):
    env.reset(seed=0)
    y, n = env.task.start.copy(), env.task.n
    if outcome == "jackknife":
        y[2] = env.task.alpha_max + 0.05
    elif outcome == "collision":  # B0's axle in the middle of the bay's left wall, facing along it
        wall = env.task.obstacles[0]
        y[n + 2 : n + 5] = wall[:, 0].mean(), wall[:, 1].mean(), math.pi / 2
    else:
        y[n + 2] = env.task.yard[1] + 10.0
    env.state = y
    _, reward, terminated, _, info = env.step(np.zeros(2))
    assert info["outcome"] == outcome and terminated
    assert info["reward_terms"][outcome] == -getattr(env.task.weights, outcome)


def test_collisions_are_exact_rectangles_against_the_polygons():
    import shapely

    task = BackIntoBayEnv(preset=CAR).task
    rng = np.random.default_rng(3)
    Y = np.repeat(task.start[None], 400, axis=0)
    n = task.n
    x0, x1, y0, y1 = -8.0, 8.0, -12.0, 4.0
    Y[:, n + 2] = rng.uniform(x0, x1, 400)
    Y[:, n + 3] = rng.uniform(y0, y1, 400)
    Y[:, n + 4] = rng.uniform(-math.pi, math.pi, 400)
    Y[:, 2] = rng.uniform(-1.0, 1.0, 400)
    hit = task.collisions(task.corners(Y))
    walls = shapely.MultiPolygon([shapely.Polygon(o) for o in task.obstacles])
    # independent corners: each body's rectangle from its own axle and heading, built here
    heading = np.stack([Y[:, n + 4], Y[:, n + 4] - Y[:, 2]], axis=1)
    b, ell = task.vehicle.hitch_offset[0], task.vehicle.drawbar[0]
    ax = np.stack([Y[:, n + 2], Y[:, n + 2] - b * np.cos(heading[:, 0]) - ell * np.cos(heading[:, 1])], axis=1)
    ay = np.stack([Y[:, n + 3], Y[:, n + 3] - b * np.sin(heading[:, 0]) - ell * np.sin(heading[:, 1])], axis=1)
    expected = []
    for i in range(400):
        boxes = []
        for k, (f, r, w) in enumerate(task.footprints):
            box = shapely.box(-r, -w / 2, f, w / 2)
            box = shapely.affinity.rotate(box, heading[i, k], origin=(0, 0), use_radians=True)
            boxes.append(shapely.affinity.translate(box, ax[i, k], ay[i, k]))
        expected.append(any(walls.intersects(bx) for bx in boxes))
    assert hit.tolist() == expected
    assert 20 < sum(expected) < 380  # the draw tests both answers


def test_render_draws_the_scene(env):
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (480, 640, 3) and frame.dtype == np.uint8
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 20  # obstacles, bodies, goal, axes: not a blank canvas


def test_gymnasium_s_vector_envs_take_it():
    sync = gymnasium.make_vec("ntrailer/BackIntoBay-v0", num_envs=2, vectorization_mode="sync", preset=CAR)
    own = gymnasium.make_vec("ntrailer/BackIntoBay-v0", num_envs=2, vectorization_mode="vector_entry_point",
                             preset=CAR)
    for envs in (sync, own):
        obs, _ = envs.reset(seed=0)
        assert obs.shape == (2, 10)
        obs, rewards, terminated, truncated, _ = envs.step(np.tile([-300.0, 0.1], (2, 1)))
        assert envs.observation_space.contains(obs) and rewards.shape == (2,)
        envs.close()


def test_the_batch_resets_an_ended_copy_on_the_next_step():
    envs = BackIntoBayVectorEnv(2, preset=CAR, max_episode_steps=3)
    envs.reset(seed=0)
    envs.states[0] = straight_at_goal(envs.task)
    _, _, terminated, truncated, info = envs.step(np.zeros((2, 2)))
    assert terminated.tolist() == [True, False] and OUTCOMES[info["outcome"][0]] == "success"
    obs, rewards, terminated, _, info = envs.step(np.zeros((2, 2)))  # copy 0 starts again, reward 0
    assert rewards[0] == 0.0 and not terminated[0] and info["time"][0] == 0.0
    _, _, _, truncated, _ = envs.step(np.zeros((2, 2)))
    assert truncated.tolist() == [False, True]  # copy 1's third step: the episode limit


def test_bad_settings_are_refused_naming_the_field():
    with pytest.raises(NTrailerError, match="preset"):
        BackIntoBayEnv(preset="bicycle")
    with pytest.raises(NTrailerError, match="`n`"):
        BackIntoBayEnv(preset="truck-dolly-semitrailer", n=3)  # a dolly and a semitrailer: unlike trailers
    with pytest.raises(NTrailerError, match="dt"):
        BackIntoBayEnv(preset=CAR, dt=0.0)
    with pytest.raises(NTrailerError, match="action"):
        e = BackIntoBayEnv(preset=CAR)
        e.reset(seed=0)
        e.step(np.array([np.nan, 0.0]))
    assert BackIntoBayEnv(preset="tugger-train", n=2).task.n == 2
    assert BackIntoBayEnv(preset=CAR, n=2).task.vehicle.drawbar == presets.preset(CAR).drawbar * 2
    assert presets.preset("tugger-train").n == 4


def test_the_module_qualified_id_needs_no_import():
    e = gymnasium.make("ntrailer.gym:ntrailer/BackIntoBay-v0", preset=CAR)
    assert e.unwrapped.task.vehicle.n == 1
    e.close()
