"""The explorer is a server: only its own page may drive it, within limits, and nothing holds it.

Every wait here is for an observable event (a response, a closed socket, or the server's counters,
through its condition variable ``wait_for``), with a generous ceiling; none sleeps and polls.
"""

import http.client
import json
import socket
import threading
import time

import pytest

from ntrailer import explorer
from ntrailer.explorer import LIMITS, serve


@pytest.fixture
def httpd(monkeypatch):
    monkeypatch.setattr(explorer.Handler, "timeout", 1.0)  # short socket timeouts, so the tests are quick
    srv = serve(0, background=True)
    yield srv
    srv.shutdown()
    srv.server_close()


def request(srv, method, path, body=None, headers=None, *, token=True, raw=None):
    """One request; returns (status, JSON body or None)."""
    port = srv.server_address[1]
    h = {"Host": f"127.0.0.1:{port}"}
    if body is not None:
        h["Content-Type"] = "application/json"
    if token:
        h["X-Ntrailer-Token"] = srv.token
    h.update(headers or {})
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
    try:
        conn.putrequest(method, path, skip_host=True, skip_accept_encoding=True)
        data = raw if raw is not None else (None if body is None else json.dumps(body).encode())
        if data is not None and "Content-Length" not in h:
            h["Content-Length"] = str(len(data))
        for k, v in h.items():
            conn.putheader(k, v)
        conn.endheaders(data)
        r = conn.getresponse()
        text = r.read()
        is_json = r.getheader("Content-Type", "").startswith("application/json")
        return r.status, (json.loads(text) if text and is_json else text)
    finally:
        conn.close()


SIM = {"vehicle": {"n": 1}, "run": {"t_final": 1.0}}


def test_a_plain_request_with_the_token_is_served(httpd):
    status, out = request(httpd, "POST", "/api/simulate", SIM)
    assert status == 200 and out["summary"]["n"] == 1


@pytest.mark.parametrize("headers,token,status", [
    ({"Host": "evil.example"}, True, 403),
    ({"Host": "evil.example:80"}, True, 403),
    ({"Origin": "http://evil.example"}, True, 403),
    ({}, False, 403),
    ({"X-Ntrailer-Token": "guess"}, False, 403),
    ({"Content-Type": "text/plain"}, True, 415),
    ({"Content-Type": "application/x-www-form-urlencoded"}, True, 415),
])
def test_cross_site_and_rebinding_requests_are_refused(httpd, headers, token, status):
    code, out = request(httpd, "POST", "/api/simulate", SIM, headers, token=token)
    assert code == status and out["error"]


def test_same_origin_is_allowed_and_the_page_needs_no_token(httpd):
    port = httpd.server_address[1]
    code, _ = request(httpd, "POST", "/api/simulate", SIM, {"Origin": f"http://127.0.0.1:{port}"})
    assert code == 200
    assert request(httpd, "GET", "/", token=False)[0] == 200
    assert request(httpd, "GET", "/", headers={"Host": "evil.example"}, token=False)[0] == 403


@pytest.mark.parametrize("payload,field,needle", [
    ({"vehicle": {"n": 100000}}, "n", f"limit of {LIMITS['n']}"),
    ({"run": {"t_final": 1e3, "dt": 0.01}}, "dt", f"limit of {LIMITS['samples']:,}"),
    ({"initial": {"alpha": "pi/0, 0, 0"}}, "alpha", "pi/0"),
])
def test_over_limit_and_bad_values_are_400_with_the_reason(httpd, payload, field, needle):
    code, out = request(httpd, "POST", "/api/simulate", payload)
    assert code == 400 and out["field"] == field and needle in out["error"]


@pytest.mark.parametrize("raw,length,status", [
    (b"[" * 100000 + b"]" * 100000, None, 400),  # nested beyond the parser's recursion limit
    (b"{}", "abc", 400),
    (b"{}", "-1", 400),
    (b"{not json", None, 400),
])
def test_malformed_requests_are_400(httpd, raw, length, status):
    headers = {"Content-Type": "application/json", **({} if length is None else {"Content-Length": length})}
    code, out = request(httpd, "POST", "/api/simulate", headers=headers, raw=raw)
    assert code == status, out
    assert out and "error" in out


def _open(srv):
    s = socket.create_connection(("127.0.0.1", srv.server_address[1]), timeout=30)
    return s


@pytest.mark.parametrize("data", [
    b"POST /api/simulate HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\nContent-Length: 100\r\n\r\n{",
    b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\n",  # headers never finished
])
def test_a_stalled_client_is_disconnected(httpd, data):
    s = _open(httpd)
    s.sendall(data)
    t0 = time.monotonic()
    got = b""
    while True:  # the server closes the connection after its socket timeout (1 s here)
        chunk = s.recv(4096)
        if not chunk:
            break
        got += chunk
    assert time.monotonic() - t0 < 30
    s.close()


