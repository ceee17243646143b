"""
Planning in a CommonRoad scenario
=================================

CommonRoad keeps motion-planning benchmarks as scenario files: lanelets, obstacles, and planning problems (a start
and a goal region). :func:`ntrailer.plan.commonroad.read_scenario` turns one into a planning scene for any convoy,
the optimal planner (spec §14) plans in it, and :func:`ntrailer.plan.commonroad.write_plan` writes the plan back as
one CommonRoad trajectory per body.
"""

# %%
# A scenario, written by commonroad-io
# ------------------------------------
# Two lanes 56 m long, a car parked in the left one, and a planning problem: start in the right lane, end in the
# left one past the parked car. (A real benchmark file is read the same way.)
import pathlib
import tempfile

import matplotlib.pyplot as plt
import numpy as np
import shapely
from commonroad.common.file_writer import CommonRoadFileWriter, OverwriteExistingFile
from commonroad.common.util import AngleInterval, FileFormat, Interval
from commonroad.geometry.obstacle_shapes.rect_obstacle_shape import RectObstacleShape
from commonroad.geometry.occupancy.rect_occupancy import RectOccupancy
from commonroad.planning.goal import GoalRegion
from commonroad.planning.planning_problem import PlanningProblem, PlanningProblemSet
from commonroad.scenario.lanelet import Lanelet
from commonroad.scenario.obstacle import ObstacleType, StaticObstacle
from commonroad.scenario.scenario import Scenario, Tag
from commonroad.scenario.state import CustomState, InitialState

from ntrailer import presets
from ntrailer.plan.commonroad import read_scenario, write_plan
from ntrailer.plan.optimal import footprint_polygons, optimal_plan

folder = pathlib.Path(tempfile.mkdtemp())
road = Scenario(dt=0.1)
xs = np.array([-12.0, 56.0])
for lane_id, (right_y, left_y) in ((1, (-4.0, 0.0)), (2, (0.0, 4.0))):
    right, left = np.column_stack([xs, [right_y] * 2]), np.column_stack([xs, [left_y] * 2])
    road.add_objects(Lanelet(left, (left + right) / 2, right, lane_id))
still = dict(velocity=0.0, yaw_rate=0.0, slip_angle=0.0, acceleration=0.0)
road.add_objects(StaticObstacle(3, ObstacleType.PARKED_VEHICLE, RectObstacleShape(width=1.8, length=4.4),
                                InitialState(time_step=0, position=np.array([15.0, 2.2]), orientation=0.0, **still)))
problem = PlanningProblem(4, InitialState(time_step=0, position=np.array([0.0, -1.8]), orientation=0.0, **still),
                          GoalRegion([CustomState(time_step=Interval(0, 600), orientation=AngleInterval(-0.1, 0.1),
                                                  position=RectOccupancy(shapely.Point(44.0, 1.8), 2.0, 1.0, 0.0))]))
scenario_file = folder / "two-lanes.xml"
CommonRoadFileWriter(road, PlanningProblemSet([problem]), author="ntrailer gallery", affiliation="-", source="-",
                     tags={Tag.URBAN}, file_format=FileFormat.XML).write_to_file(str(scenario_file),
                                                                                 OverwriteExistingFile.ALWAYS)

# %%
# The scene a car with a caravan plans in
# ---------------------------------------
# The parked car is an obstacle; the road's outer edges become walls (none between the two lanes); the planning
# problem gives B0's start and the caravan's goal.
car = presets.preset("car-caravan")
scene = read_scenario(scenario_file, car)
print(f"{scene.name}: {len(scene.obstacles)} obstacles (1 parked car, {len(scene.obstacles) - 1} walls); "
      f"start {scene.start.x:g}, {scene.start.y:g}; goal {scene.goal}")
plan = optimal_plan(car, scene)
print(f"planned in {float(plan.time[-1]):.1f} s of driving")

# %%
# The plan, its footprints every second
# -------------------------------------
fig, ax = plt.subplots(figsize=(10, 2.6), layout="constrained")
for k, obstacle in enumerate(scene.obstacles):
    ax.fill(*np.asarray(obstacle).T, color="0.35" if k == 0 else "0.7", zorder=1)
every = np.searchsorted(plan.time.values, np.arange(0.0, float(plan.time[-1]), 1.0))
for i in every:
    for k, corners in enumerate(footprint_polygons(car.footprints, plan.axle_x.values[i], plan.axle_y.values[i],
                                                   plan.heading.values[i])):
        ax.plot(*corners.T, color=f"C{k}", lw=0.8, alpha=0.8)
for k, name in enumerate(("car", "caravan")):
    ax.plot(plan.axle_x[:, k], plan.axle_y[:, k], color=f"C{k}", lw=1.4, label=f"{name}'s axle")
ax.set_aspect("equal")
ax.set_xlabel("x (m)")
ax.set_ylabel("y (m)")
ax.legend(fontsize=8, loc="lower right")

# %%
# Back to CommonRoad
# ------------------
# The plan goes into a copy of the scenario as one dynamic obstacle per body, sampled at the scenario's 0.1 s; any
# CommonRoad tool (its visualiser, a solution checker) reads it.
from commonroad.common.file_reader import CommonRoadFileReader  # noqa: E402

out = write_plan(plan, folder / "two-lanes-planned.xml", scenario=scenario_file)
read_back, _ = CommonRoadFileReader(str(out)).open()
for body in read_back.dynamic_obstacles:
    states = body.prediction.trajectory.state_list
    print(f"obstacle {body.obstacle_id}: {len(states) + 1} states, ends at {np.round(states[-1].position, 2)}")
plt.show()

# %%
# Run on its own, the script shows its figures (or saves them, where there is no display).
from ntrailer.plot import show  # noqa: E402

show()
