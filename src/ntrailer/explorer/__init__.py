"""The browser explorer: a local web server over the public API; the page only draws.

``serve(port)`` binds 127.0.0.1 and answers

* ``GET /`` — the page (``static/index.html``, ``static/app.js``, and plotly.js from the plotly package);
* ``POST /api/simulate`` — ``{"vehicle": {...}, "initial": {...}, "run": {...}, "inputs": {...}}``, the
  same tables as a scenario file (``alpha`` may be text such as ``"0.1, pi/4"``; the vehicle in the
  source's form or per body; ``inputs`` without ``schedule``, which would name a file on this
  machine); returns the run's summary and its samples (at most :data:`MAX_FRAMES` of them, picked
  evenly); a bad request's answer also lists every bad field (``"errors"``);
* ``POST /api/vehicle`` — ``{"vehicle": {...}}``: the vehicle validated and its bodies (the page draws it at rest);
* ``POST /api/equilibria`` — ``{"vehicle": {...}, "energy": E}``;
* ``POST /api/circles`` — ``{"vehicle": {...}, "u0": U, "omega0": W}``;
* ``POST /api/drive/start``, ``/api/drive/step``, ``/api/plan``, ``/api/plan/optimal`` — the drive and plan modes
  (:mod:`ntrailer.explorer.sessions`).

Bad input answers 400 with ``{"error": message, "field": name}``: the library's own message, and
the field it names so the page can show it next to that field.

A local server is still a server. Every API request must carry the per-launch token (the page reads
it from the URL the command prints and sends it as ``X-Ntrailer-Token``); every request a ``Host`` of 127.0.0.1 / localhost with the server's
port and, when it has one, a same-origin ``Origin``; API bodies must be ``application/json``
(so no other web page can make the server work, and DNS rebinding cannot read it). Each
simulation is bounded by :data:`LIMITS` (``n``, saved samples, wall time), and is cancelled when
its client disconnects or the same page starts a new run. Sockets time out after
:data:`SOCKET_TIMEOUT_S` (a whole request must arrive within :data:`REQUEST_DEADLINE_S`); at most
:data:`MAX_OPEN` connections are read at once, and a request takes one of the :data:`MAX_CONNECTIONS` slots only
once its headers are complete (a client that drips its headers holds no slot), or is answered 503 after its body
(bounded) has been read.

What goes where: :mod:`ntrailer.explorer.api` holds one function per endpoint (a new endpoint is one
function there and one entry in ``ROUTES`` here), :mod:`ntrailer.explorer.sessions` the live drives and the
plan page, ``static/`` the page; this module is the server.
"""

from __future__ import annotations

import hmac
import json
import secrets
import select
import socket
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import Any, Callable
from urllib.parse import urlsplit

from ..errors import NTrailerError
from .api import (LIMITS, MAX_FRAMES, Busy, Cancelled, circles_payload, equilibria_payload, every_error, field_of,
                  limits_text, simulate_payload, vehicle_bodies_payload, vehicle_payload)
from .sessions import DriveSessions, optimal_payload, plan_payload

__all__ = ["serve", "simulate_payload", "vehicle_payload", "MAX_FRAMES", "LIMITS", "Cancelled"]

MAX_BODY = 1 << 20
SOCKET_TIMEOUT_S = 10.0
#: A whole request (request line, headers and body) must arrive within this many seconds, however it drips.
REQUEST_DEADLINE_S = 20.0
MAX_CONNECTIONS = 8
#: Connections read at once (each until its request's headers are complete, or its deadline).
MAX_OPEN = 64


def _plan(payload: dict[str, Any]) -> dict[str, Any]:
    return plan_payload(payload)


ROUTES = {"/api/simulate": simulate_payload, "/api/vehicle": vehicle_bodies_payload,
          "/api/equilibria": equilibria_payload, "/api/circles": circles_payload,
          "/api/plan": _plan, "/api/plan/optimal": optimal_payload}
#: routes answered by the page's own drive (``ExplorerServer.drives``), by method name
DRIVE_ROUTES = {"/api/drive/start": "start", "/api/drive/step": "step"}
#: the page's files: path -> (package, file inside it, content type); the plots are drawn by plotly.js, served from the
#: plotly package's own copy (a pinned dependency), so the page works offline
STATIC = {"/": (__package__, "static/index.html", "text/html; charset=utf-8"),
          "/app.js": (__package__, "static/app.js", "text/javascript; charset=utf-8"),
          "/plotly.min.js": ("plotly", "package_data/plotly.min.js", "text/javascript; charset=utf-8")}


