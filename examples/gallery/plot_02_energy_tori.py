"""
Energy tori and the torus field
===============================

Every energy level E > 0 of the coasting convoy is an (n+1)-torus with angles (beta, alpha) [3.25].
For one trailer with a > 0 (the source's Fig. 3.2a) the torus field [3.26]-[3.27] has four
equilibria; the forward unfolded convoy is the stable node. Fig. 3.2b follows one trajectory into it.
"""

from ntrailer.plot.thesis import fig_3_2a, fig_3_2b

fig, data = fig_3_2a()
for e in data.equilibria:
    print(f"equilibrium at alpha_1 = {e.alpha:+.4f}, beta = {e.beta:+.4f}: {e.kind}")
fig, data = fig_3_2b()
print(f"at t = 40: omega = {data.final_omega:.3e}, alpha = {data.final_alpha:.3e}")
