"""The browser explorer: a local web server over the public API; the page only draws.

``serve(port)`` binds 127.0.0.1 and answers

* ``GET /`` — the page (``static/index.html``, ``static/app.js``);
* ``POST /api/simulate`` — ``{"vehicle": {...}, "initial": {...}, "run": {...}}``, the same tables
  as a scenario file (``alpha`` may be text such as ``"0.1, pi/4"``); returns the run's summary and
  its samples (at most :data:`MAX_FRAMES` of them, picked evenly);
* ``POST /api/equilibria`` — ``{"vehicle": {...}, "energy": E}``;
* ``POST /api/circles`` — ``{"vehicle": {...}, "u0": U, "omega0": W}``.

Bad input answers 400 with ``{"error": message, "field": name}``: the CLI's own message, and the
field it names so the page can show it next to that field.
"""

from __future__ import annotations

import json
import re
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import Any

import numpy as np

from ..errors import NTrailerError

__all__ = ["serve", "simulate_payload", "MAX_FRAMES"]

#: Samples sent to the page per run.
MAX_FRAMES = 600
MAX_BODY = 1 << 20


def _field_of(message: str) -> str | None:
    m = re.search(r"`([A-Za-z_][A-Za-z_0-9]*)", message)
    return m.group(1) if m else None


def _scenario(payload: dict[str, Any]):
    from ..inputs import parse_floats
    from ..scenario import build_scenario, scenario_tables

    if not isinstance(payload, dict):
        raise NTrailerError("the request must be a JSON object with tables vehicle, initial, run")
    tables = scenario_tables(payload, where="the request")
    alpha = tables["initial"].get("alpha")
    if isinstance(alpha, str):
        tables["initial"]["alpha"] = parse_floats("alpha", alpha)
    return build_scenario(tables)


def simulate_payload(payload: dict[str, Any]) -> dict[str, Any]:
    """Run a simulation for the page: summary plus evenly picked samples (the public API only)."""
    from ..simulation import simulate, summary

    s = _scenario(payload)
    traj = simulate(s.vehicle, s.state, s.t_final, dt=s.dt, engine=s.engine, tol=s.tol)
    idx = np.unique(np.linspace(0, traj.sizes["time"] - 1, min(MAX_FRAMES, traj.sizes["time"])).astype(int))
    t = traj.isel(time=idx)
    E = traj.energy.values
    rel = (t.energy.values - E[0]) / (abs(E[0]) if E[0] else 1.0)
    return {
        "summary": summary(traj),
        "vehicle": s.vehicle.to_dict(),
        "time": t.time.values.tolist(),
        "u": t.u.values.tolist(),
        "omega": t.omega.values.tolist(),
        "alpha": t.alpha.values.tolist(),
        "heading": t.heading.values.tolist(),
        "axle_x": t.axle_x.values.tolist(),
        "axle_y": t.axle_y.values.tolist(),
        "energy_error": rel.tolist(),
    }


def _vehicle(payload: dict[str, Any]):
    from ..inputs import check_keys
    from ..scenario import VEHICLE_KEYS, build_vehicle

    if not isinstance(payload, dict):
        raise NTrailerError("the request must be a JSON object")
    return build_vehicle({"vehicle": check_keys("vehicle", payload.get("vehicle", {}), VEHICLE_KEYS)})


def _number(payload: dict[str, Any], key: str) -> float:
    v = payload.get(key)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise NTrailerError(f"`{key}` must be a real number; got {v!r}")
    return float(v)


def equilibria_payload(payload: dict[str, Any]) -> dict[str, Any]:
    from ..analysis.equilibria import equilibria

    v = _vehicle(payload)
    E = _number(payload, "energy")
    return {"energy": E, "equilibria": [e.to_dict() for e in equilibria(v, E, physical_only=v.n > 6)]}


def circles_payload(payload: dict[str, Any]) -> dict[str, Any]:
    from ..analysis.circles import circles

    v = _vehicle(payload)
    return circles(v, _number(payload, "u0"), _number(payload, "omega0"), physical_only=v.n > 6).to_dict()


ROUTES = {"/api/simulate": simulate_payload, "/api/equilibria": equilibria_payload, "/api/circles": circles_payload}
STATIC = {"/": ("index.html", "text/html; charset=utf-8"), "/app.js": ("app.js", "text/javascript; charset=utf-8")}


class Handler(BaseHTTPRequestHandler):
    server_version = "ntrailer-explorer"

    def log_message(self, fmt, *args):  # quiet by default
        if getattr(self.server, "verbose", False):
            super().log_message(fmt, *args)

    def _send(self, code: int, body: bytes, ctype: str) -> None:
        self.send_response(code)
        self.send_header("Content-Type", ctype)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.wfile.write(body)

    def _json(self, code: int, obj: Any) -> None:
        self._send(code, json.dumps(obj, allow_nan=False, default=float).encode(), "application/json")

    def do_GET(self) -> None:  # noqa: N802
        path = self.path.split("?")[0]
        if path not in STATIC:
            self._json(404, {"error": f"no page {path!r}", "field": None})
            return
        name, ctype = STATIC[path]
        self._send(200, resources.files(__package__).joinpath("static", name).read_bytes(), ctype)

    def do_POST(self) -> None:  # noqa: N802
        fn = ROUTES.get(self.path)
        if fn is None:
            self._json(404, {"error": f"no endpoint {self.path!r}", "field": None})
            return
        try:
            length = int(self.headers.get("Content-Length", "0"))
            if length > MAX_BODY:
                raise NTrailerError(f"request body of {length} bytes is larger than {MAX_BODY}")
            payload = json.loads(self.rfile.read(length) or b"{}")
            self._json(200, fn(payload))
        except json.JSONDecodeError as exc:
            self._json(400, {"error": f"the request is not valid JSON: {exc}", "field": None})
        except NTrailerError as exc:
            self._json(400, {"error": str(exc), "field": _field_of(str(exc))})
        except Exception as exc:  # a bug, not bad input: say so, keep serving
            self._json(500, {"error": f"internal error: {type(exc).__name__}: {exc}", "field": None})


def serve(port: int = 0, host: str = "127.0.0.1", *, background: bool = False, verbose: bool = False):
    """Start the explorer on ``host:port`` (port 0: any free one). Returns the server; with
    ``background=True`` it runs in a daemon thread, else call ``server.serve_forever()``."""
    if host not in ("127.0.0.1", "localhost", "::1"):
        raise NTrailerError(f"`host` must be a loopback address (the explorer is local); got {host!r}")
    httpd = ThreadingHTTPServer((host, port), Handler)
    httpd.verbose = verbose
    httpd.daemon_threads = True
    if background:
        threading.Thread(target=httpd.serve_forever, daemon=True).start()
    return httpd
