"""Planning over terrain (issue 24): the global planner's cost field knows what the hills hide.

On a synthetic terrain, one ridge between a radar and a straight path: the terrain-aware plan receives less
masked exposure than the terrain-blind one (both scored by the ray-test evaluator) and runs behind the
ridge; a fine-grid Dijkstra search over the same masked rate, with visibility from an independent ray test
at every node, finds no path cheaper than the aware plan. The exact evaluator is checked against an
independent ray test on a true sphere and against open-ground exposure at the 3D range.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from rosefly import guidance as g
from rosefly.guidance.line_of_sight import line_of_sight
from rosefly.guidance.masking import TerrainMasking, masked_path_exposure, resample_path
from terrain_rays import sphere_ray_visible

ALTITUDE = 100.0  # m above sea level: the ridge (400 m) hides the flight behind it
START, GOAL = (-10000.0, 0.0), (10000.0, 0.0)
RADAR = g.Radar(east=0.0, north=-6000.0, up=10.0)
STEP = 150.0  # m, the Dijkstra grid's spacing


@pytest.fixture(scope="module")
def ridge() -> g.Terrain:
    """Level ground at 0 m with one ridge 400 m high along north = -2000 m, about 5 km long."""
    e = np.arange(-14000.0, 14001.0, 100.0)
    n = np.arange(-10000.0, 8001.0, 100.0)
    ee, nn = np.meshgrid(e, n)
    heights = 400.0 * np.exp(-0.5 * ((nn + 2000.0) / 400.0) ** 2) * np.exp(-0.5 * (ee / 2500.0) ** 4)
    return g.Terrain(heights, e[0], n[0], 100.0, 100.0, "ridge")


@pytest.fixture(scope="module")
def budget_plans(ridge):
    blind = g.plan(START, GOAL, [RADAR], max_length=22000.0)
    aware = g.plan(START, GOAL, [RADAR], max_length=22000.0, terrain=ridge, altitude=ALTITUDE)
    return blind, aware


def test_aware_plan_hides_behind_the_ridge(ridge, budget_plans):
    blind, aware = budget_plans
    assert aware.method == "global" and aware.details["terrain_masked"]
    assert aware.length <= 22000.0 * (1.0 + 1e-8)
    b = masked_path_exposure(blind.path, [RADAR], ridge, altitude=ALTITUDE)
    a = masked_path_exposure(aware.path, [RADAR], ridge, altitude=ALTITUDE)
    # measured 4.21e-13 against 3.64e-13 (the blind plan bulges away from the radar, spending its
    # budget where the ridge's shadow already hid it)
    assert a < 0.9 * b
    # behind the ridge: mid-way the aware plan flies in the ridge's shadow, nearer to the ridge than the
    # blind plan (which bulges 4 km out)
    mid_aware = aware.path[np.argmin(np.abs(aware.path[:, 0]))]
    mid_blind = blind.path[np.argmin(np.abs(blind.path[:, 0]))]
    assert mid_aware[1] < mid_blind[1] - 1000.0
    assert not line_of_sight(ridge, (RADAR.east, RADAR.north, RADAR.up), (*mid_aware, ALTITUDE))


def test_planned_cost_is_the_ray_tested_exposure(ridge, budget_plans):
    _, aware = budget_plans
    exact = masked_path_exposure(aware.path, [RADAR], ridge, altitude=ALTITUDE)
    # the plan's cost takes visibility from the masking raster (resolution one terrain cell), the
    # evaluator from a ray per sample: they differ only in samples within a cell of a shadow's edge
    assert aware.cost == pytest.approx(exact, rel=0.02)
    assert aware.cumulative_exposure[-1] == aware.cost


def _grid_dijkstra(terrain: g.Terrain, weight: float) -> np.ndarray:
    """The cheapest path of ``integral (G_masked + w) ds`` on a STEP grid with 16 move directions; the
    visibility of every node by a ray test (not the planner's raster)."""
    ge, gn = np.arange(-11000.0, 11001.0, STEP), np.arange(-1500.0, 9001.0, STEP)
    ee, nn = np.meshgrid(ge, gn, indexing="ij")
    points = np.column_stack([ee.ravel(), nn.ravel(), np.full(ee.size, ALTITUDE)])
    seen = line_of_sight(terrain, (RADAR.east, RADAR.north, RADAR.up), points)
    r = np.linalg.norm(points - [RADAR.east, RADAR.north, RADAR.up], axis=1)
    rate = np.where(seen, RADAR.power / r**4, 0.0) + weight
    flyable = terrain.elevation(points[:, 0], points[:, 1]) <= ALTITUDE
    index = np.arange(ee.size).reshape(ee.shape)
    rows, cols, costs = [], [], []
    ni, nj = ee.shape
    for di, dj in [(1, 0), (0, 1), (1, 1), (1, -1), (2, 1), (1, 2), (2, -1), (1, -2)]:
        a = index[max(0, -di):ni - max(0, di), max(0, -dj):nj - max(0, dj)].ravel()
        b = index[max(0, di):ni - max(0, -di) or None, max(0, dj):nj - max(0, -dj) or None].ravel()
        cost = STEP * math.hypot(di, dj) * 0.5 * (rate[a] + rate[b])
        keep = flyable[a] & flyable[b]
        rows += [a[keep], b[keep]]
        cols += [b[keep], a[keep]]
        costs += [cost[keep], cost[keep]]
    graph = coo_matrix((np.concatenate(costs), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(ee.size, ee.size)).tocsr()
    s = index[np.argmin(np.abs(ge - START[0])), np.argmin(np.abs(gn - START[1]))]
    f = index[np.argmin(np.abs(ge - GOAL[0])), np.argmin(np.abs(gn - GOAL[1]))]
    _, previous = dijkstra(graph, indices=s, return_predecessors=True)
    path = [f]
    while path[-1] != s:
        path.append(previous[path[-1]])
    return points[np.array(path[::-1]), :2]


def test_aware_plan_is_near_the_best_on_a_fine_grid(ridge):
    weight = 5e-17  # exposure per m: the length costs about as much as the exposure
    aware = g.plan(START, GOAL, [RADAR], length_weight=weight, terrain=ridge, altitude=ALTITUDE)
    grid_path = _grid_dijkstra(ridge, weight)

    def objective(path: np.ndarray) -> float:
        return masked_path_exposure(path, [RADAR], ridge, altitude=ALTITUDE) + weight * g.path_length(path)

    # both scored by the ray-test evaluator: measured 1.46330e-12 (plan) against 1.46264e-12 (the 150 m
    # grid's path), 0.05% above it (the refinement stops at TERRAIN_TOLERANCE = 1e-3); the grid's 16
    # directions make its paths up to 2.6% long on a slant, so a plan within 1% of it is near the best
    assert objective(aware.path) <= objective(grid_path) * 1.01


def test_exact_evaluator_agrees_with_a_sphere_ray_test(ridge):
    path = np.array([START, (0.0, 1000.0), GOAL])
    points, _ = resample_path(path, 25.0)
    here = np.column_stack([points, np.full(len(points), ALTITUDE)])
    radar = (RADAR.east, RADAR.north, RADAR.up)
    seen = np.array([sphere_ray_visible(ridge, radar, p, samples=800) for p in here])
    r = np.linalg.norm(here - radar, axis=1)
    rate = np.where(seen, 1.0 / r**4, 0.0)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))])
    reference = float(np.sum(0.5 * (rate[1:] + rate[:-1]) * np.diff(s)))
    exact = masked_path_exposure(path, [RADAR], ridge, altitude=ALTITUDE)
    assert 0.1 < seen.mean() < 0.9  # the path crosses the shadow
    # two samplings of the rate's jumps at the shadow's two edges: half a 50 m sample each, measured 0.3%
    assert exact == pytest.approx(reference, rel=0.01)


