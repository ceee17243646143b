"""Gymnasium environment steps per second for the one-trailer truck (tractor-semitrailer, reverse-into-bay).

(1) ``steps_per_s_single``: :class:`ntrailer.gym.BackIntoBayEnv` (heyoka's Taylor integrator, one convoy) against
the same task stepped with ``scipy.integrate.solve_ivp`` (DOP853, the NumPy field, rtol = atol = 1e-10) in its place,
in the same process. (2) ``steps_per_s_batched``: :class:`ntrailer.gym.BackIntoBayVectorEnv` (one jitted diffrax
solve over the batch) at several batch sizes, against Gymnasium's ``SyncVectorEnv`` of single environments. Each
policy is the same: reverse at a tenth of the traction bound, the steering rate a slow sine, so that episodes run
(and reset) as in training. Compiles happen before the timing. ``--json`` prints the figures as JSON.
"""

from __future__ import annotations

import argparse
import json
import time

import gymnasium
import numpy as np
from scipy.integrate import solve_ivp

import ntrailer.gym  # noqa: F401  (registers the environments)
from ntrailer import mechanics
from ntrailer.gym import BackIntoBayEnv, BackIntoBayVectorEnv

PRESET = "tractor-semitrailer"


def policy(env_task, k: int, count: int = 1) -> np.ndarray:
    a = np.array([-0.1 * env_task.max_force, 0.3 * np.sin(0.05 * k)])
    return np.tile(a, (count, 1)) if count > 1 else a


def timed(env, steps: int) -> float:
    """Steps per second of ``env`` under the policy, episodes reset as they end."""
    env.reset(seed=0)
    t0 = time.perf_counter()
    for k in range(steps):
        *_, terminated, truncated, _ = env.step(policy(env.task, k))
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - t0)


def single(steps: int) -> float:
    return timed(BackIntoBayEnv(preset=PRESET), steps)


def single_scipy(steps: int) -> float:
    """The single environment with its stepper replaced by solve_ivp on the NumPy field (the peer)."""
    env = BackIntoBayEnv(preset=PRESET)
    v = env.task.vehicle
    p = mechanics.parameters(v)

    class ScipyStepper:
        def step(self, y, force, rate, dt):
            sol = solve_ivp(lambda t, z: mechanics.vector_field(z, p, force=force, steer_rate=rate, wheelbase=v.wheelbase),
                            (0.0, dt), y, method="DOP853", rtol=1e-10, atol=1e-10)
            return sol.y[:, -1]

    env.stepper = ScipyStepper()
    return timed(env, steps)


def batched(num_envs: int, steps: int) -> tuple[float, int]:
    envs = BackIntoBayVectorEnv(num_envs, preset=PRESET)
    envs.reset(seed=0)
    envs.step(policy(envs.task, 0, num_envs))  # compile
    t0 = time.perf_counter()
    for k in range(steps):
        envs.step(policy(envs.task, k, num_envs))
    return num_envs * steps / (time.perf_counter() - t0), envs.stepper.steps


def sync(num_envs: int, steps: int) -> float:
    envs = gymnasium.make_vec("ntrailer/BackIntoBay-v0", num_envs=num_envs, vectorization_mode="sync", preset=PRESET)
    envs.reset(seed=0)
    task = envs.envs[0].unwrapped.task
    t0 = time.perf_counter()
    for k in range(steps):
        envs.step(policy(task, k, num_envs))
    return num_envs * steps / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--steps", type=int, default=2000, help="single-environment steps timed")
    ap.add_argument("--batches", type=int, nargs="+", default=[256, 4096, 16384])
    args = ap.parse_args()
    BackIntoBayEnv(preset=PRESET)  # heyoka's compile (or its disk cache) outside the timing
    one = single(args.steps)
    peer = single_scipy(max(args.steps // 10, 50))
    out = {"preset": PRESET, "steps_per_s_single": one, "steps_per_s_single_scipy_peer": peer,
           "single_ratio_vs_scipy": one / peer, "batched": {}}
    sync_rate = sync(16, max(args.steps // 16, 20))
    for b in args.batches:
        rate, inner = batched(b, max(20, 200_000 // b))
        out["batched"][str(b)] = {"steps_per_s": rate, "integrator_steps_per_env_step": inner}
    out["steps_per_s_batched"] = max(v["steps_per_s"] for v in out["batched"].values())
    out["steps_per_s_sync_vector_peer"] = sync_rate
    out["batched_ratio_vs_sync"] = out["steps_per_s_batched"] / sync_rate
    if args.json:
        print(json.dumps(out))
        return
    print(f"{PRESET}, reverse-into-bay, dt = 0.1 s")
    print(f"  single (heyoka):          {one:10.0f} steps/s   ({one / peer:.1f}x solve_ivp DOP853 in its place: "
          f"{peer:.0f} steps/s)")
    for b, v in out["batched"].items():
        print(f"  batched, {int(b):6d} envs:    {v['steps_per_s']:10.0f} steps/s   "
              f"({v['integrator_steps_per_env_step']} integrator steps a step)")
    print(f"  gymnasium SyncVectorEnv:  {sync_rate:10.0f} steps/s   (batched is {out['batched_ratio_vs_sync']:.0f}x)")


if __name__ == "__main__":
    main()
