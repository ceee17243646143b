"""No request gets a 5xx: every field of every endpoint, fuzzed with extreme numbers, huge integers and wrong
types (hypothesis). Each answer is a 2xx or a 4xx that names what is wrong."""

import copy
import http.client
import json

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ntrailer import explorer
from ntrailer.explorer import api, serve

BASES = {
    "/api/simulate": {"vehicle": {"n": 2, "M": 1.0, "J0": 0.5, "a": 0.3, "m": 1.0, "J": 0.2, "ell": 1.0},
                      "initial": {"u": 1.0, "omega": 0.3, "alpha": [0.1, 0.2], "x": 0.0, "y": 0.0, "theta": 0.0},
                      "run": {"t_final": 0.5, "dt": 0.05, "tol": 1e-10},
                      "inputs": {"force": 0.1, "torque": 0.0, "axle_drag": 0.01, "axle_force": 0.0}},
    "/api/vehicle": {"vehicle": {"n": 2, "M": 1.0, "J0": 0.5, "a": 0.3, "m": 1.0, "J": 0.2, "ell": 1.0}},
    "/api/equilibria": {"vehicle": {"n": 2}, "energy": 1.0},
    "/api/circles": {"vehicle": {"n": 2, "a": 0.0}, "u0": 1.0, "omega0": 0.3},
    "/api/plan": {"vehicle": {"n": 1, "a": 0.0}, "maneuver": "lane-change", "width": 3.0, "length": 30.0,
                  "speed": 1.5, "inputs": {"axle_drag": 0.1}},
    "/api/plan/optimal": {"vehicle": {"n": 1, "a": 0.0}, "scene": "loading-dock", "goal": [0.514, 0.0, 0.0]},
    "/api/drive/start": {"vehicle": {"n": 1}, "inputs": {"axle_drag": 0.1}},
    "/api/drive/step": {"force": 1.0, "torque": 0.1},
}


def fields(obj, prefix=()):
    """Every leaf's path in a payload (list entries included)."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from fields(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from fields(v, prefix + (i,))
        yield prefix
    else:
        yield prefix


FIELDS = [(path, f) for path, base in BASES.items() for f in fields(base)]
EXTREME = st.sampled_from([0.0, -0.0, 5e-324, 1e-320, 1e-300, -1e-300, 1e-20, 1e20, 1e300, -1e300, 1.7e308,
                           float("inf"), float("-inf"), float("nan"), 0, -1, 2**63, 10**400, True, None, "", "x",
                           "1e999", [], {}, [1.0] * 200, {"a": 1}, -7])


@pytest.fixture(scope="module")
def httpd():
    saved, timeout = dict(api.LIMITS), explorer.Handler.timeout
    api.LIMITS["wall_s"] = 5.0  # the same limit, shorter, so that a slow run ends the example quickly (409)
    explorer.Handler.timeout = 5.0
    srv = serve(0, background=True)
    yield srv
    srv.shutdown()
    srv.server_close()
    api.LIMITS.update(saved)
    explorer.Handler.timeout = timeout


def post(srv, path, raw: bytes, client="fuzz"):
    port = srv.server_address[1]
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=120)
    try:
        conn.request("POST", path, body=raw, headers={"Host": f"127.0.0.1:{port}", "Content-Type": "application/json",
                                                       "X-Ntrailer-Token": srv.token, "X-Ntrailer-Client": client})
        r = conn.getresponse()
        return r.status, r.read()
    finally:
        conn.close()


def put(payload, path, value):
    obj = payload
    for k in path[:-1]:
        obj = obj[k]
    obj[path[-1]] = value


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.sampled_from(FIELDS), EXTREME)
def test_no_field_of_any_endpoint_gives_a_server_error(httpd, target, value):
    path, field = target
    payload = copy.deepcopy(BASES[path])
    if field:
        put(payload, field, value)
    else:
        payload = value
    if path == "/api/drive/step":
        assert post(httpd, "/api/drive/start", json.dumps(BASES["/api/drive/start"]).encode())[0] == 200
    status, body = post(httpd, path, json.dumps(payload).encode())
    assert status < 500, (path, field, value, body[:300])
    if status >= 400:
        assert json.loads(body)["error"], body


def test_a_5000_digit_integer_is_answered_400(httpd):
    raw = b'{"vehicle": {"n": ' + b"9" * 5000 + b"}}"
    status, body = post(httpd, "/api/simulate", raw)
    assert status == 400 and b"too long" in body


def test_a_plan_for_a_long_convoy_is_refused_by_the_explorer_limit(httpd):
    status, body = post(httpd, "/api/plan", json.dumps({"vehicle": {"n": 25, "a": 0.0}}).encode())
    assert status == 400 and json.loads(body)["field"] == "n"


def test_a_plan_field_the_maneuver_does_not_take_is_refused_not_ignored(httpd):
    status, body = post(httpd, "/api/plan", json.dumps({"vehicle": {"n": 1, "a": 0.0}, "maneuver": "lane-change",
                                                        "radius": 4.0}).encode())
    assert status == 400 and json.loads(body)["field"] == "radius"
    status, body = post(httpd, "/api/plan", json.dumps({"vehicle": {"n": 1}, "maneuver": ["u-turn"]}).encode())
    assert status == 400 and json.loads(body)["field"] == "maneuver"


def test_explorer_messages_name_the_limit_and_do_not_echo_huge_values(httpd):
    status, body = post(httpd, "/api/simulate", json.dumps({"vehicle": {"n": 1000000}}).encode())
    assert status == 400 and b"limit of 100 trailers" in body
    status, body = post(httpd, "/api/simulate", json.dumps({"vehicle": {"n": 2},
                                                            "initial": {"alpha": [0.0] * 200_000}}).encode())
    assert status == 400 and len(body) < 1000
    status, body = post(httpd, "/api/simulate", json.dumps({"vehicle": 5}).encode())
    assert status == 400 and b"JSON object" in body


def test_an_unknown_key_is_refused_not_ignored(httpd):
    for path, payload in (("/api/equilibria", {"vehicle": {"n": 1}, "energy": 1.0, "enrgy": 2.0}),
                          ("/api/circles", {"vehicle": {"n": 1, "a": 0.0}, "u0": 1.0, "omega0": 0.3, "x": 1})):
        status, body = post(httpd, path, json.dumps(payload).encode())
        assert status == 400 and b"unknown" in body.lower(), body