def test_exact_evaluator_over_flat_ground_is_the_3d_exposure():
    flat = g.Terrain.flat(0.0, half_width=20000.0, spacing=200.0)
    radar = g.Radar(east=0.0, north=-3000.0, up=10.0)
    path = np.array([(-8000.0, 0.0), (8000.0, 0.0)])
    exact = masked_path_exposure(path, [radar], flat, altitude=500.0)
    # the 3D exposure of a straight line in closed form: the planar one at closest distance sqrt(d^2 + dh^2)
    line = g.segment_exposure(np.array([-8000.0, math.hypot(3000.0, 490.0)]),
                              np.array([8000.0, math.hypot(3000.0, 490.0)]), g.Radar(0.0, 0.0))
    # trapezoids of 50 m at >= 3 km: (ds / r)^2 n (n + 1) / 12 < 5e-4
    assert exact == pytest.approx(float(line), rel=5e-4)


def test_masking_visibility_matches_the_ray_test(ridge):
    masking = TerrainMasking(ridge, (RADAR,), altitude=ALTITUDE)
    rng = np.random.default_rng(7)
    pts = np.column_stack([rng.uniform(-9000, 9000, 400), rng.uniform(-1000, 7000, 400)])
    raster = masking.visible(pts[:, 0], pts[:, 1])[0]
    rays = line_of_sight(ridge, (RADAR.east, RADAR.north, RADAR.up),
                         np.column_stack([pts, np.full(len(pts), ALTITUDE)]))
    # the raster's resolution is a cell: points within a cell of a shadow's edge may differ
    assert np.mean(raster == rays) > 0.97


