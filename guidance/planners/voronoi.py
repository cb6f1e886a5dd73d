"""The Voronoi-graph planner (Hebert Fig. 6.5): the field's standard baseline, a shortest path over Voronoi edges.

McLain, Chandler and Novy plan among many radars on the Voronoi diagram of the threats (Hebert
Sec. 6.3, Fig. 6.5: "devising a path onto one of the Voronoi segments, performing a search using
the Voronoi edges to build a minimum cost polygonal path, and lastly, exiting the Voronoi segment
to arrive at the destination"). The edges are the points equidistant from their two nearest
threats, the locally farthest places from the nearest threat; between two equal radars an edge is
the locally optimal path (App. C), but a path made of edges is in general not optimal (Sec. 6.3,
8.3). This module builds it:

1. Diagram. :class:`scipy.spatial.Voronoi` of the threat positions and of their mirror images in
   the four sides of a bounding box (start, goal and threats, widened by ``margin``): the mirror
   images make every cell of a real threat finite and its cell clipped to the box exactly, so the
   box sides are edges too (a path may go around the field along them).
2. Graph. The ridges of the real threats' cells, and the start and goal joined to every vertex of
   the cell they lie in and to the nearest point of each of its ridges (Fig. 6.5's "path onto one of
   the Voronoi segments"; that point splits the ridge). A cell is convex, so these segments stay
   within it; start and goal in the same cell are also joined directly. A point of the box lies no
   nearer a mirror image than to the threat it mirrors (both on the same side of the mirror), so the
   cell an end point lies in is its nearest threat's.
3. Weights. Each edge's exact exposure to *all* threats (:func:`~rosefly.guidance.exposure.segment_exposure`,
   Eq. 3.1 / 4.1 along a segment), plus ``w`` times its length (Fig. 6.5's cost; ``w`` the
   problem's ``length_weight``, 0 without one).
4. Search. Dijkstra's shortest path (:func:`scipy.sparse.csgraph.dijkstra`); with option
   ``classes = k``, Yen's k shortest loopless paths until k homotopy classes are found, the best of
   each class scored (and refined). With a fuel limit
   (``max_length``) a multiplier ``mu >= 0`` is added to ``w`` (the Lagrangian of the length
   constraint, Eq. 5.11's ``lambda``) and found by bisection in ``log mu``: the least ``mu`` whose
   graph path meets the budget. A graph path's length is piecewise constant in ``mu``, so the
   budget is met, not matched.
5. Refinement (option ``refine=True``): the graph path is refined in its homotopy class, as the
   Euler-Lagrange extremal from it (:func:`~rosefly.guidance.planners.extremal.solve_extremal`, Eq.
   6.21-6.22) or, where that fails or a length weight is given, by the direct method along it
   (:func:`~rosefly.guidance.planners.direct.plan_along`); the refined path is kept only if it is no
   worse: the "Voronoi + refinement" row of the comparison Sec. 8.3 asks for.

The diagram is of the threat *positions* (Fig. 6.5's equal-power case); with unequal powers the
equal-rate locus is an Apollonius circle (Sec. 6.3), which that graph does not follow (every edge is
still scored by the exact power-weighted exposure); option ``weighted=True`` searches the Apollonius
(multiplicatively weighted) diagram instead, whose edges are arcs of those circles
(:func:`apollonius_graph`). Dijkstra uses no BLAS: the search and
its ties (SciPy's, on bit-identical weights) do not depend on the kernel or thread count.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import Voronoi

from ..errors import PlanningError
from ..exposure import path_length, segment_exposure
from ..numerics.blas_threads import single_blas_thread
from ..plan import CONSTRAINT_TOLERANCE, Plan, polyline_plan
from ..problem import PlannerEntry, PlanningProblem, as_problem, require, signature_refusal
from ..threats import Threat
from .direct import plan_along
from .extremal import solve_extremal
from .global_planner import homotopy_class

__all__ = ["METHOD", "ENTRY", "DEFAULT_MARGIN", "MAX_MARGIN", "REFINE_SEGMENTS", "VoronoiGraph", "VoronoiSolution", "voronoi_graph",
           "apollonius_graph", "plan_voronoi",
           "accepts", "solve"]

METHOD = "voronoi"

DEFAULT_MARGIN = 0.25
"""The bounding box is that of the start, goal and threats, widened on every side by this fraction
of its larger side."""

MAX_MARGIN = 100.0
"""Largest ``margin``: a box 200 field sizes wide (a margin of 1e300 left Qhull no finite points to
triangulate, found by fuzzing, issue 30)."""

REFINE_SEGMENTS = 64
"""Most segments of the direct method's refinement of a graph path (where the extremal does not apply)."""

