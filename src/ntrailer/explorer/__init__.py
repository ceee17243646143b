"""The browser explorer: a local web server over the public API; the page only draws.

``serve(port)`` binds 127.0.0.1 and answers

* ``GET /`` — the page (``static/index.html``, ``static/app.js``);
* ``POST /api/simulate`` — ``{"vehicle": {...}, "initial": {...}, "run": {...}, "inputs": {...}}``, the
  same tables as a scenario file (``alpha`` may be text such as ``"0.1, pi/4"``; the vehicle in the
  source's form or per body; ``inputs`` without ``schedule``, which would name a file on this
  machine); returns the run's summary and its samples (at most :data:`MAX_FRAMES` of them, picked
  evenly);
* ``POST /api/equilibria`` — ``{"vehicle": {...}, "energy": E}``;
* ``POST /api/circles`` — ``{"vehicle": {...}, "u0": U, "omega0": W}``;
* ``POST /api/drive/start``, ``/api/drive/step``, ``/api/plan`` — the drive and plan modes
  (:mod:`ntrailer.explorer.drive`).

Bad input answers 400 with ``{"error": message, "field": name}``: the library's own message, and
the field it names so the page can show it next to that field.

A local server is still a server. Every API request must carry the per-launch token (the page reads
it from the URL the command prints and sends it as ``X-Ntrailer-Token``); every request a ``Host`` of 127.0.0.1 / localhost with the server's
port and, when it has one, a same-origin ``Origin``; API bodies must be ``application/json``
(so no other web page can make the server work, and DNS rebinding cannot read it). Each
simulation is bounded by :data:`LIMITS` (``n``, saved samples, wall time), and is cancelled when
its client disconnects or the same page starts a new run. Sockets time out after
:data:`SOCKET_TIMEOUT_S` and at most :data:`MAX_CONNECTIONS` requests are served at once.
"""

from __future__ import annotations

import hmac
import json
import re
import secrets
import select
import socket
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import Any, Callable
from urllib.parse import urlsplit

import numpy as np

from ..errors import NTrailerError

__all__ = ["serve", "simulate_payload", "vehicle_payload", "MAX_FRAMES", "LIMITS", "Cancelled"]

#: Samples sent to the page per run.
MAX_FRAMES = 600
MAX_BODY = 1 << 20
#: What one simulation request may ask for (answered 400 beyond, naming the limit).
LIMITS = {"n": 100, "samples": 20_000, "wall_s": 30.0}
SOCKET_TIMEOUT_S = 10.0
MAX_CONNECTIONS = 8


class Cancelled(Exception):
    """A simulation stopped because its client went away, a newer run replaced it, or it ran too long."""


def _field_of(exc: NTrailerError) -> str | None:
    """The page's name for the field an error names: ``alpha[1]`` -> ``alpha``, ``vehicle.ell`` -> ``ell``."""
    if not exc.field:
        m = re.search(r"`([A-Za-z_][A-Za-z_0-9]*)", str(exc))
        return m.group(1) if m else None
    m = re.match(r"[A-Za-z_][A-Za-z_0-9]*", exc.field.split(".")[-1])
    return m.group(0) if m else None


def _scenario(payload: dict[str, Any]):
    from ..inputs import parse_floats
    from ..scenario import build_scenario, scenario_tables

    if not isinstance(payload, dict):
        raise NTrailerError("the request must be a JSON object with tables vehicle, initial, run, inputs")
    tables = scenario_tables(payload, where="the request")
    if "schedule" in tables["inputs"]:
        raise NTrailerError("the explorer takes no `schedule` (a file on the server); give force and torque as "
                            "numbers, or use `ntrailer simulate --schedule`", field="schedule",
                            value=tables["inputs"]["schedule"], allowed="force, torque, axle_drag, axle_force")
    alpha = tables["initial"].get("alpha")
    if isinstance(alpha, str):
        tables["initial"]["alpha"] = parse_floats("alpha", alpha)
    return build_scenario(tables)


def limits_text() -> str:
    """:data:`LIMITS` in words, as the page and ``ntrailer explore --help`` state them."""
    return (f"n <= {LIMITS['n']} trailers, at most {LIMITS['samples']:,} saved samples (t_final / dt), "
            f"{LIMITS['wall_s']:g} s of computing")


