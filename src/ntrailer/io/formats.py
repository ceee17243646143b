"""The file formats: trajectories (NetCDF, Zarr, exports), figures, animations and vehicles written through
:mod:`ntrailer.io.atomic`, and trajectories read back (bounded in size).

Where a new output format goes: a ``save_*``/``load_*`` pair here, written through
:func:`~ntrailer.io.atomic.atomic_outputs` (or :func:`~ntrailer.io.atomic.atomic_dir` for a folder store).
"""

from __future__ import annotations

import csv
import json
import os
import shutil
from pathlib import Path

from ..errors import NTrailerError, field_error
from ..export import FORMATS, table
from ..parsing import physical_memory
from ..schema import REQUIRED, vehicle_of
from .parquet import write_parquet
from .atomic import temp_name, atomic_path, deferred_interrupts

__all__ = ["export_trajectory", "save_trajectory", "load_trajectory", "vehicle_of", "write_netcdf", "write_figure",
           "write_video", "write_zarr", "discard_folder", "save_vehicle", "TRAJECTORY_VARIABLES",
           "TRAJECTORY_MEMORY_FRACTION", "read_netcdf", "write_json"]

# -- trajectories -----------------------------------------------------------------------------------
def save_trajectory(ds, path: str | os.PathLike[str], *, overwrite: bool = False) -> Path:
    """Write a Trajectory to NetCDF, through a temporary file renamed on success.

    Parameters
    ----------
    ds : xarray.Dataset
        The Trajectory.
    path : str or os.PathLike
        The ``.nc`` file.
    overwrite : bool
        Replace an existing file.

    Returns
    -------
    pathlib.Path

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> from ntrailer import State, convoy, simulate
    >>> run = simulate(convoy(1), State(1.0, 0.2, [0.1]), 1.0, dt=0.5)
    >>> save_trajectory(run, folder / "run.nc").name
    'run.nc'
    """
    with atomic_path(path, overwrite=overwrite) as tmp:
        write_netcdf(ds, tmp)
    return Path(path)


def export_trajectory(ds, path: str | os.PathLike[str], *, fmt: str | None = None, overwrite: bool = False) -> Path:
    """Write a Trajectory as a table (:func:`ntrailer.export.table`): CSV with a header row of ``column [unit]``,
    JSON ``{"columns", "units", "rows"}``, or Parquet (columns named ``column [unit]``, each field's unit also in its
    metadata, the file's unit system in the schema's); through a temporary file renamed on success.

    Parameters
    ----------
    ds : xarray.Dataset
    path : str or os.PathLike
        ``.csv``, ``.json`` or ``.parquet``.
    fmt : {"csv", "json", "parquet"}, optional
        Default: from the suffix.
    overwrite : bool

    Returns
    -------
    pathlib.Path

    Raises
    ------
    NTrailerError
        An unknown format, or Parquet without pyarrow (``pip install "ntrailer[parquet]"``).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from ntrailer import State, convoy, simulate
    >>> run = simulate(convoy(1), State(1.0, 0.2, [0.1]), 1.0, dt=0.5)
    >>> out = export_trajectory(run, pathlib.Path(tempfile.mkdtemp()) / "run.csv")
    >>> out.read_text().splitlines()[0].split(",")[:3]
    ['time [time]', 'u [length / time]', 'omega [rad / time]']
    """
    path = Path(path)
    kind = fmt or path.suffix.lstrip(".").lower()
    if kind not in FORMATS:
        raise NTrailerError(f"`to` = {kind!r}: one of {', '.join(FORMATS)}", field="to", value=kind,
                            allowed=", ".join(FORMATS))
    columns, units, rows = table(ds)
    named = [f"{c} [{units[c]}]" if units[c] else c for c in columns]
    if kind == "parquet":
        with atomic_path(path, overwrite=overwrite) as tmp:
            write_parquet(tmp, named, [units[c] for c in columns], rows, str(ds.attrs.get("unit_system", "unit-free")))
        return path
    with atomic_path(path, overwrite=overwrite) as tmp:
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            if kind == "csv":
                w = csv.writer(fh)
                w.writerow(named)
                w.writerows(rows.tolist())
            else:
                json.dump({"columns": columns, "units": units, "rows": rows.tolist(),
                           "unit_system": str(ds.attrs.get("unit_system", "unit-free"))}, fh)
    return path


