"""The nonholonomy recursion against brute-force brackets, spec §9 and the literature."""

import itertools
from fractions import Fraction
import json
import math

import pytest
from typer.testing import CliRunner

from ntrailer import NTrailerError
from ntrailer.verify.brackets import Angle, growth_vector_bruteforce
from ntrailer.analysis.nonholonomy import joint_code, nonholonomy
from ntrailer.cli import app

G1 = (Angle.rational(Fraction(3, 5), Fraction(4, 5)),
      math.atan2(4, 3))
G2 = (Angle.rational(Fraction(5, 13), Fraction(12, 13)),
      math.atan2(12, 5))
Q = {k: (Angle.quarter_pi(k), k * math.pi / 4) for k in range(8)}
CHOICES = [G1, Q[2], Q[6], Q[1], Q[3], Q[5]]


def fib(k):
    a, b = 1, 1
    for _ in range(k - 1):
        a, b = b, a + b
    return a


@pytest.mark.parametrize("n", [1, 2, 3])
def test_recursion_equals_brute_force_brackets_for_every_pattern(n):
    """Every joint at a generic angle, perpendicular (+-pi/2) or at the tangency angles pi/4, 3pi/4, 5pi/4."""
    for combo in itertools.product(CHOICES, repeat=n - 1):
        angles = list(combo) + [G2]
        want = growth_vector_bruteforce(n, [a for a, _ in angles])
        got = nonholonomy(n, [x for _, x in angles])
        assert list(got.growth_vector) == want, (got.code, [x for _, x in angles])


@pytest.mark.slow
@pytest.mark.parametrize("angles", [
    [G1, G2, Q[2], G1],   # B2 perpendicular to B3
    [G1, Q[2], G2, G1],   # B1 perpendicular to B2
    [G1, Q[1], Q[2], G1],  # a tangency in front of a perpendicular joint
])
def test_recursion_equals_brute_force_n4(angles):
    want = growth_vector_bruteforce(4, [a for a, _ in angles])
    assert list(nonholonomy(4, [x for _, x in angles]).growth_vector) == want


@pytest.mark.slow
def test_recursion_equals_brute_force_for_a_chain_of_tangencies():
    """n = 4, alpha_3 = pi/2 (V), alpha_2 = pi/4 (T), tan(alpha_1) = sin(pi/4) (T of the T)."""
    from ntrailer.verify.brackets import SQRT2, SQRT3, P as p, _inv

    a1 = Angle.residues(SQRT2 * _inv(SQRT3) % p, _inv(SQRT3), "atan(sqrt(1/2))")
    want = growth_vector_bruteforce(4, [a1, Q[1][0], Q[2][0], G1[0]], max_length=9)
    got = nonholonomy(4, [math.atan(math.sqrt(0.5)), math.pi / 4, math.pi / 2, G1[1]])
    assert got.code == "TTV" and list(got.growth_vector) == want == [2, 3, 4, 5, 6, 6, 6, 6, 7]


def test_spec_and_literature():
    P = math.pi / 2
    assert nonholonomy(2, [0.3, 0.2]).degree == 4 and nonholonomy(2, [P, 0.2]).degree == 5  # spec §9
    assert nonholonomy(2, [0.3, P]).degree == 4  # the last joint never matters
    for n in range(1, 13):
        assert nonholonomy(n, [0.3] * n).degree == n + 2  # no consecutive bodies perpendicular
        assert list(nonholonomy(n, [0.3] * n).growth_vector) == list(range(2, n + 4))
        assert nonholonomy(n, [P] * n).degree == fib(n + 3)  # each body perpendicular to the previous
    assert nonholonomy(300, [0.3] * 300).degree == 302
    assert nonholonomy(0, []).growth_vector == (2, 3)


def test_singular_set_and_codes():
    P = math.pi / 2
    assert not nonholonomy(4, [0.3, 0.2, 0.1, P]).singular
    assert nonholonomy(4, [0.3, 0.2, P, 0.1]).singular
    assert joint_code([math.pi / 4, P, 0.3]) == "TV"
    assert joint_code([3 * math.pi / 4, P, 0.3]) == "RV"
    assert joint_code([0.2, -P, 0.3]) == "RV"
    assert joint_code([math.atan(math.sqrt(0.5)), math.pi / 4, P, 0.0]) == "TTV"
    with pytest.raises(NTrailerError, match="n = 3"):
        nonholonomy(3, [0.1])


def test_cli_nonholonomy(tmp_path):
    runner = CliRunner()
    res = runner.invoke(app, ["nonholonomy", "--n", "2", "--alpha", "pi/2,0.3", "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["growth_vector"] == [2, 3, 4, 4, 5] and out["degree"] == 5 and out["singular"] is True
    res = runner.invoke(app, ["nonholonomy", "--n", "3", "--alpha", "1,2", "--json"])
    assert res.exit_code == 2 and "`alpha`" in res.output
    fig = tmp_path / "deg.png"
    res = runner.invoke(app, ["nonholonomy", "--n", "2", "--alpha", "0,0", "--plot", str(fig)])
    assert res.exit_code == 0 and fig.read_bytes()[:4] == b"\x89PNG"
    assert res.output.splitlines()[-1] == f"figure: {fig}"  # the line every command that draws prints


def test_degree_map_shows_the_singular_lines():
    from ntrailer.plot.nonholonomy import degree_map

    g, D = degree_map(3, samples=16)
    i_perp = [i for i, a in enumerate(g) if abs(abs(a) - math.pi / 2) < 1e-12]
    assert len(i_perp) == 2
    for i in range(16):
        for j in range(16):
            p1, p2 = i in i_perp, j in i_perp
            expected = {(False, False): 5, (True, False): 7, (False, True): 6, (True, True): 8}[(p1, p2)]
            if p2 and not p1 and abs(math.tan(g[i]) - math.sin(g[j])) < 1e-9:
                expected = 7  # tangency
            assert D[j, i] == expected, (g[i], g[j])