class Handler(BaseHTTPRequestHandler):
    server_version = "ntrailer-explorer"
    timeout = SOCKET_TIMEOUT_S  # a short body or unfinished headers cannot hold a thread forever

    def handle_one_request(self) -> None:
        # the whole request must arrive within REQUEST_DEADLINE_S: a client dripping a byte at a time resets the
        # per-read timeout, not this watchdog, which closes the connection (each request of a kept-alive
        # connection has its own); it is stopped once the request has been read
        self._watch = threading.Timer(REQUEST_DEADLINE_S, self._cut)
        self._watch.daemon = True
        self._watch.start()
        self._slot = False
        try:
            super().handle_one_request()
        finally:
            self._watch.cancel()
            if self._slot:
                self._slot = False
                self.server.give_slot()

    def parse_request(self) -> bool:
        """The request line and headers have arrived: take a slot (or answer 503, its body read first)."""
        if not super().parse_request():
            return False
        if not self.server.take_slot():
            self._drain()
            self.close_connection = True
            self._json(503, {"error": f"the explorer is serving {MAX_CONNECTIONS} requests; try again in a moment",
                             "field": None})
            return False
        self._slot = True
        return True

    def _drain(self) -> None:
        """Read a refused request's body (at most MAX_BODY bytes, within the deadline), so that its client reads the
        answer instead of a reset connection."""
        try:
            length = int(self.headers.get("Content-Length") or 0)
        except ValueError:
            return
        left = min(max(length, 0), MAX_BODY)
        try:
            while left > 0:
                chunk = self.rfile.read(min(left, 65536))
                if not chunk:
                    break
                left -= len(chunk)
        except OSError:
            pass

    def _cut(self) -> None:
        self.close_connection = True
        try:
            self.connection.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass

    def _arrived(self) -> None:
        """The request has been read whole: the deadline no longer applies (a run may take its own limit)."""
        self._watch.cancel()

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

    def _not_allowed(self) -> None:
        """405 for the methods this server has no use for (it answers GET and POST)."""
        self._arrived()
        self.close_connection = True
        body = json.dumps({"error": f"method {self.command} is not allowed: GET a page, POST to the API",
                           "field": None}).encode()
        self.send_response(405)
        self.send_header("Allow", "GET, POST")
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(0 if self.command == "HEAD" else len(body)))
        self.end_headers()
        if self.command != "HEAD":
            self.wfile.write(body)

    do_PUT = do_DELETE = do_PATCH = do_OPTIONS = do_HEAD = _not_allowed  # noqa: N815

    def do_GET(self) -> None:  # noqa: N802
        self._arrived()
        url = urlsplit(self.path)
        if not self._trusted(None, need_token=False):  # the static page holds no secret; the API needs the token
            return
        if url.path not in STATIC:
            self._json(404, {"error": f"no page {url.path!r}", "field": None})
            return
        package, name, ctype = STATIC[url.path]
        body = resources.files(package).joinpath(name).read_bytes()
        if url.path == "/":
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
            self._refuse(400, f"Content-Length must be a number of bytes >= 0; got {text[:40] if text else text!r}")
            return
        if len(text) > len(str(MAX_BODY)):  # too many digits to be within the bound (and int() of 5,000 raises)
            self._refuse(413, f"request body of {len(text)} digits of bytes is larger than {MAX_BODY}")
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
        self._arrived()
        try:
            payload = json.loads(raw or b"{}")
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            self._json(400, {"error": f"the request is not valid JSON: {exc}", "field": None})
            return
        except ValueError as exc:  # an integer of more than 4300 digits (Python's int-to-str limit)
            self._json(400, {"error": f"the request holds a number too long to read ({str(exc)[:80]})", "field": None})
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
            answer = {"error": str(exc), "field": field_of(exc)}
            if fn is simulate_payload:  # the page's form: every bad field at once
                answer["errors"] = every_error(payload, exc)
            self._json(400, answer)
        except Cancelled as exc:
            if not self._client_gone():
                self._json(409, {"error": str(exc), "field": None})
        except Busy as exc:
            self._json(503, {"error": str(exc), "field": None})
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

        self.token = token
        self.drives = DriveSessions()  #: one live drive per page (the drive mode)
        self.slots = threading.BoundedSemaphore(MAX_CONNECTIONS)  #: requests served at once (headers complete)
        self.connections = threading.BoundedSemaphore(MAX_OPEN)  #: connections read at once
        self._runs: dict[str, int] = {}
        self._lock = threading.Lock()
        self.active: dict[str, int] = {}  #: simulations running now, per page
        self.cancelled = 0  #: simulations stopped early (client gone, replaced, over time)
        self.busy = 0  #: requests being served now (each holds a slot)
        self.open = 0  #: connections being read or served now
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

    def take_slot(self) -> bool:
        """Take one of the MAX_CONNECTIONS slots for a request whose headers are complete (False: none free)."""
        if not self.slots.acquire(blocking=False):
            return False
        self._count("busy")
        return True

    def give_slot(self) -> None:
        self._count("busy", delta=-1)
        self.slots.release()

    def process_request(self, request, client_address):
        if not self.connections.acquire(blocking=False):
            try:
                request.sendall(b"HTTP/1.0 503 Service Unavailable\r\nContent-Length: 0\r\n\r\n")
            except OSError:
                pass
            self.shutdown_request(request)
            return
        self._count("open")
        # the connection's place belongs to whoever takes ``claim`` first: the request's thread once it runs, or
        # this thread if starting it fails (a signal can land inside Thread.start, after the thread began:
        # releasing it twice then raised ValueError, which the server swallowed with the signal)
        claim = threading.Lock()

        def run():
            if claim.acquire(blocking=False):
                self.process_request_thread(request, client_address)

        try:
            threading.Thread(target=run, daemon=self.daemon_threads).start()
        except BaseException:
            if claim.acquire(blocking=False):
                self._count("open", delta=-1)
                self.connections.release()
                self.shutdown_request(request)
            raise

    def process_request_thread(self, request, client_address):
        try:
            super().process_request_thread(request, client_address)
        finally:
            self._count("open", delta=-1)
            self.connections.release()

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