_BISECTIONS = 80
# Vertices within this fraction of the box size outside it are on its side (Qhull's round-off).
_ON_BOX = 1e-9


@dataclass(frozen=True)
class VoronoiGraph:
    """The graph the planner searches.

    Attributes
    ----------
    nodes : numpy.ndarray, shape (M, 2)
        East/north nodes, m: the Voronoi vertices in the box, then the start (index ``M - 2``) and the
        goal (``M - 1``).
    edges : numpy.ndarray of int, shape (K, 2)
        Node index pairs (each undirected edge once).
    exposure : numpy.ndarray, shape (K,)
        Each edge's exact exposure to all the threats (m**-3 for radars of power 1).
    length : numpy.ndarray, shape (K,)
        Each edge's length, m.
    box : tuple of float
        ``(east_min, east_max, north_min, north_max)`` of the clipping box, m.
    """

    nodes: np.ndarray
    edges: np.ndarray
    exposure: np.ndarray
    length: np.ndarray
    box: tuple[float, float, float, float]

    @property
    def start(self) -> int:
        """The start's node index."""
        return len(self.nodes) - 2

    @property
    def goal(self) -> int:
        """The goal's node index."""
        return len(self.nodes) - 1

    def shortest_path(self, weight: float) -> np.ndarray:
        """The node indices of the least ``exposure + weight * length`` path from start to goal.

        Raises
        ------
        PlanningError
            The goal cannot be reached on the graph (``field = "method"``).
        """
        w = self.exposure + weight * self.length
        n = len(self.nodes)
        # both directions; an edge of zero weight (a start on a vertex) is kept as a tiny positive one,
        # since a sparse matrix drops explicit zeros from the graph
        w = np.where(w > 0.0, w, np.finfo(float).tiny)
        matrix = coo_matrix((np.concatenate([w, w]),
                             (np.concatenate([self.edges[:, 0], self.edges[:, 1]]),
                              np.concatenate([self.edges[:, 1], self.edges[:, 0]]))), shape=(n, n)).tocsr()
        dist, pred = dijkstra(matrix, directed=True, indices=self.start, return_predecessors=True)
        if not math.isfinite(dist[self.goal]):
            raise PlanningError("the goal cannot be reached on the Voronoi graph (every edge to it passes through a "
                                "threat)", field="method")
        route = [self.goal]
        while route[-1] != self.start:
            route.append(int(pred[route[-1]]))
        return np.array(route[::-1])

    def shortest_paths(self, weight: float) -> Iterator[np.ndarray]:
        """Start-goal routes (node indices) in increasing ``exposure + weight * length``: Yen's algorithm.

        Yen's k shortest loopless paths (Yen 1971): the next path is the cheapest of the candidates made
        by leaving each earlier path at one of its nodes (the spur) with that path's next edges and its
        root's nodes removed, and a Dijkstra search from the spur. Ties go to the lexicographically
        least node sequence, so the order is deterministic. A generator: take what you need.

        Raises
        ------
        PlanningError
            The goal cannot be reached on the graph (at the first path).
        """
        w = self.exposure + weight * self.length
        w = np.where(w > 0.0, w, np.finfo(float).tiny)
        n = len(self.nodes)
        u = np.concatenate([self.edges[:, 0], self.edges[:, 1]])
        v = np.concatenate([self.edges[:, 1], self.edges[:, 0]])
        ww = np.concatenate([w, w])
        position = {(int(a), int(b)): i for i, (a, b) in enumerate(zip(u, v))}

        def cost(route: tuple[int, ...]) -> float:
            return float(sum(ww[position[(a, b)]] for a, b in zip(route[:-1], route[1:])))

        def spur_route(source: int, banned_nodes: list[int], banned: set[tuple[int, int]]) -> tuple[int, ...] | None:
            keep = ~(np.isin(u, banned_nodes) | np.isin(v, banned_nodes))
            keep[[position[pair] for pair in banned]] = False
            matrix = coo_matrix((ww[keep], (u[keep], v[keep])), shape=(n, n)).tocsr()
            dist, pred = dijkstra(matrix, directed=True, indices=source, return_predecessors=True)
            if not math.isfinite(dist[self.goal]):
                return None
            route = [self.goal]
            while route[-1] != source:
                route.append(int(pred[route[-1]]))
            return tuple(route[::-1])

        found = [tuple(int(i) for i in self.shortest_path(weight))]
        yield np.array(found[0])
        candidates: dict[tuple[int, ...], float] = {}
        while True:
            last = found[-1]
            for i in range(len(last) - 1):
                root = last[:i + 1]
                banned = {(p[i], p[i + 1]) for p in found if len(p) > i + 1 and p[:i + 1] == root}
                spur = spur_route(last[i], list(root[:-1]), banned)
                if spur is None:
                    continue
                total = root[:-1] + spur
                if total not in candidates and total not in found:
                    candidates[total] = cost(total)
            if not candidates:
                return
            best = min(candidates, key=lambda r: (candidates[r], r))
            del candidates[best]
            found.append(best)
            yield np.array(best)

    def class_routes(self, weight: float, threats: tuple[Threat, ...], classes: int, *,
                     budget: float | None = None, max_paths: int | None = None) -> list[np.ndarray]:
        """The cheapest route of each of up to ``classes`` homotopy classes, in increasing cost.

        Routes come from :meth:`shortest_paths` (at most ``max_paths``, default ``50 * classes``);
        one longer than ``budget`` (m) is skipped. A class is the side of each threat the route passes
        (:func:`~rosefly.guidance.planners.global_field.homotopy_class`).
        """
        if not (isinstance(classes, int) and not isinstance(classes, bool) and classes >= 1):
            raise PlanningError(f"classes must be an integer >= 1, got {classes!r}", field="classes")
        limit = 50 * classes if max_paths is None else max_paths
        out: list[np.ndarray] = []
        seen = set()
        for count, route in enumerate(self.shortest_paths(weight)):
            if count >= limit or len(out) >= classes:
                break
            if budget is not None and self.route_cost(route)[1] > budget:
                continue
            cls = homotopy_class(self.nodes[route], threats)
            if cls not in seen:
                seen.add(cls)
                out.append(route)
        return out

    def route_cost(self, route: np.ndarray) -> tuple[float, float]:
        """Exposure and length (m) of a route of node indices, summed over its edges."""
        key = {(int(a), int(b)): k for k, (a, b) in enumerate(self.edges)}
        ks = [key.get((int(a), int(b)), key.get((int(b), int(a)))) for a, b in zip(route[:-1], route[1:])]
        return float(np.sum(self.exposure[ks])), float(np.sum(self.length[ks]))