def test_above_ground_flight_plans(ridge):
    aware = g.plan(START, GOAL, [RADAR], max_length=22000.0, terrain=ridge, above_ground=60.0)
    exact = masked_path_exposure(aware.path, [RADAR], ridge, above_ground=60.0)
    assert aware.cost == pytest.approx(exact, rel=0.03)
    assert exact < masked_path_exposure(np.array([START, GOAL]), [RADAR], ridge, above_ground=60.0) * 3.0


@pytest.mark.parametrize(("kwargs", "field", "words"), [
    ({"method": "closed-form", "altitude": 100.0}, "method", "plans over open ground"),
    ({"method": "direct", "altitude": 100.0}, "method", "plans over open ground"),
    ({"altitude": 100.0, "above_ground": 50.0}, "altitude", "exactly one of altitude"),
    ({}, "altitude", "exactly one of altitude"),
    ({"altitude": -50.0}, "altitude", "below the terrain"),
    ({"above_ground": -5.0}, "above_ground", "> 0 m above the terrain"),
    ({"altitude": 100.0, "refraction": 0.0}, "refraction", "effective-Earth factor"),
])
def test_bad_terrain_problems_are_refused(ridge, kwargs, field, words):
    kwargs = {"max_length": 22000.0, **kwargs}
    with pytest.raises(g.PlanningError, match=words) as info:
        g.plan(START, GOAL, [RADAR], terrain=ridge, **kwargs)
    assert info.value.field == field


def test_terrain_options_without_terrain_are_refused():
    with pytest.raises(g.PlanningError, match="without terrain") as info:
        g.plan(START, GOAL, [RADAR], max_length=22000.0, above_ground=100.0)
    assert info.value.field == "above_ground"
    with pytest.raises(g.PlanningError, match="without terrain"):
        g.plan(START, GOAL, [RADAR], max_length=22000.0, refraction=1.0)
    with pytest.raises(g.PlanningTypeError, match="must be a Terrain"):
        g.PlanningProblem(START, GOAL, [RADAR], terrain="jacksboro", altitude=100.0)
    with pytest.raises(g.PlanningError, match="signature or terrain"):
        g.PlanningProblem(START, GOAL, [RADAR], terrain=g.Terrain.flat(), altitude=100.0, signature=g.SphereRCS(1.0))