def check_limits(s) -> None:
    """Refuse, before any work, a scenario beyond :data:`LIMITS` (the page states them too)."""
    from ..simulation import sample_count

    if s.vehicle.n > LIMITS["n"]:
        raise NTrailerError(f"`n` = {s.vehicle.n} is more than the explorer's limit of {LIMITS['n']} trailers "
                            "(use `ntrailer simulate` for longer convoys)", field="n", value=s.vehicle.n,
                            allowed=f"<= {LIMITS['n']}")
    samples = sample_count(s.vehicle.n, s.t_final, s.dt)
    if samples > LIMITS["samples"]:
        raise NTrailerError(f"`dt` = {s.dt!r} with `t_final` = {s.t_final:g} asks for {samples:,} samples, more than "
                            f"the explorer's limit of {LIMITS['samples']:,}; choose a larger dt", field="dt",
                            value=s.dt, allowed=f"samples <= {LIMITS['samples']}")


def simulate_payload(payload: dict[str, Any], *, cancelled: Callable[[], bool] | None = None,
                     started: Callable[[], None] | None = None) -> dict[str, Any]:
    """Run a simulation for the page: summary plus evenly picked samples (the public API only).

    ``cancelled`` is polled during the run (a few times a second); when it returns true, or the
    run passes ``LIMITS["wall_s"]``, the run stops with :class:`Cancelled`. ``started`` is called at
    each of those polls (the run is integrating).
    """
    from ..simulation import simulate, summary

    s = _scenario(payload)
    check_limits(s)
    deadline = time.monotonic() + LIMITS["wall_s"]

    def progress(t: float) -> None:
        if started is not None:
            started()
        if cancelled is not None and cancelled():
            raise Cancelled("the run was cancelled")
        if time.monotonic() > deadline:
            raise Cancelled(f"the run took longer than the explorer's limit of {LIMITS['wall_s']:g} s; "
                            "shorten t_final")

    traj = simulate(s.vehicle, s.state, s.t_final, dt=s.dt, engine=s.engine, tol=s.tol, progress=progress,
                    inputs=s.inputs)
    idx = np.unique(np.linspace(0, traj.sizes["time"] - 1, min(MAX_FRAMES, traj.sizes["time"])).astype(int))
    t = traj.isel(time=idx)
    E = traj.energy.values
    if "work" in traj:  # forced: the energy balance E - E(0) - work, relative to max E
        rel = (t.energy.values - E[0] - t.work.values) / max(float(np.max(np.abs(E))), 1e-300)
    else:
        rel = (t.energy.values - E[0]) / (abs(E[0]) if E[0] else 1.0)
    from .drive import frames

    return {
        "summary": summary(traj).to_dict(),
        "vehicle": s.vehicle.to_dict(),
        "bodies": s.vehicle.to_body_dict(),
        "forced": "work" in traj,
        **{k: v for k, v in frames(t).items() if k not in ("force", "torque")},
        "energy_error": rel.tolist(),
    }


def vehicle_payload(payload: dict[str, Any]):
    """The vehicle of a request's ``vehicle`` table (keys checked), within :data:`LIMITS`' ``n``."""
    from ..inputs import check_keys
    from ..scenario import VEHICLE_KEYS, build_vehicle

    if not isinstance(payload, dict):
        raise NTrailerError("the request must be a JSON object")
    vehicle = build_vehicle({"vehicle": check_keys("vehicle", payload.get("vehicle", {}), VEHICLE_KEYS)})
    if vehicle.n > LIMITS["n"]:
        raise NTrailerError(f"`n` = {vehicle.n} is more than the explorer's limit of {LIMITS['n']} trailers",
                            field="n", value=vehicle.n, allowed=f"<= {LIMITS['n']}")
    return vehicle


def _number(payload: dict[str, Any], key: str) -> float:
    v = payload.get(key)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise NTrailerError(f"`{key}` must be a real number; got {v!r}")
    return float(v)


def equilibria_payload(payload: dict[str, Any]) -> dict[str, Any]:
    from ..analysis.equilibria import equilibria

    v = vehicle_payload(payload)
    E = _number(payload, "energy")
    return {"energy": E, "equilibria": [e.to_dict() for e in equilibria(v, E, physical_only=v.n > 6)]}


def circles_payload(payload: dict[str, Any]) -> dict[str, Any]:
    from ..analysis.circles import circles

    v = vehicle_payload(payload)
    return circles(v, _number(payload, "u0"), _number(payload, "omega0"), physical_only=v.n > 6).to_dict()


def _plan(payload: dict[str, Any]) -> dict[str, Any]:
    from .drive import plan_payload

    return plan_payload(payload)


ROUTES = {"/api/simulate": simulate_payload, "/api/equilibria": equilibria_payload, "/api/circles": circles_payload,
          "/api/plan": _plan}
#: routes answered by the page's own drive (``ExplorerServer.drives``), by method name
DRIVE_ROUTES = {"/api/drive/start": "start", "/api/drive/step": "step"}
STATIC = {"/": ("index.html", "text/html; charset=utf-8"), "/app.js": ("app.js", "text/javascript; charset=utf-8")}