@dataclass(frozen=True)
class VoronoiSolution:
    """What the Voronoi planner computed.

    Attributes
    ----------
    graph : VoronoiGraph
    route : numpy.ndarray of int
        The chosen path's node indices, start to goal.
    multiplier : float
        The length multiplier ``mu`` added to the length weight to meet ``max_length`` (exposure per
        m; 0 when the budget is not binding or absent).
    graph_cost : float
        The graph path's exposure (before any refinement).
    """

    graph: VoronoiGraph
    route: np.ndarray
    multiplier: float
    graph_cost: float


def _box(problem: PlanningProblem, margin: float) -> tuple[float, float, float, float]:
    points = np.array([problem.start, problem.goal, *(t.position for t in problem.threats)])
    lo, hi = points.min(axis=0), points.max(axis=0)
    pad = margin * float(np.max(hi - lo))
    return float(lo[0] - pad), float(hi[0] + pad), float(lo[1] - pad), float(hi[1] + pad)


def voronoi_graph(problem: PlanningProblem, *, margin: float = DEFAULT_MARGIN) -> VoronoiGraph:
    """The Voronoi graph of ``problem``'s threats clipped to its box, with the start and goal joined.

    Parameters
    ----------
    problem : PlanningProblem
    margin : float
        See :data:`DEFAULT_MARGIN` (> 0).

    Returns
    -------
    VoronoiGraph
    """
    if not (isinstance(margin, (int, float)) and math.isfinite(margin) and 0.0 < margin <= MAX_MARGIN):
        raise PlanningError(f"margin must be a fraction in (0, {MAX_MARGIN:g}] of the field's size, got {margin!r}",
                            field="margin")
    e0, e1, n0, n1 = box = _box(problem, margin)
    sites = np.unique(np.array([t.position for t in problem.threats], dtype=float), axis=0)
    m = len(sites)
    mirrors = [np.column_stack([2 * e0 - sites[:, 0], sites[:, 1]]), np.column_stack([2 * e1 - sites[:, 0], sites[:, 1]]),
               np.column_stack([sites[:, 0], 2 * n0 - sites[:, 1]]), np.column_stack([sites[:, 0], 2 * n1 - sites[:, 1]])]
    vor = Voronoi(np.vstack([sites, *mirrors]))
    tol = _ON_BOX * max(e1 - e0, n1 - n0)
    v = vor.vertices
    inside = (v[:, 0] >= e0 - tol) & (v[:, 0] <= e1 + tol) & (v[:, 1] >= n0 - tol) & (v[:, 1] <= n1 + tol)
    ridges: dict[tuple[int, int], tuple[int, int]] = {}  # vertex pair -> the two sites it separates
    for (p, q), (a, b) in zip(vor.ridge_points, vor.ridge_vertices):
        if (p < m or q < m) and a >= 0 and b >= 0 and inside[a] and inside[b] and a != b:
            ridges[(min(a, b), max(a, b))] = (int(p), int(q))
    used = sorted({i for e in ridges for i in e})
    index = {old: new for new, old in enumerate(used)}
    vertices = np.clip(v[used], [e0, n0], [e1, n1])
    feet: list[np.ndarray] = []                        # the end points' feet on their cell's ridges
    splits: dict[tuple[int, int], list[tuple[float, int]]] = {}
    links: list[tuple[int, int]] = []                  # (end 0 or 1, node) with feet numbered after vertices
    cells = []
    for end, point in enumerate((np.asarray(problem.start), np.asarray(problem.goal))):
        own = int(np.argmin(np.hypot(*(sites - point).T)))  # a mirror is never nearer (see below)
        cells.append(own)
        for (a, b), sides in sorted(ridges.items()):
            if own not in sides:
                continue
            pa, pb = vertices[index[a]], vertices[index[b]]
            t = float(np.dot(point - pa, pb - pa) / np.dot(pb - pa, pb - pa))
            links.extend([(end, index[a]), (end, index[b])])
            if 1e-9 < t < 1.0 - 1e-9:  # the nearest point of the ridge: "a path onto a Voronoi segment"
                feet.append(pa + t * (pb - pa))
                node = len(used) + len(feet) - 1
                splits.setdefault((a, b), []).append((t, node))
                links.append((end, node))
    s, g = len(used) + len(feet), len(used) + len(feet) + 1
    nodes = np.vstack([vertices, *(f[None, :] for f in feet), problem.start, problem.goal])
    pairs = []
    for (a, b) in sorted(ridges):
        chain = [index[a], *(node for _, node in sorted(splits.get((a, b), []))), index[b]]
        pairs.extend(zip(chain[:-1], chain[1:]))
    pairs.extend(sorted({((s, g)[end], node) for end, node in links}))
    if cells[0] == cells[1]:
        pairs.append((s, g))
    pairs_a = np.array(pairs, dtype=int)
    a, b = nodes[pairs_a[:, 0]], nodes[pairs_a[:, 1]]
    exposure = sum(segment_exposure(a, b, t) for t in problem.threats)
    return VoronoiGraph(nodes=nodes, edges=pairs_a, exposure=np.asarray(exposure, dtype=float),
                        length=np.hypot(*(b - a).T), box=box)


