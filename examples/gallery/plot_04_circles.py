"""
Circles of the a = 0 convoy and the stable branch
=================================================

With a = 0 the convoy has 2^n branches of circular motion (spec §7, [3.31]-[3.33]). Their stability,
which the source leaves open, is one of our findings: exactly one branch is asymptotically stable
within its energy level — every trailer moving forward along its own axis (solid lines).
"""

from ntrailer import Vehicle
from ntrailer.analysis.circles import circles
from ntrailer.plot.circles import plot_circle_families

v = Vehicle(n=3, M=2.0, J0=0.6, a=0.0, m=1.0, J=0.2, ell=1.0)
res = circles(v, 2.0, 0.5)
for c in res.circles:
    print(c.cos_sign, f"radius {c.radius:.4f}", c.stability)
fig = plot_circle_families(v, omega0=1.0, samples=80)
