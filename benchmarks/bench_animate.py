"""Animation speed: frames per second rendered and written at 1280 x 720, against matplotlib's own way.

Ours (``ntrailer.plot.animate``) blits: the axes, walls and the panel's curves are drawn once, and each frame draws
only what moves; a following camera re-centres now and then. The peer, in the same process on the same frames,
is what a user writes with matplotlib alone (and what ntrailer did before): a ``FuncAnimation`` saved through
``PillowWriter`` (GIF) or ``FFMpegWriter`` (MP4, the same ffmpeg binary), every frame fully drawn. Three numbers
per case: frames per second rendered (drawing only, into memory), and written to GIF and to MP4. Target: at least
20 frames a second rendered. ``--frames`` (default 100), ``--json``.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from ntrailer import State, convoy, simulate
from ntrailer.plot.animate import _Frames, animate


def ours_render(traj, frames: int, **kw) -> float:
    movie = _Frames(traj, frames=frames, trail=0.25, size=(1280, 720), **kw)
    t0 = time.perf_counter()
    for j in range(len(movie)):
        movie.render(j)
    fps = len(movie) / (time.perf_counter() - t0)
    movie.close()
    return fps


def ours_write(traj, frames: int, path: Path, **kw) -> float:
    t0 = time.perf_counter()
    animate(traj, path, frames=frames, overwrite=True, **kw)
    return frames / (time.perf_counter() - t0)


def peer_render(traj, frames: int, **kw) -> float:
    movie = _Frames(traj, frames=frames, trail=0.25, size=(1280, 720), **kw)
    anim = movie.animation()  # every artist drawn in full, as FuncAnimation without blitting does
    t0 = time.perf_counter()
    for j in range(len(movie)):
        anim._func(j)
        movie.fig.canvas.draw()
    fps = len(movie) / (time.perf_counter() - t0)
    movie.close()
    return fps


def peer_write(traj, frames: int, path: Path, **kw) -> float:
    import imageio_ffmpeg
    import matplotlib as mpl
    from matplotlib import animation

    mpl.rcParams["animation.ffmpeg_path"] = imageio_ffmpeg.get_ffmpeg_exe()
    movie = _Frames(traj, frames=frames, trail=0.25, size=(1280, 720), **kw)
    anim = movie.animation()
    writer = animation.PillowWriter(fps=25) if path.suffix == ".gif" else animation.FFMpegWriter(fps=25)
    t0 = time.perf_counter()
    anim.save(path, writer=writer)
    fps = len(movie) / (time.perf_counter() - t0)
    movie.close()
    return fps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=100)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    traj = simulate(convoy(3), State(1.0, 0.2, [0.1, 0.0, 0.0]), 20.0, dt=0.05)
    rows = []
    with tempfile.TemporaryDirectory() as d:
        for case, kw in (("following camera", {"follow": True, "panel": False}),
                         ("fixed camera", {"follow": False, "panel": False}),
                         ("following, with the panel", {"follow": True, "panel": True})):
            row = {"case": case, "ours_render_fps": ours_render(traj, args.frames, **kw),
                   "peer_render_fps": peer_render(traj, args.frames, **kw)}
            for suffix in (".gif", ".mp4"):
                row[f"ours_{suffix[1:]}_fps"] = ours_write(traj, args.frames, Path(d) / f"o{suffix}", **kw)
                row[f"peer_{suffix[1:]}_fps"] = peer_write(traj, args.frames, Path(d) / f"p{suffix}", **kw)
            rows.append(row)
    if args.json:
        print(json.dumps({"frames": args.frames, "size": [1280, 720], "rows": rows}))
        return
    print(f"{args.frames} frames of 1280 x 720 (n = 3); frames per second, ours / matplotlib's FuncAnimation")
    for r in rows:
        print(f"  {r['case']:<27} rendered {r['ours_render_fps']:6.1f} / {r['peer_render_fps']:5.1f}"
              f" ({r['ours_render_fps'] / r['peer_render_fps']:.1f}x)   GIF {r['ours_gif_fps']:5.1f} / "
              f"{r['peer_gif_fps']:5.1f}   MP4 {r['ours_mp4_fps']:5.1f} / {r['peer_mp4_fps']:5.1f}")


if __name__ == "__main__":
    main()