def test_connections_that_drip_their_headers_hold_no_slot(httpd, monkeypatch):
    # slowloris: as many connections as there are slots, each with headers that never end, no longer lock out a
    # real request (a slot is taken once the headers are complete)
    monkeypatch.setattr(explorer.Handler, "timeout", 60.0)
    idle = [_open(httpd) for _ in range(explorer.MAX_CONNECTIONS)]
    for s in idle:
        s.sendall(b"GET / HTTP/1.1\r\nX-Drip: a")
    assert httpd.wait_for(lambda: httpd.open == explorer.MAX_CONNECTIONS, 30)  # each has its thread, reading
    assert httpd.busy == 0
    code, _ = request(httpd, "POST", "/api/simulate", SIM)
    assert code == 200
    for s in idle:
        s.close()


def test_requests_beyond_the_slots_are_answered_503_after_their_body_is_read(httpd, monkeypatch):
    monkeypatch.setattr(explorer.Handler, "timeout", 60.0)  # the holders wait for bodies that never come
    port = httpd.server_address[1]
    head = (b"POST /api/simulate HTTP/1.1\r\nHost: 127.0.0.1:%d\r\nContent-Type: application/json\r\n"
            b"X-Ntrailer-Token: %s\r\nContent-Length: %d\r\n\r\n")
    holders = [_open(httpd) for _ in range(explorer.MAX_CONNECTIONS)]
    for s in holders:
        s.sendall(head % (port, httpd.token.encode(), 100))  # headers complete: each takes a slot
    assert httpd.wait_for(lambda: httpd.busy == explorer.MAX_CONNECTIONS, 30)
    body = json.dumps(SIM).encode() + b" " * 200_000  # a large body, sent whole: read before the answer
    extra = _open(httpd)
    extra.settimeout(30)
    extra.sendall(head % (port, httpd.token.encode(), len(body)) + body)
    got = b""
    while b"\r\n\r\n" not in got or not got.rstrip().endswith(b"}"):
        chunk = extra.recv(65536)
        if not chunk:
            break
        got += chunk
    assert got.startswith(b"HTTP/1.0 503") or got.startswith(b"HTTP/1.1 503"), got[:80]
    assert b"is serving 8 requests" in got
    for s in holders + [extra]:
        s.close()


def test_open_connections_are_capped(httpd, monkeypatch):
    monkeypatch.setattr(explorer.Handler, "timeout", 60.0)
    idle = [_open(httpd) for _ in range(explorer.MAX_OPEN)]
    for s in idle:
        s.sendall(b"GET / HTTP/1.1\r\n")
    assert httpd.wait_for(lambda: httpd.open == explorer.MAX_OPEN, 30)
    extra = _open(httpd)
    extra.sendall(b"GET / HTTP/1.1\r\nHost: 127.0.0.1:%d\r\n\r\n" % httpd.server_address[1])
    assert extra.recv(4096).startswith(b"HTTP/1.0 503")
    for s in idle + [extra]:
        s.close()


def _long_run(client=""):
    return {"vehicle": {"n": 1}, "run": {"t_final": 1e9}}, {"X-Ntrailer-Client": client}


def test_a_run_past_the_wall_time_limit_is_stopped(httpd, monkeypatch):
    monkeypatch.setitem(LIMITS, "wall_s", 0.5)
    t0 = time.monotonic()
    payload, headers = _long_run()
    code, out = request(httpd, "POST", "/api/simulate", payload, headers)
    assert code == 409 and "limit of 0.5 s" in out["error"]
    assert time.monotonic() - t0 < 30


def test_a_newer_run_of_the_same_page_cancels_the_older(httpd):
    payload, headers = _long_run("page-1")
    result = {}
    t = threading.Thread(target=lambda: result.update(old=request(httpd, "POST", "/api/simulate", payload, headers)))
    t.start()
    assert httpd.wait_for(lambda: httpd.active.get("page-1", 0) == 1, 60)  # the old run is integrating
    code, _ = request(httpd, "POST", "/api/simulate", SIM, {"X-Ntrailer-Client": "page-1"})
    t.join(timeout=60)
    assert code == 200 and result["old"][0] == 409 and "cancelled" in result["old"][1]["error"]