# --------------------------------------------------------------------------------------------
# Threats of unequal power: the Apollonius (multiplicatively weighted) diagram


# Samples of each pair's equal-rate locus (a circle or, for equal weights, a line across the box),
# bisections of an arc's end, and the longest piece of a discretised arc (a fraction of the box).
_LOCUS_SAMPLES = 2048
_END_BISECTIONS = 60
_PIECE = 1.0 / 64.0
# Arc ends this close (a fraction of the box) are one vertex.
_MERGE = 1e-7


def _site_weights(problem: PlanningProblem) -> tuple[np.ndarray, np.ndarray]:
    """Unique threat positions and their weights ``(sum of powers)**(1/n)``: equal rates where ``r_i / w_i = r_j / w_j``."""
    exponents = {t.exponent for t in problem.threats}
    if len(exponents) != 1:
        raise PlanningError("weighted=True needs threats of one kind (all radars or all passive sensors): the "
                            "equal-rate locus of a 1/r**4 and a 1/r**2 threat is no Apollonius circle",
                            field="weighted")
    n = exponents.pop()
    power: dict[tuple[float, float], float] = {}
    for t in problem.threats:
        key = (float(t.east), float(t.north))
        power[key] = power.get(key, 0.0) + t.power  # co-located threats add their rates
    keys = sorted(power)
    return np.array(keys, dtype=float), np.array([power[k] ** (1.0 / n) for k in keys])