def write_netcdf(ds, tmp: Path) -> None:
    """``ds.to_netcdf(tmp)`` with Ctrl-C and SIGTERM held until the library has closed the file.

    Parameters
    ----------
    ds : xarray.Dataset
    tmp : pathlib.Path
        A temporary path (from :func:`~ntrailer.io.atomic.atomic_outputs`).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> from ntrailer import State, convoy, simulate
    >>> run = simulate(convoy(1), State(1.0, 0.2, [0.1]), 1.0, dt=0.5)
    >>> with atomic_path(folder / "run.nc") as tmp:
    ...     write_netcdf(run, tmp)
    >>> (folder / "run.nc").exists()
    True
    """
    with deferred_interrupts():
        ds.to_netcdf(tmp, engine="netcdf4")


def write_figure(fig, tmp: str | os.PathLike[str], suffix: str, *, close: bool = True) -> None:
    """Write a matplotlib figure to the (temporary) path ``tmp`` in the format of ``suffix``.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    tmp : str or os.PathLike
        A temporary path.
    suffix : str
        ``.png``, ``.pdf`` or ``.svg``: the format.
    close : bool
        Close the figure afterwards.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> import matplotlib.pyplot as plt
    >>> with atomic_path(folder / "f.png") as tmp:
    ...     write_figure(plt.figure(), tmp, ".png")
    >>> (folder / "f.png").read_bytes()[:4]
    b'\\x89PNG'
    """
    fmt = suffix.lstrip(".").lower() or "png"
    fig.savefig(tmp, format=fmt, dpi=120, bbox_inches="tight")
    if close:
        import matplotlib.pyplot as plt

        plt.close(fig)


def write_video(frames, tmp: str | os.PathLike[str], *, fps: int, size: tuple[int, int], kind: str) -> int:
    """Write RGB frames to the (temporary) path ``tmp``: an MP4 (H.264, through the ffmpeg binary that the
    imageio-ffmpeg wheel carries, or ``IMAGEIO_FFMPEG_EXE``) streamed frame by frame, or a looping GIF (Pillow; one
    palette, taken from the first frame, for all, so that colours do not flicker).

    Parameters
    ----------
    frames : iterable of numpy.ndarray
        ``(height, width, 3)`` uint8 images.
    tmp : str or os.PathLike
        A temporary path.
    fps : int
    size : (int, int)
        Width and height in pixels (every frame's).
    kind : {"mp4", "gif"}

    Returns
    -------
    int
        The frames written.

    Raises
    ------
    NTrailerError
        MP4 without an ffmpeg (imageio-ffmpeg missing and none on the system), or a frame of another size.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import numpy as np
    >>> target = pathlib.Path(tempfile.mkdtemp()) / "a.gif"
    >>> with atomic_path(target) as tmp:
    ...     write_video([np.zeros((8, 8, 3), np.uint8)] * 2, tmp, fps=2, size=(8, 8), kind="gif")
    2
    >>> target.read_bytes()[:3]
    b'GIF'
    """
    import numpy as np

    width, height = size

    def checked(frame):
        if frame.shape != (height, width, 3) or frame.dtype != np.uint8:
            raise NTrailerError(f"a frame of shape {frame.shape} ({frame.dtype}); expected ({height}, {width}, 3) uint8")
        return frame

    count = 0
    if kind == "mp4":
        try:
            import imageio_ffmpeg

            imageio_ffmpeg.get_ffmpeg_exe()  # the wheel's binary, IMAGEIO_FFMPEG_EXE, or the system's
        except (ImportError, RuntimeError):
            raise NTrailerError("writing .mp4 needs ffmpeg: pip install imageio-ffmpeg (a dependency of ntrailer), "
                                "or write a .gif") from None
        writer = imageio_ffmpeg.write_frames(str(tmp), (width, height), fps=fps, codec="libx264", quality=7,
                                             pix_fmt_in="rgb24", pix_fmt_out="yuv420p", macro_block_size=2,
                                             ffmpeg_log_level="error", output_params=["-f", "mp4"])
        writer.send(None)  # starts ffmpeg
        try:
            for frame in frames:
                writer.send(np.ascontiguousarray(checked(frame)))
                count += 1
        finally:
            writer.close()
        return count
    from PIL import Image

    images, palette = [], None
    for frame in frames:
        im = Image.fromarray(checked(frame), "RGB")
        if palette is None:
            palette = im.quantize(colors=255, method=Image.Quantize.MEDIANCUT)
        images.append(im.quantize(palette=palette, dither=Image.Dither.NONE))
        count += 1
    if images:
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:], duration=1000 / fps, loop=0)
    return count


