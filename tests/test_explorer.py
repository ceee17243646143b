"""The explorer in a real browser (Debian's chromium driven by Playwright), and its API."""

import contextlib
import math
import json
import os
import shutil
import urllib.request
from pathlib import Path

import pytest

from ntrailer import State, Vehicle, simulate, summary
from ntrailer.explorer import serve
from ntrailer.scenario import DEFAULTS

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
ARTIFACTS = Path(__file__).parent.parent / "out" / "artifacts"
FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync"]


TOKEN = {}  # this module's server's per-launch token, sent by post()


@pytest.fixture(scope="module")
def httpd():
    srv = serve(0, background=True)
    TOKEN["value"] = srv.token
    yield srv
    srv.shutdown()
    srv.server_close()


@pytest.fixture(scope="module")
def server(httpd):
    return f"http://127.0.0.1:{httpd.server_address[1]}"


def post(url, obj, client=None):
    """POST ``obj`` as JSON with this server's token (and, as a page does, its client id)."""
    headers = {"Content-Type": "application/json", "X-Ntrailer-Token": TOKEN["value"]}
    if client is not None:
        headers["X-Ntrailer-Client"] = client
    req = urllib.request.Request(url, data=json.dumps(obj).encode(), headers=headers)
    try:
        with urllib.request.urlopen(req) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read())


def test_the_vehicle_endpoint_gives_the_convoy_at_rest(server):
    # straight along +x, B0's axle at the origin: each axle a hitch offset and a drawbar behind the one before
    code, out = post(server + "/api/vehicle", {"vehicle": {"mass": [2.0, 1.0, 1.0], "inertia": [1.0, 0.5, 0.5],
                                                           "drawbar": [2.0, 3.0], "hitch_offset": [0.5, -0.25]}})
    assert code == 200
    assert out["rest"]["axle_x"] == pytest.approx([0.0, -2.5, -5.25], abs=1e-15)
    assert out["rest"]["axle_y"] == [0.0] * 3 and out["rest"]["heading"] == [0.0] * 3
    assert out["bodies"]["drawbar"] == [2.0, 3.0]


def test_api_matches_the_python_api_and_names_bad_fields(server):
    code, out = post(server + "/api/simulate", {"vehicle": {"n": 2}, "initial": {"u": 1.0, "omega": 0.3, "alpha": "0.1, pi/4"},
                                                "run": {"t_final": 5}})
    assert code == 200
    v = Vehicle.from_dict({**DEFAULTS["vehicle"], "n": 2})
    want = summary(simulate(v, State(1.0, 0.3, [0.1, 0.7853981633974483]), 5.0))
    assert out["summary"]["energy_initial"] == want["energy_initial"] and out["summary"]["steps"] == want["steps"]
    assert len(out["time"]) == out["samples_total"] == 1001 and len(out["axle_x"][0]) == 3  # every sample
    code, out = post(server + "/api/simulate", {"vehicle": {"n": 2, "ell": -1}, "initial": {"alpha": "0.1,0.2"}})
    assert code == 400 and out["field"] == "ell" and "`ell` must be > 0" in out["error"]
    code, out = post(server + "/api/simulate", {"vehicle": {"n": 2, "M": 0, "ell": -1},
                                                "initial": {"u": "x", "alpha": "0.1,0.2"}, "run": {"t_final": -3}})
    assert code == 400 and out["field"] == "M" and [e["field"] for e in out["errors"]] == ["M", "ell", "u", "t_final"]
    assert all(e["error"] for e in out["errors"])
    code, out = post(server + "/api/simulate", {"vehicle": {"wheels": 4}})
    assert code == 400 and "unknown key" in out["error"]
    code, out = post(server + "/api/equilibria", {"vehicle": {"n": 1}, "energy": 1.0})
    assert code == 200 and [e["kind"] for e in out["equilibria"]] == ["stable node", "unstable node", "saddle", "saddle"]
    code, out = post(server + "/api/circles", {"vehicle": {"n": 2, "a": 0.0}, "u0": 2.0, "omega0": 0.5})
    assert code == 200 and out["exists"] and len(out["circles"]) == 4


@contextlib.contextmanager
def chromium_page(httpd, n: int, viewport=(1400, 850), clock: bool = False):
    """The explorer's page in headless chromium, with ``n`` typed in (and its change event fired); ``clock``:
    Playwright's clock installed first (time still flows; a test may jump it)."""
    if os.environ.get("NTRAILER_SKIP_BROWSER") == "1":
        pytest.skip("NTRAILER_SKIP_BROWSER=1")
    if not os.path.exists(CHROMIUM):
        pytest.fail("chromium is not installed: `make test` installs Debian's chromium (apt-get install chromium)")
    from playwright.sync_api import sync_playwright

    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=FLAGS)
        page = browser.new_page(viewport={"width": viewport[0], "height": viewport[1]})
        if clock:
            page.clock.install()
        page.goto(httpd.url)
        page.fill("#n", str(n))
        page.dispatch_event("#n", "change")
        yield page
        browser.close()