def apollonius_graph(problem: PlanningProblem, *, margin: float = DEFAULT_MARGIN) -> VoronoiGraph:
    """The graph of the threats' equal-rate edges for unequal powers: the Apollonius diagram (Sec. 6.3).

    Two threats of powers ``P_i``, ``P_j`` and one exponent ``n`` have equal rates where
    ``r_i / w_i = r_j / w_j`` with ``w = P**(1/n)``: the Apollonius circle of centre
    ``(p_i - k**2 p_j) / (1 - k**2)`` and radius ``k |p_i - p_j| / |1 - k**2|``, ``k = w_i / w_j``
    (the perpendicular bisector when ``k = 1``). The diagram's edge between i and j is the part of
    that locus where no third threat has a larger rate: each pair's locus is sampled
    (:data:`_LOCUS_SAMPLES` points), its runs of such points are the arcs, and each arc's ends are
    bisected to where a third threat (or the box side) takes over. The arcs are cut into straight
    pieces of at most 1/64 of the box (their nodes on the locus), the ends shared by arcs merged into
    vertices. The box clips the diagram as in :func:`voronoi_graph`: mirror images of the threats with
    their weights in the box's sides, whose equal-rate loci with their originals are the sides. The
    start and goal are joined to every node of their cell's boundary (a weighted cell need not be
    convex: a join may cross another cell; it is scored exactly all the same), and to each other when
    they share a cell. An arc shorter than the sampling step can be missed (the graph is a baseline).
    With equal powers the vertices are the Voronoi vertices (tests/test_voronoi_classes.py).
    Every pair of the threats and their mirror images is sampled against every site: CPU time grows
    with the cube of the threat count (measured on ``seeded_field(0, n)``: 0.23 s for 5 radars,
    1.4 s for 10, 11 s for 20).
    """
    if not (isinstance(margin, (int, float)) and math.isfinite(margin) and margin > 0.0):
        raise PlanningError(f"margin must be a fraction > 0 of the field's size, got {margin!r}", field="margin")
    sites, weights = _site_weights(problem)
    e0, e1, n0, n1 = box = _box(problem, margin)
    m = len(sites)
    mirrors = [np.column_stack([2 * e0 - sites[:, 0], sites[:, 1]]), np.column_stack([2 * e1 - sites[:, 0], sites[:, 1]]),
               np.column_stack([sites[:, 0], 2 * n0 - sites[:, 1]]), np.column_stack([sites[:, 0], 2 * n1 - sites[:, 1]])]
    every = np.vstack([sites, *mirrors])
    every_w = np.tile(weights, 5)
    size = max(e1 - e0, n1 - n0)
    tol = _ON_BOX * size
    centre = np.array([(e0 + e1) / 2.0, (n0 + n1) / 2.0])

    def margin_of(points: np.ndarray, i: int, j: int) -> np.ndarray:
        """>= 0 where the locus point is in the box and no third site has a smaller weighted distance."""
        rho = np.hypot(points[:, None, 0] - every[None, :, 0], points[:, None, 1] - every[None, :, 1]) / every_w
        own = 0.5 * (rho[:, i] + rho[:, j])
        rho[:, [i, j]] = np.inf
        inside = np.minimum.reduce([points[:, 0] - e0, e1 - points[:, 0], points[:, 1] - n0, n1 - points[:, 1]]) + tol
        return np.minimum((rho.min(axis=1) - own) / np.maximum(own, 1e-300), inside / size)

    arcs: list[tuple[np.ndarray, bool]] = []  # (polyline on the locus, closed)
    for i in range(5 * m):
        for j in range(i + 1, 5 * m):
            if i >= m and j >= m:
                continue
            pi, pj = every[i], every[j]
            k = every_w[i] / every_w[j]
            if abs(k - 1.0) < 1e-12:  # equal weights: the perpendicular bisector, across the box
                mid = 0.5 * (pi + pj)
                direction = np.array([-(pj - pi)[1], (pj - pi)[0]]) / math.dist(pi, pj)
                reach = math.hypot(e1 - e0, n1 - n0) + math.dist(mid, centre)

                def at(s: np.ndarray, mid=mid, direction=direction, reach=reach) -> np.ndarray:
                    return mid + ((2.0 * np.asarray(s) - 1.0) * reach)[..., None] * direction
                closed = False
            else:
                c = (pi - k * k * pj) / (1.0 - k * k)
                radius = k * math.dist(pi, pj) / abs(1.0 - k * k)

                def at(s: np.ndarray, c=c, radius=radius) -> np.ndarray:
                    a = 2.0 * math.pi * np.asarray(s)
                    return c + radius * np.stack([np.cos(a), np.sin(a)], axis=-1)
                closed = True
            s = np.arange(_LOCUS_SAMPLES) / (_LOCUS_SAMPLES if closed else _LOCUS_SAMPLES - 1.0)
            good = margin_of(at(s), i, j) >= 0.0
            if not good.any():
                continue
            if good.all() and closed:
                arcs.append((at(np.linspace(0.0, 1.0, max(8, _pieces(at, 0.0, 1.0, size)) + 1)), True))
                continue
            step = 1.0 / _LOCUS_SAMPLES if closed else 1.0 / (_LOCUS_SAMPLES - 1.0)
            for lo, hi in _runs(good, closed):
                ends = []
                for index, outward in ((lo, -1.0), (hi, 1.0)):
                    a = index * step                 # on the arc (a closed locus's parameter may pass 1)
                    b = a + outward * step           # off it
                    if not closed and not 0.0 <= b <= 1.0:
                        ends.append(a)
                        continue
                    for _ in range(_END_BISECTIONS):
                        middle = 0.5 * (a + b)
                        if margin_of(at(np.array([middle])), i, j)[0] >= 0.0:
                            a = middle
                        else:
                            b = middle
                    ends.append(a)
                start_s, end_s = ends
                if end_s <= start_s:
                    continue
                arcs.append((at(np.linspace(start_s, end_s, _pieces(at, start_s, end_s, size) + 1)), False))
    return _arc_graph(problem, arcs, sites, weights, box, size)


