"""Animations: the geometry drawn, the frames written, clear errors."""

import numpy as np
import pytest
from PIL import Image
from typer.testing import CliRunner

from ntrailer import NTrailerError, State, convoy, save, simulate
from ntrailer.cli import app
from ntrailer.plot.animate import animate, body_outlines


@pytest.fixture(scope="module")
def traj():
    return simulate(convoy(3), State(1.0, 0.6, [0.3, -0.2, 0.3]), 10.0, dt=0.05)


def test_outlines_are_to_scale(traj):
    ell = traj.attrs["ell"]
    o = body_outlines(traj, 50)
    assert len(o["boxes"]) == 4 and len(o["wheels"]) == 8 and len(o["rods"]) == 3
    for r in o["rods"]:
        assert np.hypot(*(r[1] - r[0])) == pytest.approx(ell, rel=1e-12)  # [2.1]
    for k, box in enumerate(o["boxes"]):  # each box's axis is its body's heading
        edge = box[1] - box[0]
        assert np.arctan2(edge[1], edge[0]) == pytest.approx(float(traj.heading[50, k]), abs=1e-12)
    x0, y0, h0 = float(traj.axle_x[50, 0]), float(traj.axle_y[50, 0]), float(traj.heading[50, 0])
    assert o["com"] == pytest.approx((x0 + traj.attrs["a"] * np.cos(h0), y0 + traj.attrs["a"] * np.sin(h0)))  # [2.3]


def test_gif_has_the_frames_asked_for(traj, tmp_path):
    seen = []
    out = animate(traj, tmp_path / "run.gif", frames=12, follow=True, progress=lambda j, total: seen.append((j, total)))
    with Image.open(out) as im:
        assert im.n_frames == 12
    assert seen[-1] == (12, 12)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.gif"]


def test_errors(traj, tmp_path):
    with pytest.raises(NTrailerError, match=".gif or .mp4"):
        animate(traj, tmp_path / "run.avi")
    (tmp_path / "x.gif").write_text("keep")
    with pytest.raises(NTrailerError, match="overwrite"):
        animate(traj, tmp_path / "x.gif")
    assert (tmp_path / "x.gif").read_text() == "keep"
    with pytest.raises(NTrailerError, match=r"`size`"):
        animate(traj, tmp_path / "s.gif", size=(10, 10))
    long = simulate(convoy(1), State(1.0, 0.2, [0.1]), 20.0, dt=0.02)
    with pytest.raises(NTrailerError, match=r"held in memory .* write .mp4"):
        animate(long, tmp_path / "big.gif", frames=1000)  # 1000 frames of 1280 x 720: 0.92 G pixels
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.gif"]


def test_mp4_without_a_system_ffmpeg_has_the_frames_and_size_asked_for(traj, tmp_path, monkeypatch):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    monkeypatch.setenv("PATH", str(tmp_path))  # no ffmpeg on the path: the wheel's own binary is used
    out = animate(traj, tmp_path / "run.mp4", frames=10)
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = next(reader)
    frames = sum(1 for _ in reader)
    assert meta["size"] == (1280, 720) and frames == 10


def _full_draw(movie, j):
    """Frame ``j`` drawn the plain way (every artist, no blitting): the reference for the blitted frame."""
    movie._view(int(movie.idx[j]))
    movie._update(j)
    for art in (movie.traces, movie.rods, movie.boxes, movie.wheels, movie.axles, movie.coms, movie.title,
                *movie.cursors):
        art.set_animated(False)
    movie.fig.canvas.draw()
    image = np.asarray(movie.fig.canvas.buffer_rgba())[:, :, :3].copy()
    for art in (movie.traces, movie.rods, movie.boxes, movie.wheels, movie.axles, movie.coms, movie.title,
                *movie.cursors):
        art.set_animated(True)
    return image


@pytest.mark.parametrize("follow,panel", [(True, False), (False, True)])
def test_blitted_frames_are_the_full_drawings_and_the_camera_keeps_every_body_in_view(traj, follow, panel):
    from ntrailer.plot.animate import _Frames

    movie = _Frames(traj, follow=follow, frames=40, trail=0.25, size=(480, 320), panel=panel)
    try:
        shown = {}
        for j in range(len(movie)):
            blitted = movie.render(j)
            (x0, x1), (y0, y1) = movie.ax.get_xlim(), movie.ax.get_ylim()
            i = int(movie.idx[j])
            assert ((x0 < traj.axle_x[i]) & (traj.axle_x[i] < x1)).all() and \
                ((y0 < traj.axle_y[i]) & (traj.axle_y[i] < y1)).all(), j
            if j in (0, 17, 39):  # the same picture as a full drawing (stacking order aside: < 0.5 % of pixels)
                shown[j] = blitted
                assert np.any(blitted != _full_draw(movie, j), axis=2).mean() < 0.005, j
        assert np.any(shown[0] != shown[17], axis=2).mean() > 0.005  # and the frames move
        # a fixed camera draws its background once; a following one re-centres now and then, not every frame
        assert movie.redraws == 1 if not follow else 1 < movie.redraws < len(movie) // 2
        if panel:
            assert len(movie.fig.axes) == 4 and movie.cursors[0].get_xdata()[0] == float(traj.time[movie.idx[-1]])
    finally:
        movie.close()


def test_without_a_path_it_returns_an_animation_a_notebook_displays(traj):
    anim = traj.ntrailer.animate(frames=3, size=(160, 120))
    html = anim._repr_html_()
    assert "<script" in html and html.count("data:image/png;base64") == 3  # an interactive player of 3 frames
    import matplotlib.pyplot as plt

    plt.close(anim._fig)


def test_cli_animate(traj, tmp_path):
    save(traj, tmp_path / "run.nc")
    res = CliRunner().invoke(app, ["animate", str(tmp_path / "run.nc"), "--plot", str(tmp_path / "a.gif"), "--frames", "8"])
    assert res.exit_code == 0, res.output
    with Image.open(tmp_path / "a.gif") as im:
        assert im.n_frames == 8
    res = CliRunner().invoke(app, ["animate", str(tmp_path / "missing.nc")])
    assert res.exit_code == 2 and "does not exist" in res.output


def test_piped_the_frames_stage_is_one_line_when_it_ends_and_quiet_none(traj, tmp_path):
    import subprocess
    import sys

    save(traj, tmp_path / "run.nc")
    args = [sys.executable, "-m", "ntrailer.cli", "animate", str(tmp_path / "run.nc"), "--plot", str(tmp_path / "a.gif"),
            "--frames", "4", "--size", "160x120"]
    res = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert len(res.stderr.splitlines()) == 1 and res.stderr.startswith("frames: 4 in ") and res.stderr.rstrip(
        ).endswith(" s")
    quiet = subprocess.run(args + ["--overwrite", "--quiet"], capture_output=True, text=True, timeout=300)
    assert quiet.returncode == 0 and quiet.stderr == ""
