"""What the search moves in (spec §15): the obstacles as a shapely STRtree, every body's footprint checked along a
primitive, and an obstacle-aware grid distance for the heuristic.

**Swept footprints.** A primitive is sampled at B0 arc lengths close enough that no corner of any body moves more
than a few centimetres between samples; each body's rectangle is then grown on every side by just over half the
largest corner displacement between consecutive samples (a rigid body's displacement is largest at a vertex of its
convex footprint) before it is tested against every obstacle, exactly, by shapely. A primitive that passes is
therefore free at every instant, not only at its samples.

**Grid distance.** B0's axle midpoint lies at least ``c0 = min(front, rear, width / 2)`` of B0's footprint from
every obstacle. On a square grid, a cell whose centre is nearer an obstacle than ``c0`` less half the cell's
diagonal cannot hold the axle; Dijkstra's distance (8-connected, :func:`scipy.sparse.csgraph.dijkstra`) from the
goal's cell over the other cells, less two half-diagonals (a point and its cell's centre) and divided by the
8-connected grid's stretch over a straight line (``GRID_STRETCH``), stands for a lower bound on the length of B0's
path to its goal: exact in open space, and up to the grid's resolution where obstacles leave narrow gaps."""

from __future__ import annotations

import math

import numpy as np

from ...bodies import footprint_corners
from ...errors import NTrailerError

__all__ = ["World", "GRID_STRETCH", "MAX_CELLS"]

#: How much longer an 8-connected grid path can be than the straight line it stands for (1 / cos(22.5 deg)).
GRID_STRETCH = 1.0 / math.cos(math.pi / 8)
#: The most cells the grid heuristic may have (its region over its resolution, squared).
MAX_CELLS = 2_000_000