def _pieces(at, a: float, b: float, size: float) -> int:
    """Straight pieces for the locus between parameters a and b: each at most _PIECE of the box long."""
    fine = at(np.linspace(a, b, 65))
    return max(1, math.ceil(float(np.sum(np.hypot(*np.diff(fine, axis=0).T))) / (_PIECE * size)))


def _runs(good: np.ndarray, closed: bool) -> list[tuple[int, int]]:
    """Index ranges (first, last) of the runs of True; on a closed locus a run across the wrap ends past ``n``."""
    n = len(good)
    runs, i = [], 0
    while i < n:
        if good[i]:
            j = i
            while j + 1 < n and good[j + 1]:
                j += 1
            runs.append((i, j))
            i = j + 1
        else:
            i += 1
    if closed and len(runs) > 1 and runs[0][0] == 0 and runs[-1][1] == n - 1:
        first, last = runs.pop(0), runs.pop()
        runs.append((last[0], first[1] + n))  # one run across the parameter's wrap
    return runs


def _arc_graph(problem: PlanningProblem, arcs: list[tuple[np.ndarray, bool]], sites: np.ndarray,
               weights: np.ndarray, box: tuple[float, float, float, float], size: float) -> VoronoiGraph:
    """Nodes and edges of the arcs (shared ends merged), with the start and goal joined to their cells."""
    nodes: list[np.ndarray] = []
    ends: list[int] = []  # node indices of arc ends, for merging

    def node_of(point: np.ndarray, end: bool) -> int:
        if end:
            for k in ends:
                if math.dist(nodes[k], point) <= _MERGE * size:
                    return k
        nodes.append(np.asarray(point, dtype=float))
        if end:
            ends.append(len(nodes) - 1)
        return len(nodes) - 1

    pairs: set[tuple[int, int]] = set()
    for points, closed in arcs:
        if closed:
            chain = [node_of(p, False) for p in points[:-1]]
            chain.append(chain[0])
        else:
            chain = [node_of(points[0], True), *(node_of(p, False) for p in points[1:-1]), node_of(points[-1], True)]
        for a, b in zip(chain[:-1], chain[1:]):
            if a != b:
                pairs.add((min(a, b), max(a, b)))
    graph_nodes = np.array(nodes) if nodes else np.empty((0, 2))
    s, g = len(nodes), len(nodes) + 1
    owners = []
    for point in (np.asarray(problem.start), np.asarray(problem.goal)):
        owners.append(int(np.argmin(np.hypot(*(sites - point).T) / weights)))
    if len(graph_nodes):
        rho = np.hypot(graph_nodes[:, None, 0] - sites[None, :, 0], graph_nodes[:, None, 1] - sites[None, :, 1]) / weights
        nearest = rho.min(axis=1)
        for end, owner in zip((s, g), owners):
            # a node of the owner's cell boundary: the owner is (one of) its weighted-nearest threats
            on = np.flatnonzero(rho[:, owner] <= nearest * (1.0 + 1e-9))
            pairs.update((int(k), end) for k in on)
    if owners[0] == owners[1]:
        pairs.add((s, g))
    all_nodes = np.vstack([graph_nodes, problem.start, problem.goal])
    edges = np.array(sorted(pairs), dtype=int)
    a, b = all_nodes[edges[:, 0]], all_nodes[edges[:, 1]]
    exposure = sum(segment_exposure(a, b, t) for t in problem.threats)
    return VoronoiGraph(nodes=all_nodes, edges=edges, exposure=np.asarray(exposure, dtype=float),
                        length=np.hypot(*(b - a).T), box=box)


