"""
The degree of nonholonomy
=========================

How many Lie brackets of the two vector fields it takes to span the tangent space (Appendix A),
over the shape space of n = 2 and a slice of n = 3: the degree rises on the singular lines where
some cos alpha_k = 0.
"""

from ntrailer.plot.nonholonomy import plot_degree_maps

fig, data = plot_degree_maps(samples=48)
