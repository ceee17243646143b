"""
The degree of nonholonomy
=========================

The n-trailer has two controls (push B0 along its axis, turn it) but n + 3 configuration coordinates:
every other direction is reached by wiggling, by Lie brackets of the two vector fields. How many
bracket lengths it takes to span the tangent space is the degree of nonholonomy (Appendix A, spec §9).
It is the same almost everywhere and rises on singular lines, where some trailer stands perpendicular
to the one in front of it.
"""

# %%
# The growth vector at one shape
# ------------------------------
# :func:`ntrailer.analysis.nonholonomy.nonholonomy` runs the recursion of spec §9 at a shape: the
# dimensions spanned by brackets of length 1, 2, ... (the growth vector), and the degree. For two trailers
# in line it is (2, 3, 4, 5): one new direction per bracket length, degree 4 = n + 2; with the first
# trailer perpendicular to the car one length adds nothing, and the degree is 5.
import math
from fractions import Fraction

from ntrailer.analysis.nonholonomy import nonholonomy
from ntrailer.plot.nonholonomy import plot_degree_maps
from ntrailer.verify.brackets import Angle, growth_vector_bruteforce

for alpha in ([0.0, 0.0], [0.4, -0.3], [math.pi / 2, 0.3]):  # in line, generic, B1 perpendicular to B0
    r = nonholonomy(2, alpha)
    print(f"alpha = {[round(a, 4) for a in alpha]}: growth {r.growth_vector}, degree {r.degree}, "
          f"joints {r.code!r}{', singular' if r.singular else ''}")

# %%
# Checked by brute force
# ----------------------
# The recursion is an algorithm of its own; :func:`ntrailer.verify.brackets.growth_vector_bruteforce`
# computes the same vector from nothing but Lyndon brackets of the two fields, in exact arithmetic (the
# angles' cosines and sines as residues modulo a prime). At the perpendicular shape above they agree.
exact = growth_vector_bruteforce(2, [Angle.quarter_pi(2), Angle.rational(Fraction(3, 5), Fraction(4, 5))])
print("brute force at alpha = (pi/2, atan2(0.8, 0.6)):", exact)
print("recursion:                                    ", list(nonholonomy(2, [math.pi / 2, math.atan2(0.8, 0.6)])
                                                            .growth_vector))

# %%
# Over the whole shape space
# --------------------------
# :func:`ntrailer.plot.nonholonomy.plot_degree_maps` evaluates the degree on a grid of shapes, for two
# trailers and for a slice of three (alpha_3 = 0.3). The bands are the singular lines ``cos alpha_k = 0``
# (k < n), where the degree rises; everywhere else it is n + 2.
fig, maps = plot_degree_maps(samples=48)
for n, m in maps.items():
    print(f"n = {n}: degree from {int(m.degree.min())} to {int(m.degree.max())}")

# %%
# Run on its own, the script shows its figures (or saves them, where there is no display).
from ntrailer.plot import show  # noqa: E402

show()

# sphinx_gallery_thumbnail_number = 1
