"""
A Gymnasium environment on the exact model
==========================================

``ntrailer/BackIntoBay-v0`` is the truck backer-upper of reinforcement learning on the inertial model of spec §11
and §13: the agent sets a steered tractor's traction (N) and steering rate (rad/s) every 0.1 s, and the convoy moves
under its own inertia in between. Two policies are tried here over seeded episodes: random actions, and the path
follower of :mod:`ntrailer.plan.following` (LQR gains along an optimal plan) used as a policy. No learning library
is needed for either; a learner plugs in as with any Gymnasium environment (below).
"""

# %%
# Make the environment
# --------------------
# Importing :mod:`ntrailer.gym` registers it. The observation is B0's pose, the shape, B0's speed, yaw rate and
# steering angle, and the goal seen from the last axle; the action is ``(F, steering rate)`` within the preset's
# limits. ``info`` names how a step ended and the reward's terms.
import gymnasium
import matplotlib.pyplot as plt
import numpy as np

import ntrailer.gym
from ntrailer import presets
from ntrailer.plan.following import PathFollower
from ntrailer.plan.optimal import optimal_plan, scene

env = gymnasium.make("ntrailer/BackIntoBay-v0", preset="car-caravan", render_mode="rgb_array")
obs, info = env.reset(seed=0)
print("observation:", np.round(obs, 2))
print("action bounds:", env.action_space.low, env.action_space.high)
obs, reward, terminated, truncated, info = env.step(np.array([-300.0, 0.0]))
print("one step:", info["outcome"], {k: round(v, 4) for k, v in info["reward_terms"].items()})

# %%
# Two policies, ten seeded episodes each
# --------------------------------------
# Success is the truck backer-upper's criterion (``gym-truck-backerupper``): the last axle within 15 cm and
# 0.1 rad of the goal. The path follower is built on an optimal plan of the scene from its nominal start; the
# episodes start up to 0.5 m and 0.03 rad away from it.
car = presets.preset("car-caravan")
plan = optimal_plan(car, scene("reverse-into-bay", car))


def episode(policy, seed, spread):
    e = ntrailer.gym.BackIntoBayEnv(preset="car-caravan", start_spread=spread)
    obs, info = e.reset(seed=seed)
    rng = np.random.default_rng(seed)
    law = PathFollower(plan) if policy == "path follower" else None
    for _ in range(300):  # 30 s (the plan takes 13 s)
        a = law(e.time, e.state) if law else rng.uniform(e.action_space.low, e.action_space.high)
        obs, reward, terminated, truncated, info = e.step(a)
        if terminated:
            break
    ax, ay, h = e.task.poses(e.state[None])
    gx, gy, gh = e.task.goal
    return info["outcome"], float(np.hypot(ax[0, -1] - gx, ay[0, -1] - gy)), abs(float(h[0, -1] - gh))


results = {p: [episode(p, seed, (0.5, 0.2, 0.03)) for seed in range(10)] for p in ("random", "path follower")}
for p, rows in results.items():
    outcomes = [r[0] for r in rows]
    print(f"{p:14s}: success {outcomes.count('success')}/10, outcomes {sorted(set(outcomes))}, "
          f"median final distance {np.median([r[1] for r in rows]):.2f} m")

# %%
# Where the episodes ended
# ------------------------
# Random traction and steering average out: the convoy dithers about its start, far from the goal. The path
# follower brings every convoy to rest in the bay, a little short of the goal along the path. It regulates the errors across the path, not along it (the
# plan's own speed schedule stops it), which is where a learned or a model-predictive policy has room to do
# better.
fig, ax = plt.subplots(figsize=(7, 3.4), layout="constrained")
for k, (p, rows) in enumerate(results.items()):
    d = np.array([r[1] for r in rows])
    ax.scatter(d, np.full(len(d), k) + np.linspace(-0.15, 0.15, len(d)), s=18, label=p)
ax.axvline(0.15, color="C2", lw=1.0, ls="--", label="success: 15 cm")
ax.set_xscale("log")
ax.set_yticks([0, 1], list(results))
ax.set_xlabel("last axle's final distance to the goal (m)")
ax.set_ylim(-0.6, 1.9)
ax.legend(fontsize=8, loc="upper right")

# %%
# What the environment draws
# --------------------------
# ``render_mode="rgb_array"`` gives frames for videos and notebooks (here the last path-follower episode's start).
plt.figure(figsize=(6.4, 4.8))
plt.imshow(env.render())
plt.axis("off")

# %%
# Many at once, and a learner
# ---------------------------
# ``gymnasium.make_vec("ntrailer/BackIntoBay-v0", num_envs=4096, vectorization_mode="vector_entry_point")`` steps
# a whole batch of convoys in one call (JAX + diffrax; ``benchmarks/bench_gym.py`` measures it). A learner such as
# stable-baselines3 takes the single environment as it is, or with ``gymnasium.wrappers.RescaleAction(env, -1, 1)``
# where it wants actions in [-1, 1]: ``PPO("MlpPolicy", env).learn(1_000_000)``.
plt.show()

# %%
# Run on its own, the script shows its figures (or saves them, where there is no display).
from ntrailer.plot import show  # noqa: E402

show()
