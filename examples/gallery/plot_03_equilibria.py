"""
Equilibria and their stability for a > 0, a = 0 and a < 0
=========================================================

The 2^(n+1) equilibria of an energy level [3.28] (spec §6), labelled by the signs sigma [3.30], with
their eigenvalues in closed form (checked against a complex-step Jacobian of the torus field). With
a > 0 the forward unfolded convoy is the stable node; with a < 0 the physical equilibria are
saddles; with a = 0 every equilibrium is non-hyperbolic.
"""

import matplotlib.pyplot as plt
import numpy as np

from ntrailer import Vehicle
from ntrailer.analysis.equilibria import equilibria

fig, axes = plt.subplots(1, 3, figsize=(12, 3.8), layout="constrained", sharey=True)
for ax, a in zip(axes, (0.4, 0.0, -0.4)):
    v = Vehicle(n=2, M=2.0, J0=0.6, a=a, m=1.0, J=0.2, ell=1.0)
    eqs = equilibria(v, 1.0)
    for j, e in enumerate(eqs):
        re = np.real(e.eigenvalues)
        ax.scatter(np.full(len(re), j), re, s=18)
        print(f"a = {a:+.1f}  sigma = {''.join('+' if s > 0 else '-' for s in e.sigma)}  u = {e.u:+.3f}  {e.kind}")
    ax.axhline(0, color="0.6", lw=0.8)
    ax.set_xticks(range(len(eqs)), ["".join("+" if s > 0 else "−" for s in e.sigma) for e in eqs], rotation=60)
    ax.set_title(f"a = {a:+.1f}")
axes[0].set_ylabel("Re(eigenvalue)")
fig.suptitle("n = 2, E = 1: the real parts of each equilibrium's eigenvalues")
