"""Search a path among obstacles before optimising it (spec §15): hybrid A* over the kinematic model's primitives.

What each module owns: ``world`` (the obstacles, swept-footprint checks, the grid heuristic), ``primitives`` (B0's
arcs and the trailers' response along them), ``approach`` (the last axle backed or pulled down its goal's line by
feedback: how a path with trailers lands on its goal) and ``hybrid_astar`` (the search, its heuristic and analytic
expansions). :mod:`ntrailer.plan.pipeline` hands its path to the optimal planner as a warm start.

Examples
--------
>>> from ntrailer import State, Vehicle
>>> from ntrailer.plan.scenes import Scene
>>> from ntrailer.plan.search import search
>>> car = Vehicle(mass=[1500.0], inertia=[2500.0], wheelbase=2.7)
>>> round(search(car, Scene(start=State(s=0.0, steer=0.0), goal=(-8.0, 0.0, 0.0))).length, 9)   # straight back
8.0
"""

from .hybrid_astar import SearchPath, goal_pose_of_b0, search
from .primitives import Expander, Primitives, body_poses, turning_radius
from .world import World

__all__ = ["search", "SearchPath", "goal_pose_of_b0", "World", "Primitives", "Expander", "body_poses", "turning_radius"]
