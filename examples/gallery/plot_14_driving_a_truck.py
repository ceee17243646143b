"""
Driving a real truck from Python
================================

A preset is a real vehicle in SI units (:mod:`ntrailer.presets`): here a 40 t tractor-semitrailer with its steered
front axle (spec §13). :class:`ntrailer.drive.Drive` drives it chunk by chunk, as the explorer's arrow keys do:
traction in newtons and a steering rate in rad/s, held to the tractor's rate limit and stopped at its lock. Its
figures say metres, seconds and joules, because the vehicle is in SI.
"""

# %%
# Pull away, turn left, straighten, turn right
# --------------------------------------------
# Each :meth:`~ntrailer.drive.Drive.step` integrates one chunk on the exact inertial model and returns it; the
# chunks join into one Trajectory.
import xarray as xr

from ntrailer.drive import Drive
from ntrailer.plot import show
from ntrailer.presets import preset

truck = preset("tractor-semitrailer")
drive = Drive(truck, axle_drag=[300.0, 500.0], chunk=1.0, frames=20)
program = [(20000.0, 0.0)] * 5 + [(2500.0, 0.15)] * 3 + [(2500.0, 0.0)] * 6 + [(2500.0, -0.15)] * 6 + \
          [(2500.0, 0.15)] * 3 + [(2500.0, 0.0)] * 6  # (traction in N, steering rate in rad/s), one second each
chunks = [drive.step(force=F, steer_rate=r) for F, r in program]
done = 0.0  # each chunk counts its work from its own start: add the work done before it
for c in chunks:
    c["work"] = c.work + done
    done = float(c.work[-1])
run = xr.concat([c.isel(time=slice(0, -1)) for c in chunks[:-1]] + [chunks[-1]], dim="time",
                data_vars="minimal", combine_attrs="override")
print(f"after {drive.time:g} s: {float(run.u[-1]):.2f} m/s, steering {float(run.steer[-1]):+.3f} rad, "
      f"the trailer at {float(run.alpha[-1, 0]):+.3f} rad")

# %%
# The run's own figure
# --------------------
# ``run.ntrailer.plot()`` draws the path with snapshots of the convoy (one colour per body, spaced along the
# path), beside its speed, steering, articulation and energy balance.
fig = run.ntrailer.plot()

show()