def write_zarr(ds, store: str | os.PathLike[str], **options) -> None:
    """``ds.to_zarr(store, consolidated=False, **options)``: a sweep store's creation or one region of it.

    Parameters
    ----------
    ds : xarray.Dataset
    store : str or os.PathLike
        The Zarr store.
    **options
        Passed to :meth:`xarray.Dataset.to_zarr` (``mode``, ``region``, ...).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import xarray as xr
    >>> store = pathlib.Path(tempfile.mkdtemp()) / "r.zarr"
    >>> write_zarr(xr.Dataset({"x": ("i", [1.0, 2.0])}), store, mode="w")
    >>> xr.open_zarr(store, consolidated=False).x.values.tolist()
    [1.0, 2.0]
    """
    ds.to_zarr(store, consolidated=False, **options)


def discard_folder(path: str | os.PathLike[str]) -> None:
    """Remove a folder of ours: renamed aside first to a temporary name (which a later run clears if
    this one is killed), then deleted.

    Parameters
    ----------
    path : str or os.PathLike

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> (folder / "old").mkdir()
    >>> discard_folder(folder / "old"); (folder / "old").exists()
    False
    """
    p = Path(path)
    aside = temp_name(p)
    os.rename(p, aside)
    shutil.rmtree(aside, ignore_errors=True)


def save_vehicle(vehicle, path: str | os.PathLike[str], *, overwrite: bool = True) -> Path:
    """Write a ``[vehicle]`` table (TOML), through a temporary file renamed on success.

    Parameters
    ----------
    vehicle : Vehicle
    path : str or os.PathLike
        The TOML file.
    overwrite : bool
        Replace an existing file (default: yes).

    Returns
    -------
    pathlib.Path

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> from ntrailer import convoy
    >>> print(save_vehicle(convoy(1), folder / "v.toml").read_text().splitlines()[0])
    [vehicle]
    """
    import tomli_w

    with atomic_path(path, overwrite=overwrite, field="path") as tmp:
        with open(tmp, "wb") as fh:
            tomli_w.dump({"vehicle": vehicle.to_dict()}, fh)
    return Path(path)


#: What a file must hold to be read back as a Trajectory.
TRAJECTORY_VARIABLES = REQUIRED
#: A trajectory read back may take at most this fraction of the machine's memory.
TRAJECTORY_MEMORY_FRACTION = 0.25


