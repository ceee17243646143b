"""
The one-trailer theory: every figure of the source
==================================================

For n = 1 and a = 0 (spec §8): the level curves of Fig. 3.3, the regimes of Figs. 3.5-3.6
(periodic below E_c, homoclinic at it, asymptotic above) and the planar motions of Fig. 3.7 —
quasi-periodic in an annulus, periodic for a rational rotation number, and the drift to a circle.
"""

from ntrailer.plot.thesis import fig_3_3, fig_3_5, fig_3_6, fig_3_7a, fig_3_7b, fig_3_7c

for make in (fig_3_3, fig_3_5, fig_3_6, fig_3_7a, fig_3_7b, fig_3_7c):
    fig, data = make()
    print(f"{make.__name__}: {type(data).__name__} with {', '.join(data)}")  # the numbers each figure draws