def test_a_run_stops_when_its_client_disconnects(httpd):
    payload, _ = _long_run()
    body = json.dumps(payload).encode()
    s = _open(httpd)
    s.sendall(b"POST /api/simulate HTTP/1.1\r\nHost: 127.0.0.1:%d\r\nContent-Type: application/json\r\n"
              b"X-Ntrailer-Token: %s\r\nContent-Length: %d\r\n\r\n%s"
              % (httpd.server_address[1], httpd.token.encode(), len(body), body))
    assert httpd.wait_for(lambda: httpd.active.get("", 0) == 1, 60)  # integrating
    s.close()
    assert httpd.wait_for(lambda: httpd.cancelled == 1 and httpd.active.get("", 0) == 0, 60)


@pytest.mark.parametrize("after_start", [True, False], ids=["after the thread began", "before it began"])
def test_a_signal_inside_thread_start_reaches_the_server_loop(monkeypatch, after_start):
    """Ctrl-C or SIGTERM landing inside ``Thread.start`` while a request is handed to its thread: the
    interrupt leaves ``process_request`` as it is (the loop then stops), and the connection's place is
    released exactly once, by whichever side holds it. It once came out as "Semaphore released too many
    times", which the server loop swallowed: SIGTERM then left the explorer running."""
    srv = explorer.ExplorerServer(("127.0.0.1", 0), explorer.Handler, token="t")
    a, b = socket.socketpair()
    real_start = threading.Thread.start

    def start(self):
        if after_start:  # the thread runs and finishes (the client closed at once); then the signal lands
            real_start(self)
            b.close()
            self.join()
        raise KeyboardInterrupt

    monkeypatch.setattr(threading.Thread, "start", start)
    try:
        with pytest.raises(KeyboardInterrupt):
            srv.process_request(a, ("127.0.0.1", 1))
        monkeypatch.setattr(threading.Thread, "start", real_start)
        assert srv.open == 0 and srv.busy == 0
        taken = [srv.connections.acquire(blocking=False) for _ in range(explorer.MAX_OPEN + 1)]
        assert taken.count(True) == explorer.MAX_OPEN  # every place back, none twice
    finally:
        a.close()
        b.close()
        srv.server_close()


def test_a_request_that_drips_is_cut_at_its_deadline(httpd, monkeypatch):
    """Slowloris: a byte now and then resets a per-read timeout, not the deadline for the whole request."""
    import select

    monkeypatch.setattr(explorer.Handler, "timeout", 60.0)
    monkeypatch.setattr(explorer, "REQUEST_DEADLINE_S", 1.0)
    s = _open(httpd)
    s.settimeout(30)
    closed, t0 = False, time.monotonic()
    request = b"GET / HTTP/1.1\r\nX-Drip: " + b"a" * 10_000
    i = 0
    while not closed and time.monotonic() - t0 < 30 and i < len(request):
        try:
            s.sendall(request[i : i + 1])
        except OSError:  # the server has closed its end
            closed = True
            break
        i += 1
        ready, _, _ = select.select([s], [], [], 0.05)  # the pace of the drip; a readable socket is the close
        if ready:
            closed = s.recv(4096) == b"" or True
    assert closed, "the dripping request was never cut"
    s.close()


def test_a_content_length_of_five_thousand_digits_is_413(httpd):
    # int() of it raised in the handler: the connection closed with no answer and a traceback in the server's log
    status, out = request(httpd, "POST", "/api/simulate", raw=b"{}",
                          headers={"Content-Length": "9" * 5000, "Content-Type": "application/json"})
    assert status == 413 and "larger than" in out["error"]
    assert request(httpd, "POST", "/api/simulate", body={"vehicle": {"n": 1}, "run": {"t_final": 0.5}})[0] == 200


@pytest.mark.parametrize("method", ["PUT", "DELETE", "HEAD", "OPTIONS", "PATCH"])
def test_methods_the_server_has_no_use_for_are_405(httpd, method):
    status, out = request(httpd, method, "/api/simulate")
    assert status == 405
    if method != "HEAD":
        assert "not allowed" in out["error"]


def test_hopeless_requests_end_by_their_step_budget_not_their_wall_time(httpd):
    # the report: /api/drive/step with a torque of 2**63 held a thread 18 s, /api/simulate with force 1e20 ran its whole
    # 30 s and answered 409; both now end by the integrator's step budget, answered 400 with what to change
    code, out = request(httpd, "POST", "/api/simulate", {"vehicle": {"n": 1}, "run": {"t_final": 2.0},
                                                        "inputs": {"force": 1e20}})
    assert code == 400 and "budget" in out["error"] and "too large" in out["error"]
    assert request(httpd, "POST", "/api/drive/start", {"vehicle": {"n": 1}})[0] == 200
    code, out = request(httpd, "POST", "/api/drive/step", {"torque": 2**63, "force": 0.0})
    assert code == 400 and "budget" in out["error"]
