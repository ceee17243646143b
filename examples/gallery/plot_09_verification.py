"""
Verification against first principles
=====================================

The reduced model [3.1] (and the general field of spec §11) against a solver written from nothing
but the geometry: Lagrange–d'Alembert in maximal coordinates, knife edges as multiplier
constraints, kinetic energy body by body. For every n, three random vehicles of the source's form
(a > 0, a = 0, a < 0) and one random general convoy with forces agree to the integrators' tolerance.
"""

import matplotlib.pyplot as plt

from ntrailer.verify import verify_suite

report = verify_suite(n_max=3, t_final=5.0)
print("all within the threshold:", report.ok)
fig, ax = plt.subplots(figsize=(6, 3.5), layout="constrained")
for case, marker in (("a>0", "o"), ("a=0", "s"), ("a<0", "^"), ("general", "x")):
    rows = [r for r in report.rows if r["case"] == case]
    ax.semilogy([r["n"] for r in rows], [max(r["max"], 1e-17) for r in rows], marker, label=case)
ax.axhline(report.threshold, color="0.6", ls="--", label="threshold")
ax.set_xlabel("n")
ax.set_ylabel("max |reduced − first principles|")
ax.legend(fontsize=8)