class World:
    """The obstacles, the region the search may use, and the grid heuristic towards one goal.

    Parameters
    ----------
    obstacles : sequence of (m, 2) arrays
        Convex polygons.
    footprints : array, shape (n + 1, 3)
        Each body's ``(front, rear, width)`` about its axle.
    bounds : (xmin, ymin, xmax, ymax)
        The region B0's axle may use (the search's bound in space).
    resolution : float
        The grid's cell (m, or the model's length unit).

    Examples
    --------
    >>> w = World([np.array([[2.0, -1.0], [3.0, -1.0], [3.0, 1.0], [2.0, 1.0]])], np.array([[0.5, 0.5, 0.5]]),
    ...           (-5.0, -5.0, 10.0, 5.0), 0.25)
    >>> w.hits(np.array([[[[2.2, -0.2], [2.6, -0.2], [2.6, 0.2], [2.2, 0.2]]]]), 0.0).tolist()
    [True]
    """

    def __init__(self, obstacles, footprints: np.ndarray, bounds, resolution: float) -> None:
        import shapely

        self.polygons = [shapely.Polygon(p) for p in obstacles]
        self.tree = shapely.STRtree(self.polygons) if self.polygons else None
        self.footprints = np.asarray(footprints, float)
        self.bounds = tuple(float(b) for b in bounds)
        self.resolution = float(resolution)
        self._grid = None

    def inside(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Whether B0's axle points lie in the region."""
        x0, y0, x1, y1 = self.bounds
        return (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)

    def hits(self, corners: np.ndarray, grow: float) -> np.ndarray:
        """Whether each group of rectangles touches an obstacle.

        Parameters
        ----------
        corners : array, shape (groups, rectangles, 4, 2)
            Footprint corners (:func:`ntrailer.bodies.footprint_corners`).
        grow : float
            Every rectangle grown on each side by this much first.

        Returns
        -------
        numpy.ndarray of bool, shape (groups,)
        """
        import shapely

        corners = np.asarray(corners, float)
        groups = corners.shape[0]
        if self.tree is None or corners.size == 0:
            return np.zeros(groups, bool)
        if grow > 0:  # each rectangle grown along its own axes: corners pushed out along both edges
            c = corners
            e1 = c[..., 1, :] - c[..., 0, :]
            e2 = c[..., 3, :] - c[..., 0, :]
            e1 = e1 / np.linalg.norm(e1, axis=-1, keepdims=True)
            e2 = e2 / np.linalg.norm(e2, axis=-1, keepdims=True)
            sign1 = np.array([-1.0, 1.0, 1.0, -1.0])[:, None]
            sign2 = np.array([-1.0, -1.0, 1.0, 1.0])[:, None]
            corners = c + grow * (sign1 * e1[..., None, :] + sign2 * e2[..., None, :])
        flat = corners.reshape(-1, 4, 2)
        rects = shapely.polygons(flat)
        idx = self.tree.query(rects, predicate="intersects")[0]
        out = np.zeros(flat.shape[0], bool)
        out[idx] = True
        return out.reshape(groups, -1).any(axis=1)

    def sweep(self, ax: np.ndarray, ay: np.ndarray, heading: np.ndarray) -> np.ndarray:
        """Whether each primitive's bodies touch an obstacle at any instant along it (see the module docstring).

        Parameters
        ----------
        ax, ay, heading : array, shape (primitives, samples, n + 1)
            Every body's axle and heading at each sample.

        Returns
        -------
        numpy.ndarray of bool, shape (primitives,)
        """
        c = footprint_corners(self.footprints, ax, ay, heading)  # (P, S, n + 1, 4, 2)
        step = np.max(np.linalg.norm(np.diff(c, axis=1), axis=-1)) if c.shape[1] > 1 else 0.0
        grow = 0.55 * float(step)  # just over half the largest chord; a chord is the arc to second order
        return self.hits(c[:, 1:].reshape(c.shape[0], -1, 4, 2), grow)

    def grid_distance(self, goal_xy, clearance: float):
        """Build the grid heuristic towards B0's goal axle point (see the module docstring).

        Parameters
        ----------
        goal_xy : (float, float)
        clearance : float
            ``c0``: how far B0's axle always stays from every obstacle.

        Raises
        ------
        NTrailerError
            A region of more than :data:`~ntrailer.plan.search.world.MAX_CELLS` cells.
        """
        import shapely
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import dijkstra

        x0, y0, x1, y1 = self.bounds
        r = self.resolution
        nx, ny = int(math.ceil((x1 - x0) / r)) + 1, int(math.ceil((y1 - y0) / r)) + 1
        if nx * ny > MAX_CELLS:
            raise NTrailerError(f"the search's grid would have {nx * ny} cells (more than {MAX_CELLS}): the scene spans "
                                f"{x1 - x0:.4g} x {y1 - y0:.4g} at a resolution of {r:.4g}; use a coarser resolution",
                                field="resolution", value=r, allowed=f"at most {MAX_CELLS} cells")
        gx, gy = np.meshgrid(x0 + r * np.arange(nx), y0 + r * np.arange(ny), indexing="ij")
        free = np.ones((nx, ny), bool)
        if self.tree is not None:
            pts = shapely.points(gx.ravel(), gy.ravel())
            near = clearance - r * math.sqrt(0.5)
            if near > 0:
                hit = self.tree.query(pts, predicate="dwithin", distance=near)[0]
            else:
                hit = self.tree.query(pts, predicate="intersects")[0] if near == 0 else np.zeros(0, int)
            free.ravel()[hit] = False
        index = np.arange(nx * ny).reshape(nx, ny)
        rows, cols, w = [], [], []
        for dx, dy in ((1, 0), (0, 1), (1, 1), (1, -1)):  # each cell's neighbours to the right and above
            j0, j1 = max(0, -dy), ny - max(0, dy)
            a = index[: nx - dx, j0:j1].ravel()
            b = index[dx:, j0 + dy : j1 + dy].ravel()
            ok = free.ravel()[a] & free.ravel()[b]
            rows.append(a[ok])
            cols.append(b[ok])
            w.append(np.full(int(ok.sum()), r * math.hypot(dx, dy)))
        rows, cols, w = (np.concatenate(v) for v in (rows, cols, w))
        graph = coo_matrix((w, (rows, cols)), shape=(nx * ny, nx * ny)).tocsr()
        gi = int(round((goal_xy[0] - x0) / r)), int(round((goal_xy[1] - y0) / r))
        gi = min(max(gi[0], 0), nx - 1), min(max(gi[1], 0), ny - 1)
        dist = dijkstra(graph, directed=False, indices=int(index[gi]))
        self._grid = (dist.reshape(nx, ny), free, (x0, y0, r, nx, ny))
        return self._grid[0]

    def lower_bound(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """The grid heuristic at B0's axle points: a lower bound on the length of B0's path to its goal (inf where
        the grid has no way; 0 before :meth:`grid_distance`)."""
        if self._grid is None:
            return np.zeros(np.shape(x))
        dist, _, (x0, y0, r, nx, ny) = self._grid
        i = np.clip(np.rint((np.asarray(x) - x0) / r).astype(int), 0, nx - 1)
        j = np.clip(np.rint((np.asarray(y) - y0) / r).astype(int), 0, ny - 1)
        d = dist[i, j]
        return np.maximum((d - r * math.sqrt(2)) / GRID_STRETCH, 0.0)  # less a point's and the goal's half-diagonals
