"""The compiled distance-to-goal field against a reference: scipy's Dijkstra on the same
8-connected graph, built as a sparse matrix (what the planner used before)."""

import math

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from usv_guidance.planners.distance_field import distance_field_cells

SQRT2 = math.sqrt(2.0)
MOVES = ((1, 0, 1.0), (-1, 0, 1.0), (0, 1, 1.0), (0, -1, 1.0), (1, 1, SQRT2), (1, -1, SQRT2), (-1, 1, SQRT2), (-1, -1, SQRT2))


def reference_field(occ: np.ndarray, goal) -> np.ndarray:
    w, h = occ.shape
    idx = np.arange(w * h).reshape(w, h)
    rows, cols, vals = [], [], []
    for dx, dy, cost in MOVES:
        xs, ys = slice(max(0, -dx), w - max(0, dx)), slice(max(0, -dy), h - max(0, dy))
        xd, yd = slice(max(0, dx), w - max(0, -dx)), slice(max(0, dy), h - max(0, -dy))
        ok = ~occ[xs, ys] & ~occ[xd, yd]
        if dx and dy:
            ok &= ~occ[xd, ys] & ~occ[xs, yd]   # no corner cutting
        rows.append(idx[xs, ys][ok])
        cols.append(idx[xd, yd][ok])
        vals.append(np.full(int(ok.sum()), cost))
    graph = coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(w * h, w * h)).tocsr()
    if occ[goal]:
        return np.full((w, h), np.inf)
    return dijkstra(graph, directed=True, indices=int(idx[goal])).reshape(w, h)


@pytest.mark.parametrize("seed", range(12))
def test_compiled_field_is_bit_identical_to_the_sparse_graph_dijkstra(seed):
    rng = np.random.default_rng(seed)
    w, h = (int(x) for x in rng.integers(3, 90, 2))
    occ = rng.random((w, h)) < rng.uniform(0.0, 0.55)
    goal = (int(rng.integers(w)), int(rng.integers(h)))
    assert np.array_equal(distance_field_cells(occ, goal), reference_field(occ, goal))


def test_field_values_corners_and_walls():
    occ = np.zeros((6, 5), dtype=bool)
    occ[2, 0:4] = True            # a wall with a gap at the top
    f = distance_field_cells(occ, (0, 0))
    assert f[0, 0] == 0.0 and f[1, 1] == SQRT2 and f[0, 4] == 4.0
    assert np.isinf(f[2, 1])      # the wall itself
    # round the wall's end: up the west side, through the gap at (2, 4), down the east side
    assert f[3, 0] == pytest.approx(reference_field(occ, (0, 0))[3, 0]) and f[3, 0] > 6.0
    occ[2, 4] = True              # closed: the east side cannot be reached
    assert np.isinf(distance_field_cells(occ, (0, 0))[3:, :]).all()


def test_goal_off_the_grid_or_on_a_rock_reaches_nothing():
    occ = np.zeros((4, 4), dtype=bool)
    occ[1, 1] = True
    assert np.isinf(distance_field_cells(occ, (1, 1))).all()
    assert np.isinf(distance_field_cells(occ, (4, 0))).all()
    assert np.isinf(distance_field_cells(occ, (-1, 2))).all()