class Handler(BaseHTTPRequestHandler):
    server_version = "ntrailer-explorer"
    timeout = SOCKET_TIMEOUT_S  # a short body or unfinished headers cannot hold a thread forever

    def log_message(self, fmt, *args):  # quiet by default
        if getattr(self.server, "verbose", False):
            super().log_message(fmt, *args)

    def _send(self, code: int, body: bytes, ctype: str) -> None:
        self.send_response(code)
        self.send_header("Content-Type", ctype)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        self.end_headers()
        self.wfile.write(body)

    def _json(self, code: int, obj: Any) -> None:
        self._send(code, json.dumps(obj, allow_nan=False, default=float).encode(), "application/json")

    def _refuse(self, code: int, message: str) -> None:
        self.close_connection = True
        self._json(code, {"error": message, "field": None})

    def _trusted(self, token: str | None, *, need_token: bool = True) -> bool:
        """Host, Origin and token checks (DNS rebinding, cross-site requests)."""
        port = self.server.server_address[1]
        allowed = {f"127.0.0.1:{port}", f"localhost:{port}", f"[::1]:{port}"}
        if self.headers.get("Host") not in allowed:
            self._refuse(403, f"Host {self.headers.get('Host')!r} is not this server; open the address that "
                              "`ntrailer explore` printed")
            return False
        origin = self.headers.get("Origin")
        if origin is not None and origin not in {f"http://{h}" for h in allowed}:
            self._refuse(403, f"requests from origin {origin!r} are not allowed")
            return False
        if need_token and (token is None or not hmac.compare_digest(token.encode(), self.server.token.encode())):
            self._refuse(403, "missing or wrong token: open the address that `ntrailer explore` printed")
            return False
        return True

    def do_GET(self) -> None:  # noqa: N802
        url = urlsplit(self.path)
        if not self._trusted(None, need_token=False):  # the static page holds no secret; the API needs the token
            return
        if url.path not in STATIC:
            self._json(404, {"error": f"no page {url.path!r}", "field": None})
            return
        name, ctype = STATIC[url.path]
        body = resources.files(__package__).joinpath("static", name).read_bytes()
        if name == "index.html":
            body = body.replace(b"{{LIMITS}}", limits_text().encode())
        self._send(200, body, ctype)

    def _client_gone(self) -> bool:
        """True when the client has closed its end (the socket reads as end-of-file)."""
        try:
            ready, _, _ = select.select([self.connection], [], [], 0)
            return bool(ready) and self.connection.recv(1, socket.MSG_PEEK) == b""
        except (OSError, ValueError):
            return True

    def do_POST(self) -> None:  # noqa: N802
        if not self._trusted(self.headers.get("X-Ntrailer-Token")):
            return
        fn = ROUTES.get(self.path) or DRIVE_ROUTES.get(self.path)
        if fn is None:
            self._json(404, {"error": f"no endpoint {self.path!r}", "field": None})
            return
        ctype = (self.headers.get("Content-Type") or "").split(";")[0].strip().lower()
        if ctype != "application/json":
            self._refuse(415, f"the request body must be application/json; got Content-Type {ctype or None!r}")
            return
        text = self.headers.get("Content-Length")
        if text is None or not text.isdigit():
            self._refuse(400, f"Content-Length must be a number of bytes >= 0; got {text!r}")
            return
        length = int(text)
        if length > MAX_BODY:
            self._refuse(413, f"request body of {length} bytes is larger than {MAX_BODY}")
            return
        try:
            raw = self.rfile.read(length)
        except (TimeoutError, socket.timeout, OSError):
            self.close_connection = True
            return
        if len(raw) < length:
            self._refuse(400, f"the request body is shorter than its Content-Length ({len(raw)} < {length})")
            return
        try:
            payload = json.loads(raw or b"{}")
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            self._json(400, {"error": f"the request is not valid JSON: {exc}", "field": None})
            return
        except RecursionError:
            self._json(400, {"error": "the request is nested too deeply", "field": None})
            return
        try:
            client = self.headers.get("X-Ntrailer-Client", "")
            if fn is simulate_payload:
                self._json(200, self.server.run_latest(client, payload, self._client_gone))
            elif isinstance(fn, str):
                self._json(200, getattr(self.server.drives, fn)(client, payload))
            else:
                self._json(200, fn(payload))
        except NTrailerError as exc:
            self._json(400, {"error": str(exc), "field": _field_of(exc)})
        except Cancelled as exc:
            if not self._client_gone():
                self._json(409, {"error": str(exc), "field": None})
        except RecursionError:
            self._json(400, {"error": "the request is nested too deeply", "field": None})
        except Exception as exc:  # a bug, not bad input: say so, keep serving
            self._json(500, {"error": f"internal error: {type(exc).__name__}: {exc}", "field": None})


