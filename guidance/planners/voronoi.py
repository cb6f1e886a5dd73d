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
4. Search. Dijkstra's shortest path (:func:`scipy.sparse.csgraph.dijkstra`). With a fuel limit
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
equal-rate locus is an Apollonius circle (Sec. 6.3), which this graph does not follow, but every
edge is still scored by the exact power-weighted exposure. Dijkstra uses no BLAS: the search and
its ties (SciPy's, on bit-identical weights) do not depend on the kernel or thread count.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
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

__all__ = ["METHOD", "ENTRY", "DEFAULT_MARGIN", "MAX_MARGIN", "REFINE_SEGMENTS", "VoronoiGraph", "VoronoiSolution", "voronoi_graph", "plan_voronoi",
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
                 length_weight: float | None = None, margin: float = DEFAULT_MARGIN, refine: bool = False) -> Plan:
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

    Returns
    -------
    Plan
        ``method = "voronoi"``, ``cost`` the exact exposure of the path; ``solution`` a
        :class:`VoronoiSolution`; ``details``: ``nodes``, ``edges``, ``route_nodes``, ``multiplier``
        (exposure per m), ``graph_cost``, ``refined``.

    Raises
    ------
    PlanningError
        No length term, an exact length, ``max_range`` or a signature; no graph path within ``max_length``.
    """
    problem = as_problem(start, goal, threats, max_length=max_length, length_weight=length_weight)
    return solve(problem, margin=margin, refine=refine)


def solve(problem: PlanningProblem, *, margin: float = DEFAULT_MARGIN, refine: bool = False) -> Plan:
    """The Voronoi plan of a problem :func:`accepts` (see :func:`plan_voronoi`)."""
    require(problem, ENTRY)
    if not isinstance(refine, bool):
        raise PlanningError(f"refine must be True or False, got {refine!r}", field="refine")
    graph = voronoi_graph(problem, margin=margin)
    base = problem.length_weight or 0.0
    if problem.max_length is None:
        route, mu = graph.shortest_path(base), 0.0
    else:
        route, mu = _budget_route(graph, base, problem.max_length)
    path = graph.nodes[route]
    keep = np.concatenate([[True], np.hypot(*np.diff(path, axis=0).T) > 0.0])
    path = path[keep]
    graph_cost = graph.route_cost(route)[0]
    solution = VoronoiSolution(graph=graph, route=route, multiplier=mu, graph_cost=graph_cost)
    details = {"nodes": len(graph.nodes), "edges": len(graph.edges), "route_nodes": len(route),
               "multiplier": mu, "graph_cost": graph_cost, "refined": refine}
    if not refine:
        return polyline_plan(path, problem.threats, METHOD, details=details, solution=solution)
    refined = _refine(problem, path)
    base_objective = graph_cost + base * path_length(path)
    if refined is None or not refined.cost + base * refined.length <= base_objective:
        return polyline_plan(path, problem.threats, METHOD, details={**details, "refined": False},
                             solution=solution)
    return replace(refined, method=METHOD, details={**refined.details, **details}, solution=solution)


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


ENTRY = PlannerEntry(METHOD, accepts, solve, options=("margin", "refine"))
"""The Voronoi planner's registry entry (reached by name: ``method="voronoi"``; options ``margin``, ``refine``)."""