@pytest.mark.slow
def test_explorer_in_chromium(server, httpd):
    with chromium_page(httpd, 2) as page:
        assert page.input_value("#alpha") == "0.3, -0.2"
        page.fill("#M", "1.5")
        page.click("#run")
        page.wait_for_function("Number(document.getElementById('frame').textContent) > 20", timeout=30000)
        f1 = int(page.text_content("#frame"))
        page.wait_for_function(f"Number(document.getElementById('frame').textContent) > {f1}", timeout=10000)
        # the numbers shown are the Python API's for the same inputs
        v = Vehicle.from_dict({**DEFAULTS["vehicle"], "n": 2, "M": 1.5})
        want = summary(simulate(v, State(1.0, 0.6, [0.3, -0.2]), 25.0))
        assert float(page.text_content("#energy-initial")) == pytest.approx(want["energy_initial"], rel=1e-11)
        assert float(page.text_content("#energy-final")) == pytest.approx(want["energy_final"], rel=1e-11)
        assert int(page.text_content("#steps")) == want["steps"]
        assert page.text_content("#engine") == "heyoka"
        page.wait_for_function("document.getElementById('equilibria').textContent.includes('stable node')", timeout=10000)
        page.screenshot(path=str(ARTIFACTS / "explorer.png"))
        # playback: pause stops time, the slider scrubs, the plots carry tick labels
        page.click("#play")  # pause (or, if the run already ended, play again from the start)
        if page.text_content("#play") == "pause":
            page.click("#play")
        f_paused = int(page.text_content("#frame"))
        page.evaluate("new Promise((ok) => requestAnimationFrame(() => requestAnimationFrame(ok)))")
        assert int(page.text_content("#frame")) == f_paused  # two drawn frames later: still there
        page.evaluate("(() => { const s = document.getElementById('scrub'); s.value = 300; "
                      "s.dispatchEvent(new Event('input')); })()")
        assert int(page.text_content("#frame")) == 300
        assert float(page.text_content("#time")) == pytest.approx(300 * 25.0 / 1000, rel=1e-9)
        # the plots are plotly's: tick labels in the DOM, numbers on both axes, a legend, axis titles with units
        for plot in ("plot-alpha", "plot-uw", "plot-energy"):
            xt = page.eval_on_selector_all(f"#{plot} .xtick text", "els => els.map(e => e.textContent)")
            yt = page.eval_on_selector_all(f"#{plot} .ytick text", "els => els.map(e => e.textContent)")
            assert len(xt) >= 3 and len(yt) >= 2, (plot, xt, yt)
        xt = page.eval_on_selector_all("#plot-alpha .xtick text", "els => els.map(e => Number(e.textContent))")
        assert min(xt) >= 0 and max(xt) <= 25  # the time axis spans the run
        assert page.text_content("#plot-alpha .ytitle") == "α (rad)"
        assert page.eval_on_selector_all("#plot-uw .legendtext", "els => els.map(e => e.textContent)") == [
            "u (length/time)", "ω (rad/time)"]
        # the plane: a grid with its scale shown; the camera follows B0 (the default) or fits the run
        assert page.text_content("#scale").startswith("grid ") and page.input_value("#camera") == "follow"
        follow_step = float(page.evaluate("document.body.dataset.gridStep"))
        page.select_option("#camera", "fit")
        assert float(page.evaluate("document.body.dataset.gridStep")) > follow_step  # the whole run: a coarser grid
        # bad input: the CLI's message, next to the field
        page.fill("#ell", "-1")
        page.click("#run")
        page.wait_for_function("document.querySelector('.err[data-for=ell]').textContent.length > 0", timeout=10000)
        assert "ell must be > 0" in page.text_content(".err[data-for=ell]")  # plain text: no code marks
        assert "`" not in page.text_content(".err[data-for=ell]")
        page.screenshot(path=str(ARTIFACTS / "explorer-error.png"))


