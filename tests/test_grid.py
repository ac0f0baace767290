import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from usv_guidance.grid import OccupancyGrid


def test_world_cell_round_trip_with_origin_and_cell_size():
    g = OccupancyGrid(10, 8, cell_size_m=2.5, origin_m=(100.0, -50.0))
    for ix, iy in [(0, 0), (9, 7), (3, 5)]:
        e, n = g.cell2world(ix, iy)
        assert g.world2cell(float(e), float(n)) == (ix, iy)
    assert g.world2cell(100.0, -50.0) == (0, 0)
    assert g.world2cell(99.99, -50.0) == (-1, 0)
    assert not g.contains(125.0, -50.0) and g.contains(124.99, -30.01)


def test_mark_cells_off_grid_is_an_error():
    with pytest.raises(ValueError, match="outside"):
        OccupancyGrid(5, 5).mark_cells([[5, 0]])


def test_circle_and_polygon_marking():
    g = OccupancyGrid(20, 20).mark_circle((10.0, 10.0), 3.0)
    assert g.is_occupied(10.0, 10.0) and g.is_occupied(12.9, 10.0)
    assert not g.is_occupied(14.5, 10.0) and not g.is_occupied(10.0, 14.5)
    p = OccupancyGrid(20, 20).mark_polygon([(2, 2), (8, 2), (8, 4), (2, 4)])
    assert p.is_occupied(5.0, 3.0) and not p.is_occupied(5.0, 6.0)
    outside = OccupancyGrid(20, 20).mark_polygon([(2, 2), (18, 2), (18, 18), (2, 18)], inside=False)
    assert outside.is_occupied(1.0, 1.0) and not outside.is_occupied(10.0, 10.0)


def test_thin_polygon_edge_is_not_lost_between_cell_centres():
    g = OccupancyGrid(10, 10).mark_polygon([(2.1, 2.1), (8.9, 2.1), (8.9, 2.2)])
    assert g.occupied[:, 2].sum() >= 6


def _random_grid(seed, w, h, density):
    rng = np.random.default_rng(seed)
    occ = rng.random((w, h)) < density
    occ[0, 0] = True
    return rng, OccupancyGrid.from_array(occ)


def _brute_distance(g, fx, fy):
    best = math.inf
    for ox, oy in np.argwhere(g.occupied):
        dx = max(ox - fx, 0.0, fx - (ox + 1))
        dy = max(oy - fy, 0.0, fy - (oy + 1))
        best = min(best, math.hypot(dx, dy))
    return best


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_obstacle_distance_exact_near_obstacles_and_an_upper_bound_beyond(seed):
    rng, g = _random_grid(seed, 15, 12, 0.1)
    fx, fy = rng.uniform(0, 15, 25), rng.uniform(0, 12, 25)
    fast = g.obstacle_distance_cells(fx, fy)
    for k in range(25):
        exact = _brute_distance(g, fx[k], fy[k])
        assert fast[k] >= exact - 1e-9
        if exact <= 3.0:
            assert fast[k] == pytest.approx(exact, abs=1e-9)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([0.01, 0.03, 0.1]), st.integers(1, 4))
def test_clearance_is_a_proven_free_radius_exact_near_obstacles(seed, density, r):
    """Sparse rocks on a bigger chart put most points beyond the exact window, where the
    far-field distance overestimates (issue 11 measured up to 1.27 cells): the clearance
    must never exceed the true distance, and must equal it within ``r`` cells."""
    rng, g = _random_grid(seed, 40, 30, density)
    fx, fy = rng.uniform(0, 40, 30), rng.uniform(0, 30, 30)
    safe = g.obstacle_clearance_cells(fx, fy, r)
    for k in range(30):
        exact = _brute_distance(g, fx[k], fy[k])
        assert safe[k] <= exact + 1e-9
        if exact <= r:
            assert safe[k] == pytest.approx(exact, abs=1e-9)
        else:
            assert safe[k] >= r - 1e-9


def test_far_field_distance_can_overestimate_and_clearance_corrects_it():
    """One rock and a point whose cell centre is nearer another part of the map than the
    point itself is: the raw far-field value exceeds the truth, the clearance does not."""
    worst, worst_clear = 0.0, -1.0
    for seed in range(200):
        rng, g = _random_grid(seed, 40, 30, 0.01)
        fx, fy = rng.uniform(0, 40, 40), rng.uniform(0, 30, 40)
        raw, safe = g.obstacle_distance_cells(fx, fy, 1), g.obstacle_clearance_cells(fx, fy, 1)
        for k in range(40):
            exact = _brute_distance(g, fx[k], fy[k])
            worst = max(worst, raw[k] - exact)
            worst_clear = max(worst_clear, safe[k] - exact)
    assert worst > 0.05            # the defect is real ...
    assert worst_clear <= 1e-9     # ... and the clearance never has it


def test_empty_map_distance_is_infinite():
    assert OccupancyGrid(4, 4).obstacle_distance_m(1.0, 1.0) == math.inf