def load_trajectory(path: str | os.PathLike[str], *, field: str = "run"):
    """Read a Trajectory written by :func:`save_trajectory`, checking that it is one.

    A missing file, a file that is not NetCDF (or is truncated), missing variables or vehicle
    attributes, or non-finite samples are :class:`~ntrailer.errors.NTrailerError` naming the file.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    field : str
        The name errors call it by.

    Returns
    -------
    xarray.Dataset
        The Trajectory as it was saved: :func:`ntrailer.simulate`'s variables and attributes
        (:mod:`ntrailer.schema`; a plan's too), with the ``ntrailer`` accessor.

    Raises
    ------
    NTrailerError
        As above.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> from ntrailer import State, convoy, simulate
    >>> run = simulate(convoy(1), State(1.0, 0.2, [0.1]), 1.0, dt=0.5)
    >>> back = load_trajectory(save_trajectory(run, folder / "run.nc"))
    >>> back.sizes["time"], float(back.energy[0]) == float(run.energy[0])
    (3, True)
    """
    import numpy as np

    p = Path(path)
    ds = read_netcdf(p, field=field)
    missing = [v for v in TRAJECTORY_VARIABLES if v not in ds.variables]
    if missing:
        raise NTrailerError(f"`{field}` file {str(p)!r} is not an ntrailer trajectory: variables {missing} are "
                            "missing", field=field, value=str(p))
    try:
        vehicle_of(ds)
    except (KeyError, TypeError, ValueError) as exc:
        raise NTrailerError(f"`{field}` file {str(p)!r} does not record a valid vehicle in its attributes ({exc})",
                            field=field, value=str(p)) from None
    if ds.sizes.get("time", 0) < 1:
        raise NTrailerError(f"`{field}` file {str(p)!r} holds no samples", field=field, value=str(p))
    for v in ("axle_x", "axle_y", "heading", "time"):
        if not np.all(np.isfinite(ds[v].values)):
            raise NTrailerError(f"`{field}` file {str(p)!r} has non-finite values in `{v}`", field=field, value=str(p))
    return ds


def read_netcdf(path: str | os.PathLike[str], *, field: str = "log"):
    """Read any NetCDF dataset (a logged run, a table), bounded by the machine's memory as
    :func:`load_trajectory` is, without requiring a Trajectory's variables.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    field : str
        The name errors call it by.

    Returns
    -------
    xarray.Dataset
        Loaded into memory (the file is closed).

    Raises
    ------
    NTrailerError
        A missing file, a folder or device, a file over the bound, or one that is not readable NetCDF.

    Examples
    --------
    >>> import pathlib, tempfile, xarray as xr
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> xr.Dataset({"x": ("time", [0.0, 1.0])}).to_netcdf(folder / "log.nc")
    >>> read_netcdf(folder / "log.nc").sizes["time"]
    2
    """
    import xarray as xr

    p = Path(path)
    if not p.exists():
        raise NTrailerError(f"`{field}` file {str(p)!r} does not exist", field=field, value=str(p))
    if p.is_dir():
        raise field_error(field, str(p), "a NetCDF file, not a folder")
    if not p.is_file():
        raise field_error(field, str(p), "a NetCDF file, not a device or a pipe")
    limit = int(TRAJECTORY_MEMORY_FRACTION * physical_memory())
    if p.stat().st_size > limit:
        raise NTrailerError(f"`{field}` file {str(p)!r} is {p.stat().st_size / 2**20:.3g} MB; the limit is "
                            f"{limit / 2**20:.3g} MB ({TRAJECTORY_MEMORY_FRACTION:.0%} of this machine's memory)",
                            field=field, value=str(p), allowed=f"at most {limit / 2**20:.3g} MB")
    try:
        with xr.open_dataset(p, engine="netcdf4") as ds:
            return ds.load()
    except Exception as exc:  # netCDF4 raises OSError, ValueError or RuntimeError on bad files
        raise NTrailerError(f"`{field}` file {str(p)!r} is not a readable NetCDF file "
                            f"({type(exc).__name__}: {str(exc)[:120]})", field=field, value=str(p)) from None


def write_json(data, tmp: str | os.PathLike[str]) -> None:
    """Write ``data`` as JSON to ``tmp`` (a temporary path of :func:`~ntrailer.io.atomic_outputs`).

    Parameters
    ----------
    data : JSON-ready value
    tmp : str or os.PathLike
        The temporary file that is renamed on success.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> tmp = pathlib.Path(tempfile.mkdtemp()) / "fit.json"
    >>> write_json({"M": 1.0}, tmp)
    >>> tmp.read_text().replace(chr(10), "")
    '{ "M": 1.0}'
    """
    with open(tmp, "w", encoding="utf-8") as fh:
        json.dump(data, fh, indent=1)
