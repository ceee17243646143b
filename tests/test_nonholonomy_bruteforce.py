"""Brute-force Lie brackets (exact jets mod p) against spec §9 and the literature for n <= 3."""

from fractions import Fraction as F

import pytest

from ntrailer.verify.brackets import Angle, growth_vector_bruteforce, lyndon_words

Q = Angle.quarter_pi
G1, G2 = Angle.rational(F(3, 5), F(4, 5)), Angle.rational(F(5, 13), F(12, 13))  # generic angles


def test_lyndon_words_count():
    # necklace counts of the free Lie algebra on two generators: 2, 1, 2, 3, 6, 9, 18, 30
    counts = [sum(len(w) == k for w in lyndon_words(8)) for k in range(1, 9)]
    assert counts == [2, 1, 2, 3, 6, 9, 18, 30]


@pytest.mark.parametrize("n,alpha,growth", [
    (1, [G1], [2, 3, 4]),
    (1, [Q(2)], [2, 3, 4]),                      # the last joint never matters
    (2, [G1, G2], [2, 3, 4, 5]),                 # spec §9: degree 4 where cos alpha_1 != 0
    (2, [G1, Q(2)], [2, 3, 4, 5]),
    (2, [Q(2), G1], [2, 3, 4, 4, 5]),            # spec §9: degree 5 where cos alpha_1 = 0
    (2, [Q(6), Q(2)], [2, 3, 4, 4, 5]),
    (3, [G1, G2, G1], [2, 3, 4, 5, 6]),          # n + 2 with no perpendicular consecutive bodies
    (3, [Q(2), Q(2), Q(2)], [2, 3, 4, 4, 5, 5, 5, 6]),  # F_{n+3} = 8 when every body is perpendicular
    (3, [Q(2), Q(6), G1], [2, 3, 4, 4, 5, 5, 5, 6]),
])
def test_growth_vectors(n, alpha, growth):
    assert growth_vector_bruteforce(n, alpha) == growth


def test_every_perpendicular_pattern_n3():
    """All patterns of perpendicular consecutive bodies for n = 3 (alpha_3 never matters)."""
    degree = {}
    for p1 in (False, True):
        for p2 in (False, True):
            for p3 in (False, True):
                al = [Q(2) if p else g for p, g in zip((p1, p2, p3), (G1, G2, G1))]
                degree[(p1, p2, p3)] = len(growth_vector_bruteforce(3, al))
    for p1 in (False, True):
        for p2 in (False, True):
            assert degree[(p1, p2, False)] == degree[(p1, p2, True)]
    assert degree[(False, False, False)] == 5 and degree[(True, True, False)] == 8
    assert degree[(True, False, False)] == 7 and degree[(False, True, False)] == 6


def test_tangency_after_a_perpendicular_joint():
    """With B1 perpendicular to B2 (alpha_2 = pi/2), the car's line is critical ('T') exactly where
    tan(alpha_1) = sin(alpha_2) = 1: alpha_1 = pi/4 or -3pi/4 raise the degree, others do not."""
    assert len(growth_vector_bruteforce(3, [Q(1), Q(2), G1])) == 7
    assert len(growth_vector_bruteforce(3, [Q(5), Q(2), G1])) == 7
    assert len(growth_vector_bruteforce(3, [Q(3), Q(2), G1])) == 6
    assert len(growth_vector_bruteforce(3, [G1, Q(2), G1])) == 6
    assert len(growth_vector_bruteforce(3, [Q(1), Q(6), G1])) == 6  # alpha_2 = -pi/2 wants tan(alpha_1) = -1