def test_cli_explore_prints_its_address_and_serves():
    import re
    import subprocess
    import sys

    proc = subprocess.Popen([sys.executable, "-m", "ntrailer.cli", "explore", "--port", "0"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()
        m = re.search(r"http://127\.0\.0\.1:(\d+)/\?token=([A-Za-z0-9_-]{20,})", line)
        assert m, line
        with urllib.request.urlopen(m.group(0)) as r:
            page = r.read()
            assert r.status == 200 and b"ntrailer explorer" in page and b"n <= 100 trailers" in page
    finally:
        proc.terminate()
        proc.wait(timeout=120)  # a ceiling for a loaded machine, not a timing assumption


def test_api_takes_general_convoys_and_forces_but_no_files(server):
    from ntrailer.applied import Inputs

    body = {"vehicle": {"mass": [2.0, 1.0, 0.8], "inertia": [0.5, 0.2, 0.1], "com": [0.3, 0.1, 0.0],
                        "drawbar": [1.2, 1.0], "hitch_offset": [0.3, -0.2]},
            "initial": {"u": 1.0, "omega": 0.3, "alpha": "0.1, 0"}, "run": {"t_final": 5},
            "inputs": {"force": 0.2, "axle_drag": 0.05}}
    code, out = post(server + "/api/simulate", body)
    assert code == 200 and out["forced"] and out["bodies"]["hitch_offset"] == [0.3, -0.2]
    v = Vehicle.from_dict(body["vehicle"])
    want = summary(simulate(v, State(1.0, 0.3, [0.1, 0.0]), 5.0, inputs=Inputs(force=0.2, axle_drag=0.05)))
    assert out["summary"]["energy_final"] == want["energy_final"]
    assert out["summary"]["max_rel_energy_balance_error"] < 1e-12 and max(map(abs, out["energy_error"])) < 1e-12
    code, out = post(server + "/api/simulate", {**body, "inputs": {"schedule": "/etc/passwd"}})
    assert code == 400 and out["field"] == "schedule" and "no `schedule`" in out["error"]
    code, out = post(server + "/api/simulate", {**body, "vehicle": {**body["vehicle"], "mass": [2.0, -1.0, 0.8]}})
    assert code == 400 and out["field"] == "mass" and "`mass[1]` = -1.0: must be > 0" in out["error"]
    code, out = post(server + "/api/equilibria", {"vehicle": body["vehicle"], "energy": 1.0})
    assert code == 200 and len(out["equilibria"]) == 8


@pytest.mark.slow
def test_explorer_per_body_form_in_chromium(server, httpd):
    from ntrailer.applied import Inputs

    with chromium_page(httpd, 2) as page:
        page.check("#per-body")
        assert page.is_visible("#hitch_offset_2") and not page.is_visible("#drawbar_0")
        page.fill("#hitch_offset_1", "0.4")
        page.fill("#com_2", "0.1")
        page.fill("#force", "0.1")
        page.click("#run")
        page.wait_for_function("Number(document.getElementById('frame').textContent) > 20", timeout=30000)
        v = Vehicle(mass=[2.0, 1.0, 1.0], inertia=[0.6, 0.2, 0.2], com=[0.4, 0.0, 0.1], drawbar=[1.0, 1.0],
                    hitch_offset=[0.4, 0.0])
        want = summary(simulate(v, State(1.0, 0.6, [0.3, -0.2]), 25.0, inputs=Inputs(force=0.1)))
        assert float(page.text_content("#energy-final")) == pytest.approx(want["energy_final"], rel=1e-11)
        assert "energy balance" in page.text_content("#energy-title")
        page.screenshot(path=str(ARTIFACTS / "explorer-per-body.png"))
        page.fill("#mass_2", "-1")
        page.click("#run")
        page.wait_for_function("document.querySelector('.err[data-for=mass]').textContent.length > 0", timeout=10000)
        assert "mass[2] = -1.0: must be > 0" in page.text_content(".err[data-for=mass]")


def test_drive_and_plan_api_are_the_python_api(server):
    from ntrailer.drive import Drive
    from ntrailer.plan import maneuver, plan

    code, out = post(server + "/api/drive/step", {"force": 1.0}, "nobody")
    assert code == 400 and "start one first" in out["error"]
    code, out = post(server + "/api/drive/start", {"vehicle": {"n": 2}, "inputs": {"axle_drag": 0.1}}, "p1")
    assert code == 200 and out["frame"]["axle_x"] == [0.0, -1.0, -2.0] and out["frames"] == 5
    steps = [(1.5, 0.0), (1.5, 0.4), (-1.0, -0.4)]
    got = [post(server + "/api/drive/step", {"force": F, "torque": T}, "p1")[1] for F, T in steps]
    d = Drive(Vehicle.from_dict({**DEFAULTS["vehicle"], "n": 2}), axle_drag=0.1)
    for (F, T), g in zip(steps, got):
        want = d.step(F, T)
        assert g["time"] == want.time.values.tolist() and len(g["time"]) == 6  # 50 frames per time unit
        assert g["u"] == want.u.values.tolist() and g["alpha"] == want.alpha.values.tolist()
    code, out = post(server + "/api/drive/step", {"force": "fast"}, "p1")
    assert code == 400 and out["field"] == "force"
    # a page that cannot keep real time asks for longer chunks: the same drive, a longer step, the same samples
    code, out = post(server + "/api/drive/step", {"force": 1.0, "duration": 0.4}, "p1")
    want = d.step(1.0, 0.0, 0.4)
    assert code == 200 and out["time"] == want.time.values.tolist() and out["u"] == want.u.values.tolist()
    assert out["time"][-1] - out["time"][0] == pytest.approx(0.4) and len(out["time"]) == 6
    for bad in (5.0, 0.0, "long"):
        code, out = post(server + "/api/drive/step", {"force": 1.0, "duration": bad}, "p1")
        assert code == 400 and out["field"] == "duration", bad
    code, out = post(server + "/api/plan", {"vehicle": {"n": 2}, "maneuver": "u-turn", "radius": 5, "speed": 1.5})
    assert code == 200 and len(out["time"]) == out["samples_total"]
    want = plan(Vehicle.from_dict({**DEFAULTS["vehicle"], "n": 2}), maneuver("u-turn", radius=5), speed=1.5)
    assert out["summary"]["max_abs_force"] == float(abs(want.force).max())
    code, out = post(server + "/api/plan", {"vehicle": {"mass": [1, 1], "inertia": [1, 1], "com": [0, 0],
                                                        "drawbar": [1], "hitch_offset": [0.3]}})
    assert code == 400 and out["field"] == "hitch_offset" and "on-axle" in out["error"]


def _shown(page):
    return json.loads(page.evaluate("document.body.dataset.driveState"))


def _hold(page, key, until_t):
    """Hold ``key`` until the page shows simulated time ``until_t`` (an observable event, not a sleep)."""
    page.keyboard.down(key)
    page.wait_for_function(f"JSON.parse(document.body.dataset.driveState || '{{\"t\": -1}}').t >= {until_t}",
                           timeout=60000)
    page.keyboard.up(key)
    return _shown(page)


@pytest.mark.slow
def test_explorer_drive_and_plan_modes_in_chromium(server, httpd):
    from ntrailer.drive import Drive
    from ntrailer.plan import maneuver, plan

    with chromium_page(httpd, 2) as page:
        page.check("#mode-drive")
        page.fill("#axle_drag", "0.1")
        page.click("#drive-start")
        page.wait_for_function("document.body.dataset.driveState !== undefined", timeout=30000)
        s1 = _hold(page, "ArrowUp", 1.0)  # traction for a second from rest: forward
        assert s1["u"] > 0.05
        s2 = _hold(page, "ArrowLeft", s1["t"] + 1.0)  # steering torque to the left while moving
        s3 = _hold(page, "ArrowDown", s2["t"] + 1.5)  # braking
        assert s3["u"] < s2["u"]
        # drive mode's own panels: live plots of speed, yaw rate, alpha and the inputs; the simulate panels hidden
        for sel in ("#summary", "#theory", "#run", "#playback"):
            assert page.is_hidden(sel), sel
        grown = page.evaluate("document.getElementById('plot-uw').data[0].x.length")
        assert grown > 10
        _hold(page, "ArrowUp", s3["t"] + 0.5)
        page.wait_for_function(f"document.getElementById('plot-uw').data[0].x.length > {grown}", timeout=30000)
        last_t = page.evaluate("document.getElementById('plot-uw').data[0].x.slice(-1)[0]")
        assert last_t > s3["t"]
        assert page.eval_on_selector_all("#plot-energy .legendtext", "els => els.map(e => e.textContent)") == [
            "F (force)", "τ (torque)"]
        page.screenshot(path=str(ARTIFACTS / "explorer-drive.png"))
        client = page.evaluate("CLIENT")
        drive, _ = httpd.drives.get(client)
        history = list(drive.history)
        assert {h["force"] for h in history} >= {2.0, -2.0} and {h["torque"] for h in history} >= {1.0}
        # the state the page shows is the Python API's for the same inputs, chunk by chunk
        again = Drive(Vehicle.from_dict({**DEFAULTS["vehicle"], "n": 2}), axle_drag=0.1)
        frames = {}
        for h in history:
            tr = again.step(h["force"], h["torque"], h["duration"])  # the page sizes its chunks
            frames.update({round(float(t), 9): tr.isel(time=i) for i, t in enumerate(tr.time.values)})
        for s in (s1, s2, s3):
            f = frames[round(s["t"], 9)]
            assert s["u"] == pytest.approx(float(f.u), rel=1e-12, abs=1e-15)
            assert s["omega"] == pytest.approx(float(f.omega), rel=1e-12, abs=1e-15)
            assert s["alpha"] == pytest.approx(f.alpha.values.tolist(), rel=1e-12, abs=1e-15)
        assert any(abs(float(f.omega)) > 1e-3 for f in frames.values())  # the torque turned it
        # plan mode: a maneuver drawn and played, with the inputs the Python API finds
        page.check("#mode-plan")
        page.select_option("#maneuver", "u-turn")
        page.fill("#radius", "5")
        page.click("#plan-run")
        page.wait_for_function("document.getElementById('status').textContent.startsWith('plan:')", timeout=60000)
        page.wait_for_function("Number(document.getElementById('frame').textContent) > 20", timeout=30000)
        want = plan(Vehicle.from_dict({**DEFAULTS["vehicle"], "n": 2}), maneuver("u-turn", radius=5), speed=1.5,
                    inputs=__import__("ntrailer").Inputs(axle_drag=0.1))
        assert f"max |F| {float(abs(want.force).max()):.4g}" in page.text_content("#status")
        page.screenshot(path=str(ARTIFACTS / "explorer-plan.png"))


@pytest.mark.slow
def test_drive_mode_asks_for_longer_chunks_when_the_server_cannot_keep_real_time(httpd):
    """A server slower than the chunks it is asked for (every answer 0.4 s late on the page's clock, as a loaded
    machine would be): the page asks for longer chunks (fewer requests, so real time holds) up to its bound, says
    so beside the real-time factor, and the simulated time keeps advancing. The lateness is the page's own clock
    jumped (Playwright's clock) while the answer is held, so no wall time is waited and load cannot change it."""

    def slow(route):
        response = route.fetch()
        page.clock.fast_forward(400)  # the page sees the answer 0.4 s after its request
        route.fulfill(response=response)

    with chromium_page(httpd, 1, clock=True) as page:
        page.check("#mode-drive")
        page.click("#drive-start")
        page.wait_for_function("document.body.dataset.driveState !== undefined", timeout=30000)
        page.route("**/api/drive/step", slow)  # (the first chunks are 0.1 long: app.js's pump)
        page.wait_for_function("Number(document.body.dataset.driveChunk) >= 0.5", timeout=60000)
        chunk = float(page.evaluate("document.body.dataset.driveChunk"))
        assert 0.5 <= chunk <= 1.0  # sessions.CHUNK_RANGE bounds it
        page.wait_for_function("Number((document.getElementById('drive-rtf').textContent.match(/chunks of ([0-9.]+)/)"
                               " || [0, 0])[1]) >= 0.5", timeout=30000)  # said beside the real-time factor
        t = _shown(page)["t"]
        page.wait_for_function(f"JSON.parse(document.body.dataset.driveState).t > {t + 1.0}", timeout=60000)
        page.unroute_all(behavior="wait")  # the answer in flight handled before the page closes


@pytest.mark.slow
def test_driving_a_steered_tractor_turns_the_wheels_to_the_lock_and_on_its_circle(server, httpd):
    # a car-like B0 (spec §13): holding ◀ turns the front wheels at the rate limit up to the lock and no further,
    # and then B0's rear axle drives on a circle of radius L / tan(steer_max) (the kinematic car)
    import math

    import numpy as np

    L, lock = 2.0, 0.5
    with chromium_page(httpd, 1) as page:
        page.check("#mode-drive")
        page.fill("#wheelbase", str(L))
        page.fill("#steer_max", str(lock))
        page.click("#drive-start")
        page.wait_for_function("document.body.dataset.driveState !== undefined", timeout=30000)
        s1 = _hold(page, "ArrowUp", 1.0)
        assert s1["u"] > 0.05 and s1["steer"] == 0
        page.keyboard.down("ArrowLeft")
        seen = [_shown(page)]
        for _ in range(26):  # each a later instant the page shows (an observable event, not a sleep)
            page.wait_for_function(f"JSON.parse(document.body.dataset.driveState).t >= {seen[-1]['t'] + 0.25}",
                                   timeout=60000)
            seen.append(_shown(page))
        page.keyboard.up("ArrowLeft")
        page.screenshot(path=str(ARTIFACTS / "explorer-drive-steered.png"))
    steer = np.array([s["steer"] for s in seen])
    assert np.all(np.diff(steer) >= -1e-15) and steer.max() == pytest.approx(lock, abs=1e-12)
    assert np.all(steer <= lock + 1e-12)
    at_lock = [s for s in seen if abs(s["steer"] - lock) < 1e-12]
    assert len(at_lock) >= 20
    x, y = np.array([s["x"] for s in at_lock]), np.array([s["y"] for s in at_lock])
    A = np.column_stack([2 * x, 2 * y, np.ones_like(x)])  # x^2 + y^2 = 2 a x + 2 b y + c: a least-squares circle
    a, b, c = np.linalg.lstsq(A, x * x + y * y, rcond=None)[0]
    radius = math.sqrt(c + a * a + b * b)
    assert radius == pytest.approx(L / math.tan(lock), rel=0.01)
    assert seen[-1]["rtf"] is not None and seen[-1]["rtf"] > 0
    (ARTIFACTS / "explorer-drive-steered.json").write_text(json.dumps({"real_time_factor": seen[-1]["rtf"],
                                                                        "radius": radius}))


@pytest.mark.slow
def test_an_optimal_plan_draws_its_walls_and_follows_its_goal_when_dragged(server, httpd):
    """Plan mode's optimal planner: the scene's walls come back and are drawn, the last axle ends on the goal, and
    dragging the goal on the plane solves the plan again for the new goal (its heading kept)."""
    from ntrailer import presets
    from ntrailer.plan.optimal import scene

    want = scene("reverse-into-bay", presets.preset("car-caravan"))
    with chromium_page(httpd, 1) as page:
        page.check("#mode-plan")
        page.select_option("#opt-vehicle", "car-caravan")
        page.select_option("#scene", "reverse-into-bay")
        page.click("#optimal-run")
        page.wait_for_function("document.getElementById('status').textContent.startsWith('optimal plan:')",
                               timeout=120000)
        first = json.loads(page.evaluate("document.body.dataset.planState"))
        assert first["obstacles"] == len(want.obstacles) > 0 and first["feasible"]
        # the inputs' plot: the traction (N: the preset is in SI) and the steering angle each on its own axis
        titles = page.eval_on_selector_all("#plot-energy .g-ytitle text, #plot-energy .g-y2title text",
                                           "els => els.map(e => e.textContent)")
        assert titles == ["F (N)", "δ (rad)"], titles
        assert page.eval_on_selector_all("#plot-uw .legendtext", "els => els.map(e => e.textContent)") == [
            "u (m/s)", "ω (rad/s)"]
        car = presets.preset("car-caravan")  # the form follows the preset the plan used
        assert page.input_value("#n") == "1" and float(page.input_value("#wheelbase")) == car.wheelbase
        assert page.is_checked("#per-body") and float(page.input_value("#mass_1")) == car.mass[1]
        applies = "(id) => document.getElementById(id).closest('.na') === null"  # (plan mode hides both anyway)
        assert not page.evaluate(f"({applies})('torque')") and page.evaluate(f"({applies})('steer')")
        assert first["goal"] == pytest.approx(list(want.goal))
        assert math.hypot(first["end"][0] - want.goal[0], first["end"][1] - want.goal[1]) < 0.1
        page.wait_for_function("document.body.dataset.goalAt !== undefined")
        x, y = json.loads(page.evaluate("document.body.dataset.goalAt"))
        page.evaluate("document.getElementById('status').textContent = 'dragging'")
        page.mouse.move(x, y)
        page.mouse.down()
        page.mouse.move(x, y - 15, steps=5)  # out of the bay a little, along its axis (sideways the walls bind)
        page.mouse.up()
        page.wait_for_function("document.getElementById('status').textContent.startsWith('optimal plan:')",
                               timeout=120000)
        second = json.loads(page.evaluate("document.body.dataset.planState"))
        assert second["goal"][1] > first["goal"][1] + 0.05 and second["goal"][2] == pytest.approx(first["goal"][2])
        assert second["goal"][0] == pytest.approx(first["goal"][0], abs=1e-3)  # dragged straight out, along y
        assert math.hypot(second["end"][0] - second["goal"][0], second["end"][1] - second["goal"][1]) < 0.1
        page.screenshot(path=str(ARTIFACTS / "explorer-optimal-plan.png"))


def test_an_optimal_plan_is_driven_through_a_trucks_loop_when_asked(server, httpd):
    """Plan mode's closed loop: the plan followed at 20 Hz through noisy, late sensors and a lagging steering servo;
    the page plays the driven convoy and says how far it strayed (the server's follow(), its figures); a loop
    setting out of its range is a 400 naming it."""
    with chromium_page(httpd, 1) as page:
        page.check("#mode-plan")
        page.select_option("#opt-vehicle", "car-caravan")
        page.select_option("#scene", "loading-dock")
        page.check("#opt-loop")
        assert page.is_visible("#loop-delay")
        page.fill("#loop-delay", "2")
        page.click("#optimal-run")
        page.wait_for_function("document.getElementById('status').textContent.startsWith('optimal plan:')",
                               timeout=120000)
        state = json.loads(page.evaluate("document.body.dataset.planState"))
        assert state["followed"] is not None and state["followed"]["final_position_error"] < 0.15
        assert "driven through the loop (rate-lqr)" in page.text_content("#status")
        # the convoy played is the driven one: its last axle ends where the run's summary says, off the plan's end
        end = state["end"]
        assert math.hypot(end[0] - state["goal"][0], end[1] - state["goal"][1]) == pytest.approx(
            state["followed"]["final_position_error"], abs=1e-6)
        page.screenshot(path=str(ARTIFACTS / "explorer-optimal-loop.png"))
    for loop, field in (({"delay": -1}, "delay"), ({"position": 5.0}, "position"), ({"steer_lag": "slow"}, "steer_lag"),
                        ({"gps": 1}, "gps")):  # (the page's names: the error's text says loop.delay)
        code, out = post(server + "/api/plan/optimal", {"vehicle": {"preset": "car-caravan"}, "scene": "loading-dock",
                                                        "loop": loop})
        assert code == 400 and out["field"] == field and "loop" in out["error"], (loop, out)


@pytest.mark.parametrize("vehicle,field", [
    ({"mass": [[], 1.0], "inertia": [1.0, 1.0], "com": [0.1, 0.0], "drawbar": [1.0], "hitch_offset": [0.0],
      "wheelbase": 2.0}, "mass"),
    ({"mass": [1.0, 1.0], "inertia": [[[[1.0]]], 1.0], "com": [0.1, 0.0], "drawbar": [1.0], "hitch_offset": [0.0],
      "wheelbase": 2.0}, "inertia"),
    ({"mass": [1.0, 1.0], "inertia": [1.0, 1.0], "com": [[1.0] * 100000, 0.0], "drawbar": [1.0],
      "hitch_offset": [0.0], "wheelbase": 2.0}, "com"),
])
def test_a_list_inside_a_vehicle_list_is_a_400_naming_the_field(server, vehicle, field):
    # the reported requests: 500 "setting an array element with a sequence" before
    code, out = post(server + "/api/simulate", {"vehicle": vehicle, "initial": {"s": 1.0, "alpha": [0.0]},
                                                "run": {"t_final": 2.0}, "inputs": {"steer": 0.2, "force": 0.1}})
    assert code == 400 and out["field"] == field and f"`{field}[0]`" in out["error"], out


@pytest.mark.parametrize("preset", [[], {}])
def test_a_preset_that_is_not_a_name_is_a_400(server, preset):
    code, out = post(server + "/api/plan/optimal", {"vehicle": {"preset": preset}, "scene": "parallel-park"})
    assert code == 400 and out["field"] == "preset", out


def test_optimal_plans_are_solved_one_at_a_time_and_the_server_keeps_serving(server):
    # the report: 20 at once, 10 answered 503, 10 never, then SIGSEGV. Now a plan asked for while one is being
    # solved is answered 503 at once (the solve's slot held here, so nothing depends on timing)
    from ntrailer.explorer import sessions

    body = {"vehicle": {"preset": "car-caravan"}, "scene": "loading-dock"}
    assert sessions._SOLVES.acquire(blocking=False)
    try:
        code, out = post(server + "/api/plan/optimal", body)
        assert code == 503 and "try again" in out["error"]
        assert post(server + "/api/simulate", {"vehicle": {"n": 1}, "run": {"t_final": 0.5}})[0] == 200
    finally:
        sessions._SOLVES.release()
    assert post(server + "/api/plan/optimal", body)[0] == 200  # the slot free again: it plans


#: What the page's layout must hold at a laptop's size: nothing cut on the right, the mode selector in view, the
#: run's summary on the first screen (a JS expression that returns the failures found).
_LAYOUT = """() => {
  const w = innerWidth, h = innerHeight, bad = [];
  if (document.documentElement.scrollWidth > w) bad.push("the page scrolls sideways");
  const inView = (id) => { const r = document.getElementById(id).getBoundingClientRect();
                           return r.width > 0 && r.left >= 0 && r.right <= w + 0.5 && r.top >= 0 && r.bottom <= h + 0.5; };
  if (!inView("modes")) bad.push("the mode selector is out of view");
  const main = document.querySelector("main").getBoundingClientRect();
  document.querySelectorAll("#playback select, #playback button").forEach((e) => {
    const r = e.getBoundingClientRect();
    if (r.width > 0 && (r.right > main.right + 0.5 || r.width < 40) || (r.width > 0 && e.tagName === "SELECT" && r.width < 70)) bad.push("cut: " + e.id);
  });
  const form = document.getElementById("form").getBoundingClientRect();
  document.querySelectorAll("#form input, #form select, #form button").forEach((e) => {
    const r = e.getBoundingClientRect();
    if (r.width > 0 && r.right > form.right + 0.5) bad.push("cut: " + (e.id || e.name || e.tagName));
  });
  return bad;
}"""


@pytest.mark.slow
@pytest.mark.parametrize("width,height", [(1024, 700), (1280, 720)])
def test_the_page_fits_a_laptop_a_hint_first_the_mode_selector_always_in_view(server, httpd, width, height):
    with chromium_page(httpd, 2, viewport=(width, height)) as page:
        assert page.is_visible("#hint") and "Run" in page.text_content("#hint")  # the empty canvas says what to do
        page.wait_for_function("document.body.dataset.atRest === '3'", timeout=30000)  # and shows the convoy at rest
        page.screenshot(path=str(ARTIFACTS / f"explorer-at-rest-{width}x{height}.png"))
        assert page.evaluate(_LAYOUT) == []
        page.click("#run")
        page.wait_for_function("Number(document.getElementById('frame').textContent) > 5", timeout=30000)
        assert not page.is_visible("#hint")
        page.evaluate("document.getElementById('form').scrollTop = 10000")  # the form scrolled to its end
        assert page.evaluate(_LAYOUT) == [], "after a run, with the form scrolled"
        top = page.evaluate("document.getElementById('energy-initial').getBoundingClientRect().bottom")
        assert 0 < top <= height, "the run's summary is below the fold"
        page.screenshot(path=str(ARTIFACTS / f"explorer-{width}x{height}.png"))
        for mode in ("drive", "plan"):  # every mode's form fits too
            page.check(f"#mode-{mode}")
            assert page.evaluate(_LAYOUT) == [], mode
            page.screenshot(path=str(ARTIFACTS / f"explorer-{mode}-{width}x{height}.png"))
        page.check("#per-body")  # the per-body table fits its column too
        assert page.evaluate(_LAYOUT) == [], "per body"


@pytest.mark.slow
def test_only_the_fields_that_apply_show_and_the_theory_only_where_energy_is_conserved(server, httpd):
    with chromium_page(httpd, 1) as page:
        assert page.is_visible("#torque") and not page.is_visible("#steer") and page.is_visible("#omega")
        page.fill("#wheelbase", "2.0")
        page.dispatch_event("#wheelbase", "input")
        applies = "(id) => document.getElementById(id).closest('.na') === null"  # (plan mode hides both anyway)
        assert not page.evaluate(f"({applies})('torque')") and page.evaluate(f"({applies})('steer')") and not page.is_visible("#omega")
        page.fill("#steer", "0.2")
        page.fill("#force", "0.1")
        page.click("#run")
        page.wait_for_function("document.getElementById('status').textContent.startsWith('done')", timeout=30000)
        assert not page.is_visible("#theory") and page.is_visible("#theory-off")
        page.fill("#wheelbase", "")
        page.dispatch_event("#wheelbase", "input")
        page.fill("#force", "")
        page.click("#run")
        page.wait_for_function("document.getElementById('equilibria').textContent.includes('node')", timeout=30000)
        assert page.is_visible("#theory") and not page.is_visible("#theory-off")


@pytest.mark.slow
def test_every_bad_field_is_flagged_at_once(server, httpd):
    with chromium_page(httpd, 2) as page:
        page.fill("#M", "-1")
        page.fill("#ell", "0")
        page.fill("#t_final", "soon")
        page.click("#run")
        page.wait_for_function("document.querySelectorAll('input.bad').length >= 3", timeout=10000)
        bad = page.eval_on_selector_all("input.bad", "els => els.map(e => e.id)")
        assert set(bad) == {"M", "ell", "t_final"}, bad
        for field, needle in (("M", "M must be > 0"), ("ell", "ell must be > 0"), ("t_final", "t_final")):
            assert needle in page.text_content(f".err[data-for={field}]"), field
        assert page.text_content("#status") == "3 errors"
