"""
Equilibria and their stability for a > 0, a = 0 and a < 0
=========================================================

On an energy level the convoy has 2^(n+1) equilibria [3.28]: straight motions, forward or backward,
each trailer either trailing or folded, labelled by the signs sigma [3.30] (spec §6). Their
eigenvalues are known in closed form (and checked against a complex-step Jacobian of the torus field).
Where the car's centre of mass sits decides which one is stable.
"""

# %%
# The equilibria of one energy level
# ----------------------------------
# :func:`ntrailer.analysis.equilibria` lists them with their speed ``u`` and kind.
import matplotlib.pyplot as plt
import numpy as np

from ntrailer import Vehicle
from ntrailer.analysis.equilibria import equilibria


def signs(e):
    return "".join("+" if s > 0 else "−" for s in e.sigma)


v = Vehicle(n=2, M=2.0, J0=0.6, a=0.4, m=1.0, J=0.2, ell=1.0)
eqs = equilibria(v, 1.0)
for e in eqs:
    print(f"sigma = {signs(e)}  u = {e.u:+.3f}  {e.kind}")

# %%
# a > 0: one stable node
# ----------------------
# With the centre of mass ahead of the car's axle, the forward unfolded convoy (``+++``) has every
# eigenvalue in the left half plane; reversing (``−++``) has every one in the right; the folded ones mix.
fig, ax = plt.subplots(figsize=(8, 4.5), layout="constrained")
for j, e in enumerate(eqs):
    lam = np.asarray(e.eigenvalues)
    ax.scatter(lam.real, lam.imag, s=40, marker="os^vD*xP"[j], label=f"{signs(e)} ({e.kind})")
ax.axvline(0, color="0.6", lw=0.8)
ax.set_xlabel("Re(eigenvalue) (1/time)")
ax.set_ylabel("Im(eigenvalue) (1/time)")
ax.legend(fontsize=8, ncol=2)
ax.set_title("n = 2, a = 0.4, E = 1: each equilibrium's eigenvalues")

# %%
# a = 0 and a < 0
# ---------------
# Move the centre of mass onto the axle and every equilibrium becomes non-hyperbolic (``omega`` is
# conserved: a zero eigenvalue, spec §7's circles); move it behind and the physical equilibria are
# saddles while the stable node moves to a folded convoy.
fig, axes = plt.subplots(1, 2, figsize=(9, 4), layout="constrained", sharey=True)
for ax, a in zip(axes, (0.0, -0.4)):
    eqs_a = equilibria(Vehicle(n=2, M=2.0, J0=0.6, a=a, m=1.0, J=0.2, ell=1.0), 1.0)
    for j, e in enumerate(eqs_a):
        re = np.real(e.eigenvalues)
        ax.scatter(np.full(len(re), j), re, s=30)
        print(f"a = {a:+.1f}  sigma = {signs(e)}  {e.kind}")
    ax.axhline(0, color="0.6", lw=0.8)
    ax.set_xticks(range(len(eqs_a)), [signs(e) for e in eqs_a], rotation=60)
    ax.set_title(f"a = {a:+.1f}")
    ax.set_xlabel("equilibrium (sigma)")
axes[0].set_ylabel("Re(eigenvalue) (1/time)")

# %%
# Run on its own, the script shows its figures (or saves them, where there is no display).
from ntrailer.plot import show  # noqa: E402

show()

# sphinx_gallery_thumbnail_number = 1
