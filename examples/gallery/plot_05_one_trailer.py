"""
The one-trailer theory: every figure of the source
==================================================

For one trailer with the car's centre of mass on its axle (n = 1, a = 0, spec §8) the yaw rate
``omega_0`` is conserved, and the shape's motion reduces to one degree of freedom whose regime is set
by one number, the critical energy E_c = (J0 + J + M ell^2) omega_0^2 / 2 [3.39]: periodic below it,
homoclinic at it, asymptotic to a circle above it. Each step below draws one of the source's figures
with :mod:`ntrailer.plot.thesis` and prints the numbers the figure shows.
"""

# %%
# The critical energy
# -------------------
# The default vehicle of these figures: ``one_trailer()`` (M = 1, J0 = 0.5, m = 1, J = 0.2, ell = 1) at
# ``omega_0 = 1``.
from ntrailer.analysis.one_trailer import critical_energy
from ntrailer.plot.thesis import fig_3_3, fig_3_5, fig_3_6, fig_3_7a, fig_3_7b, fig_3_7c
from ntrailer.vehicle import one_trailer

v = one_trailer()
Ec = critical_energy(v, 1.0)
print(f"E_c = {Ec:.6f}")

# %%
# Where the shape can rest (Fig. 3.3)
# -----------------------------------
# A circle of the convoy needs ``f(alpha)`` to meet the level ``ell^2 omega_0^2 / (2E - J0 omega_0^2)``
# [3.41]; above E_c it meets it at two angles alpha^(1) and alpha^(2).
fig, level = fig_3_3()
print(f"level {level.level:.4f}: f meets it at alpha = {[round(a, 4) for a in level.alpha_eq]} rad")

# %%
# Invariant circles below, at and above E_c (Fig. 3.5)
# ----------------------------------------------------
# On the cylinder ``omega = omega_0`` each energy is one closed curve in ``(alpha, u)``. Only from E_c on
# does it reach the line of equilibria ``u sin alpha = ell omega_0``.
fig, inv = fig_3_5()
for name in ("below", "at", "above"):
    c = getattr(inv, name)
    print(f"{name:5s} E_c: E = {c.E:.4f}, highest u sin(alpha) = {c.max_u_sin_alpha:.4f}")

# %%
# The flow on the cylinder (Fig. 3.6)
# -----------------------------------
# Below E_c the trailer turns round and round relative to the car, periodically (its unwrapped angle grows
# without bound); above it the trailer settles at alpha^(1), where the convoy drives a circle.
fig, cyl = fig_3_6()
print(f"periodic   (E = {cyl.periodic.E:.3f}): alpha at the end {cyl.periodic.alpha_end:+.3f} rad")
print(f"asymptotic (E = {cyl.asymptotic.E:.3f}): alpha at the end {cyl.asymptotic.alpha_end:+.3f} rad")

# %%
# A quasi-periodic motion in an annulus (Fig. 3.7a)
# -------------------------------------------------
# Below E_c the car's path winds about a centre and fills an annulus whose radii the analysis predicts
# (:func:`ntrailer.analysis.one_trailer.one_trailer_analysis`); the drawn path stays between them.
fig, ann = fig_3_7a()
print(f"{ann.motion}: annulus {ann.annulus[0]:.4f} to {ann.annulus[1]:.4f}, "
      f"the path from {ann.min_dist:.4f} to {ann.max_dist:.4f}")

# %%
# A periodic motion (Fig. 3.7b)
# -----------------------------
# At the energy whose rotation number is rational, p / q = 7 / 3, the path closes after q periods of
# the shape.
fig, closing = fig_3_7b()
print(f"rotation number {closing.rotation_number:.6f}; after {closing.periods} periods the path is "
      f"{closing.closure:.1e} from its start")

# %%
# The drift to a circle (Fig. 3.7c)
# ---------------------------------
# Above E_c the convoy tends to a circle of radius ``ell / sin alpha^(1)``, whatever its energy.
fig, limits = fig_3_7c()
for p in limits.paths:
    print(f"E = {p.E:.3f}: limit radius {p.limit_radius:.4f}, alpha -> {p.alpha_end:.6f} "
          f"(alpha^(1) = {p.alpha_limit:.6f})")

# %%
# Run on its own, the script shows its figures (or saves them, where there is no display).
from ntrailer.plot import show  # noqa: E402

show()

# sphinx_gallery_thumbnail_number = 4
