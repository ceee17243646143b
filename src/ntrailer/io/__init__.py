"""Every file ntrailer writes, and the trajectories it reads back: one place for all of them.

Two modules: :mod:`ntrailer.io.atomic`, the all-or-nothing machinery every output goes through (temporary names,
overwrite checks, deferred interrupts, stale temporaries), and :mod:`ntrailer.io.formats`, the formats written
through it (NetCDF, Zarr, CSV and JSON exports, figures, animations, vehicle TOML) and the bounded reading of a
trajectory. Everything is importable from here.
"""

from .atomic import (TMP_TAG, Terminated, atomic_dir, atomic_outputs, atomic_path, check_output, deferred_interrupts,
                     remove_stale)
from .formats import (TRAJECTORY_MEMORY_FRACTION, TRAJECTORY_VARIABLES, discard_folder, export_trajectory,
                      load_trajectory, read_netcdf, save_trajectory, save_vehicle, vehicle_of, write_video,
                      write_figure, write_json, write_netcdf, write_zarr)

__all__ = ["TMP_TAG", "Terminated", "check_output", "atomic_outputs", "atomic_path", "atomic_dir", "export_trajectory",
           "remove_stale", "deferred_interrupts", "save_trajectory", "load_trajectory", "vehicle_of",
           "write_netcdf", "write_figure", "write_video", "write_zarr", "discard_folder", "save_vehicle",
           "TRAJECTORY_VARIABLES", "TRAJECTORY_MEMORY_FRACTION", "read_netcdf", "write_json"]