def _budget_route(graph: VoronoiGraph, base: float, budget: float) -> tuple[np.ndarray, float]:
    """The route of least ``mu`` (bisection in ``log mu``) whose length meets ``budget``, and ``mu``."""
    route = graph.shortest_path(base)
    if graph.route_cost(route)[1] <= budget:
        return route, 0.0
    # a length difference of 1e-9 of the budget outweighs every edge's exposure at mu_hi
    hi = float(np.sum(graph.exposure[np.isfinite(graph.exposure)])) / (1e-9 * budget) + base
    best = graph.shortest_path(hi)
    if graph.route_cost(best)[1] > budget * (1.0 + 1e-12):
        raise PlanningError(f"no path on the Voronoi graph is within max_length = {budget:.9g} m (the shortest "
                            f"graph path is {graph.route_cost(best)[1]:.9g} m): raise max_length or use method "
                            "'global'", field="max_length")
    lo = hi * 1e-18
    for _ in range(_BISECTIONS):
        mid = math.sqrt(lo * hi)
        route = graph.shortest_path(base + mid)
        if graph.route_cost(route)[1] <= budget:
            hi, best = mid, route
        else:
            lo = mid
        if hi <= lo * (1.0 + 1e-9):
            break
    return best, hi


def accepts(problem: PlanningProblem) -> str | None:
    """None for a problem with a fuel limit or a length weight (and no exact length, keep-in range or signature)."""
    signature = signature_refusal(problem, METHOD)
    if signature is not None:
        return signature
    if problem.length is not None:
        return (f"method {METHOD!r} plans with a fuel limit (max_length) or a length_weight, not an exact length: a "
                "graph path's length is not continuous")
    if problem.max_range is not None:
        return f"method {METHOD!r} does not take max_range; use method 'direct' or 'global'"
    if problem.max_length is None and problem.length_weight is None:
        return f"method {METHOD!r} needs a length term: max_length (m) or length_weight (exposure per m)"
    return None


@single_blas_thread()  # the refinement's iterates depend on BLAS threads (.blas_threads)
def plan_voronoi(start: PlanningProblem | ArrayLike, goal: ArrayLike | None = None,
                 threats: Threat | Iterable[Threat] | None = None, *, max_length: float | None = None,
                 length_weight: float | None = None, margin: float = DEFAULT_MARGIN, refine: bool = False,
                 classes: int = 1, weighted: bool = False) -> Plan:
    """The least-cost path over the Voronoi graph of the threats (Fig. 6.5), optionally refined.

    Parameters
    ----------
    start : PlanningProblem or array_like
        A problem, or the east/north start, m.
    goal, threats : optional
        The rest of the problem when ``start`` is a point.
    max_length : float, optional
        Fuel limit, m.
    length_weight : float, optional
        Exposure per metre added to every edge's exposure (Fig. 6.5's cost).
    margin : float
        The box's widening (:data:`DEFAULT_MARGIN`).
    refine : bool
        Refine the graph path by the direct method along it (exact exposure, the length constraint).
    classes : int
        With more than 1, the cheapest graph paths of up to this many homotopy classes (Yen's k
        shortest paths, :meth:`VoronoiGraph.class_routes`, within the fuel limit) are each scored
        (and refined with ``refine``); the best is kept. The graph's own choice of class is what
        refinement cannot undo (the comparison of Sec. 8.3).
    weighted : bool
        Search the Apollonius diagram of unequal powers (:func:`apollonius_graph`: the equal-rate
        circles of Sec. 6.3) instead of the Voronoi diagram of the positions; threats of one kind.

    Returns
    -------
    Plan
        ``method = "voronoi"``, ``cost`` the exact exposure of the path; ``solution`` a
        :class:`VoronoiSolution`; ``details``: ``nodes``, ``edges``, ``route_nodes``, ``multiplier``
        (exposure per m), ``graph_cost``, ``refined``, ``classes`` (the classes tried) and
        ``class_rank`` (the chosen one's rank among them by graph cost, 0 the cheapest).

    Raises
    ------
    PlanningError
        No length term, an exact length, ``max_range`` or a signature; no graph path within ``max_length``.
    """
    problem = as_problem(start, goal, threats, max_length=max_length, length_weight=length_weight)
    return solve(problem, margin=margin, refine=refine, classes=classes, weighted=weighted)