class ExplorerServer(ThreadingHTTPServer):
    """The threading server with a cap on concurrent requests and one current run per page."""

    daemon_threads = True
    verbose = False

    def __init__(self, address, handler, *, token: str):
        super().__init__(address, handler)
        from .drive import DriveSessions

        self.token = token
        self.drives = DriveSessions()  #: one live drive per page (the drive mode)
        self.slots = threading.BoundedSemaphore(MAX_CONNECTIONS)
        self._runs: dict[str, int] = {}
        self._lock = threading.Lock()
        self.active: dict[str, int] = {}  #: simulations running now, per page
        self.cancelled = 0  #: simulations stopped early (client gone, replaced, over time)
        self.busy = 0  #: requests being served now
        self.changed = threading.Condition(self._lock)  #: notified whenever the counters above change

    def wait_for(self, predicate: Callable[[], bool], timeout: float) -> bool:
        """Wait until ``predicate()`` (read under the server's lock) holds, or ``timeout`` passes."""
        with self.changed:
            return self.changed.wait_for(predicate, timeout)

    def _count(self, field: str, client: str | None = None, delta: int = 1) -> None:
        with self.changed:
            if client is None:
                setattr(self, field, getattr(self, field) + delta)
            else:
                self.active[client] = self.active.get(client, 0) + delta
            self.changed.notify_all()

    @property
    def url(self) -> str:
        host, port = self.server_address[:2]
        return f"http://{host}:{port}/?token={self.token}"

    def handle_error(self, request, client_address):
        """A client that went away or stalled is not an error of ours; anything else is printed."""
        import sys

        exc = sys.exc_info()[1]
        if isinstance(exc, (ConnectionError, TimeoutError, socket.timeout)) and not self.verbose:
            return
        super().handle_error(request, client_address)

    def process_request(self, request, client_address):
        if not self.slots.acquire(blocking=False):
            try:
                request.sendall(b"HTTP/1.0 503 Service Unavailable\r\nContent-Length: 0\r\n\r\n")
            except OSError:
                pass
            self.shutdown_request(request)
            return
        self._count("busy")
        # the slot belongs to whoever takes ``claim`` first: the request's thread once it runs, or this
        # thread if starting it fails (a signal can land inside Thread.start, after the thread began:
        # releasing the slot twice then raised ValueError, which the server swallowed with the signal)
        claim = threading.Lock()

        def run():
            if claim.acquire(blocking=False):
                self.process_request_thread(request, client_address)

        try:
            threading.Thread(target=run, daemon=self.daemon_threads).start()
        except BaseException:
            if claim.acquire(blocking=False):
                self._count("busy", delta=-1)
                self.slots.release()
                self.shutdown_request(request)
            raise

    def process_request_thread(self, request, client_address):
        try:
            super().process_request_thread(request, client_address)
        finally:
            self._count("busy", delta=-1)
            self.slots.release()

    def run_latest(self, client: str, payload: Any, gone: Callable[[], bool]) -> dict[str, Any]:
        """Simulate for ``client``; a newer request of the same client cancels this one."""
        with self._lock:
            ticket = self._runs.get(client, 0) + 1
            self._runs[client] = ticket
        state = {"running": False}

        def started() -> None:  # the first progress report: the run is integrating
            if not state["running"]:
                state["running"] = True
                self._count("active", client)

        try:
            return simulate_payload(payload, cancelled=lambda: gone() or self._runs.get(client) != ticket,
                                    started=started)
        except Cancelled:
            self._count("cancelled")
            raise
        finally:
            if state["running"]:
                self._count("active", client, -1)


def serve(port: int = 0, host: str = "127.0.0.1", *, background: bool = False, verbose: bool = False,
          token: str | None = None) -> ExplorerServer:
    """Start the explorer on ``host:port`` (port 0: any free one). Returns the server (its ``url``
    carries the per-launch token); with ``background=True`` it runs in a daemon thread, else call
    ``server.serve_forever()``."""
    if host not in ("127.0.0.1", "localhost", "::1"):
        raise NTrailerError(f"`host` must be a loopback address (the explorer is local); got {host!r}", field="host",
                            value=host)
    httpd = ExplorerServer((host, port), Handler, token=token or secrets.token_urlsafe(24))
    httpd.verbose = verbose
    if background:
        threading.Thread(target=httpd.serve_forever, daemon=True).start()
    return httpd