def _segment_hits_square(p, q, x0, y0) -> bool:
    """Exact: does the segment p-q pass through the square [x0, x0+1] x [y0, y0+1]? (Liang-Barsky)"""
    t0, t1 = 0.0, 1.0
    d = (q[0] - p[0], q[1] - p[1])
    for pk, qk in ((-d[0], p[0] - x0), (d[0], x0 + 1 - p[0]), (-d[1], p[1] - y0), (d[1], y0 + 1 - p[1])):
        if pk == 0:
            if qk < 0:
                return False
        else:
            r = qk / pk
            if pk < 0:
                t0 = max(t0, r)
            else:
                t1 = min(t1, r)
    return t0 <= t1


def _brute_segment_free(g, p, q):
    """The oracle: test the segment against every occupied square exactly."""
    if not all(0 <= v < n for v, n in ((p[0], g.width), (q[0], g.width), (p[1], g.height), (q[1], g.height))):
        return False
    return not any(_segment_hits_square(p, q, ox, oy) for ox, oy in np.argwhere(g.occupied))


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_segment_test_agrees_with_dense_sampling(seed):
    rng, g = _random_grid(seed, 12, 12, 0.2)
    p = rng.uniform(0.01, 11.99, 2)
    qs = rng.uniform(0.01, 11.99, (8, 2))
    fast = g.segments_free_cells(p[0], p[1], qs[:, 0], qs[:, 1])
    for k in range(8):
        expected = _brute_segment_free(g, p, qs[k])
        assert bool(fast[k]) == expected
        assert g.segment_free(p, qs[k]) == expected  # the scalar traversal agrees


@pytest.mark.parametrize("p, q, free", [
    ((0.5, 0.5), (2.5, 2.5), False),   # through the corner (2, 2), which the rock (1, 2) touches
    ((0.5, 0.5), (3.5, 0.5), True),
    ((2.5, 0.5), (2.5, 3.5), True),
    ((3.5, 3.5), (0.5, 0.5), False),
    ((0.2, 1.5), (1.0, 1.5), True),    # passes below the rock
], ids=str)
def test_scalar_and_vector_segment_tests_agree_on_corners(p, q, free):
    g = OccupancyGrid(4, 4).mark_cells([[1, 2]])
    assert g.segment_free(p, q) == free
    assert bool(g.segments_free_cells(p[0], p[1], [q[0]], [q[1]])[0]) == free


def test_diagonal_between_two_rocks_is_blocked_and_beside_them_free():
    g = OccupancyGrid(4, 4).mark_cells([[1, 2], [2, 1]])
    assert not g.segment_free((1.5, 1.5), (2.5, 2.5))          # exactly through the shared corner
    assert not g.segment_free((1.2, 1.5), (2.5, 2.8))          # clips cell (1, 2)
    assert g.segment_free((0.5, 0.5), (1.5, 1.5))
    assert not g.segment_free((0.5, 0.5), (4.5, 0.5))          # leaves the grid
    assert g.segment_free((0.5, 0.5), (4.5, 0.5), allow_off_grid=True)


def _whole_grid_disc(grid: OccupancyGrid, centre_m, radius_m) -> np.ndarray:
    """The disc as the whole grid sees it: every cell square within the radius of the centre."""
    cx, cy = grid.world2cellf(*centre_m)
    r = radius_m / grid.cell_size_m
    ix, iy = np.meshgrid(np.arange(grid.width), np.arange(grid.height), indexing="ij")
    dx = np.maximum(np.maximum(ix - cx, 0.0), cx - (ix + 1))
    dy = np.maximum(np.maximum(iy - cy, 0.0), cy - (iy + 1))
    return dx * dx + dy * dy <= r * r


@settings(max_examples=200, deadline=None)
@given(st.floats(-30.0, 80.0), st.floats(-30.0, 80.0), st.floats(0.01, 60.0), st.sampled_from([0.7, 1.0, 2.5]))
def test_circle_marked_in_its_window_is_the_disc_the_whole_grid_sees(east, north, radius, cell):
    """mark_circle looks only at the disc's bounding box: the same cells as the whole grid,
    for discs inside, across the edge of and off the chart."""
    grid = OccupancyGrid(23, 17, cell_size_m=cell, origin_m=(-3.0, 2.0))
    grid.mark_circle((east, north), radius)
    assert np.array_equal(grid.occupied, _whole_grid_disc(grid, (east, north), radius))


def test_cells_and_points_are_marked_at_once():
    grid = OccupancyGrid(10, 10, cell_size_m=2.0).mark_cells(np.array([[0, 0], [9, 9], [3, 4]]))
    assert sorted(zip(*np.nonzero(grid.occupied))) == [(0, 0), (3, 4), (9, 9)]
    grid = OccupancyGrid(10, 10, cell_size_m=2.0).mark_points([(1.0, 1.0), (19.9, 0.1), (-0.1, 5.0), (25.0, 3.0)])
    assert sorted(zip(*np.nonzero(grid.occupied))) == [(0, 0), (9, 0)]