def solve(problem: PlanningProblem, *, margin: float = DEFAULT_MARGIN, refine: bool = False,
          classes: int = 1, weighted: bool = False) -> Plan:
    """The Voronoi plan of a problem :func:`accepts` (see :func:`plan_voronoi`)."""
    require(problem, ENTRY)
    if not isinstance(refine, bool):
        raise PlanningError(f"refine must be True or False, got {refine!r}", field="refine")
    if not (isinstance(classes, int) and not isinstance(classes, bool) and classes >= 1):
        raise PlanningError(f"classes must be an integer >= 1, got {classes!r}", field="classes")
    if not isinstance(weighted, bool):
        raise PlanningError(f"weighted must be True or False, got {weighted!r}", field="weighted")
    graph = apollonius_graph(problem, margin=margin) if weighted else voronoi_graph(problem, margin=margin)
    base = problem.length_weight or 0.0
    if problem.max_length is None:
        route, mu = graph.shortest_path(base), 0.0
    else:
        route, mu = _budget_route(graph, base, problem.max_length)
    # the k-shortest graph paths of distinct homotopy classes (Yen): the first is Dijkstra's route
    # (with refine the other classes' graph paths may be longer than the fuel limit: refinement in the
    # class may bring them within it, and a candidate that stays too long is dropped)
    routes = [route] if classes == 1 else graph.class_routes(base + mu, problem.threats, classes,
                                                             budget=None if refine else problem.max_length)
    budget = math.inf if problem.max_length is None else problem.max_length * (1.0 + CONSTRAINT_TOLERANCE)
    best: tuple[float, Plan] | None = None
    for k, candidate in enumerate(routes):
        path = graph.nodes[candidate]
        keep = np.concatenate([[True], np.hypot(*np.diff(path, axis=0).T) > 0.0])
        path = path[keep]
        graph_cost = graph.route_cost(candidate)[0]
        solution = VoronoiSolution(graph=graph, route=candidate, multiplier=mu, graph_cost=graph_cost)
        details = {"nodes": len(graph.nodes), "edges": len(graph.edges), "route_nodes": len(candidate),
                   "multiplier": mu, "graph_cost": graph_cost, "refined": refine, "classes": len(routes),
                   "class_rank": k, "weighted": weighted}
        plan: Plan | None = polyline_plan(path, problem.threats, METHOD, details={**details, "refined": False},
                                          solution=solution)
        if plan.length > budget:
            plan = None
        if refine:
            refined = _refine(problem, path)
            if (refined is not None and refined.length <= budget
                    and (plan is None or refined.cost + base * refined.length <= plan.cost + base * plan.length)):
                plan = replace(refined, method=METHOD, details={**refined.details, **details}, solution=solution)
        if plan is None:
            continue
        objective = plan.cost + base * plan.length
        if best is None or objective < best[0]:
            best = (objective, plan)
    return best[1]


def _refine(problem: PlanningProblem, path: np.ndarray) -> Plan | None:
    """The graph path refined in its homotopy class: the Euler-Lagrange extremal from it (Eq. 6.21-6.22, with
    a fuel limit and no length weight), else the direct method along it (:data:`REFINE_SEGMENTS` at most);
    None when neither gives a plan in the class within the budget."""
    cls = homotopy_class(path, problem.threats)
    if problem.length_weight is None:
        try:
            sol = solve_extremal(problem.start, problem.goal, problem.threats, path, max_length=problem.max_length)
        except PlanningError:
            sol = None
        if (sol is not None and homotopy_class(sol.path, problem.threats) == cls
                and sol.length <= problem.max_length * (1.0 + CONSTRAINT_TOLERANCE)):
            details = {"extremal": True, "residual": sol.residual, "constrained": sol.constrained}
            return polyline_plan(sol.path, problem.threats, METHOD, course=sol.course,
                                 length=sol.length if sol.constrained else None, details=details,
                                 converged=True)
    try:
        refined = plan_along(problem, path, method=METHOD, max_segments=REFINE_SEGMENTS)
    except PlanningError:
        return None
    if homotopy_class(refined.path, problem.threats) != cls or not math.isfinite(refined.cost):
        return None
    return replace(refined, details={**refined.details, "extremal": False})


ENTRY = PlannerEntry(METHOD, accepts, solve, options=("margin", "refine", "classes", "weighted"))
"""The Voronoi planner's registry entry (reached by name: ``method="voronoi"``; options ``margin``, ``refine``,
``classes``, ``weighted``)."""
