"""Compile (or load from numba's cache) every kernel ahead of a control loop."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from usv_guidance import kernels
from usv_guidance.behaviours import arbiter, give_way, grounding, head_on, overtaking, steadiness, way_back, waypoint
from usv_guidance.grid import OccupancyGrid
from usv_guidance.planners.distance_field import warm as warm_distance_field


def warm(jobs: int = 1) -> int:
    """Import numba and compile (or load from the cache) every kernel now, on tiny inputs, with
    the escape's distance field (``planners.distance_field``): a first use inside a control
    step would stall it (seconds on a machine's first run, tenths of a second from the cache).
    ``tests/test_kernels.py`` checks that every kernel is reached. Returns how many kernels
    were compiled rather than loaded from numba's cache (0 on a warm cache, or uncompiled):
    what its callers tell the user, who would otherwise hear of a compile at every start.

    ``jobs`` > 1 on a cold cache (``cache_is_cold``): the first group of ``PARTS`` compiles here
    while the others compile in ``jobs`` - 1 processes beside it, each writing numba's cache,
    and this process then loads theirs -- a first run's compile on two cores in 16 s, not 25
    (numba compiles on one thread).
    On a warm cache, or with ``jobs`` 1, everything happens here."""
    from numba.core import event

    compiled_elsewhere = 0
    with event.install_recorder("numba:compile") as compiled:
        if jobs > 1 and cache_is_cold():       # the first group here, the others beside it
            import multiprocessing

            with multiprocessing.get_context("spawn").Pool(min(jobs, len(PARTS)) - 1) as pool:
                others = pool.map_async(_compile_group, range(1, len(PARTS)))
                for part in PARTS[0]:
                    part()
                compiled_elsewhere = sum(others.get())
        _reach_every_kernel()
    return compiled_elsewhere + sum(1 for _, ev in compiled.buffer if ev.is_start)


def cache_is_cold() -> bool:
    """No numba cache index beside the kernels yet (a fresh checkout or install): ``warm(jobs)``
    is worth its processes only then."""
    from pathlib import Path

    here = Path(kernels.__file__).resolve().parent / "__pycache__"
    return not any(here.glob("approach.collision_cost-*.nbi")) or not any(
        (Path(arbiter.__file__).resolve().parent / "__pycache__").glob("arbiter._picks-*.nbi"))


def _inputs() -> SimpleNamespace:
    """Tiny inputs of every kernel's types (each part makes its own: a part may run in another process)."""
    z = np.zeros((2, 3))
    one = np.ones(2)
    yes = np.ones(2, dtype=bool)
    chart = OccupancyGrid(4, 4).mark_cells([(2, 2)])   # the nearest-rock map's own index type (int32 here)
    idx, _ = chart._nearest_obstacle_cells()
    rows = np.arange(2)
    inputs = kernels.way_back_inputs((rows, yes, yes, one), (one, one, z, z, np.ones((2, 2))),
                                     (one, one, one, one, np.zeros(2), ~yes), np.array([0.0, 1.0]), (5.0, 5.0),
                                     (10.0, 1.0, 1.0, 1.0, 1.0, 5.0, 1.2, 1.1, 3))
    return SimpleNamespace(z=z, one=one, yes=yes, occ=chart.occupied, idx=idx, pad=chart._padded(1), rows=rows,
                           c2=np.zeros((2, 2)), inputs=inputs)


def _segments() -> None:
    k = _inputs()
    one = k.one
    for safe_m in (50.0, 0.0):
        kernels.candidates_approach((0.0, 0.0, 0.0, 1.0), one, one, one, (1.0, 1.0), 10.0, (one, one, one, one, one),
                                    safe_m)
    kernels.candidate_segments((0.0, 0.0, 0.0, 1.0), one, one, one, (1.0, 1.0), 10.0)
    kernels.chord_error_bound_m(1.0, one, (1.0, 1.0))


def _tracks() -> None:
    k = _inputs()
    one = k.one
    kernels.way_back_waits(k.rows, k.inputs)
    for capped in (False, True):
        kernels.turn_tracks(one, one, one, one, one, one, one, 1.0, 1.0, np.ones(3), 1.0, capped)
    kernels.candidate_tracks(0.0, 0.0, 0.0, 1.0, one, one, one, 1.0, 1.0, 10.0, 3)
    kernels.escape_ranges((0.0, 0.0, 0.0, 1.0), one, (1.0, 1.0), 10.0, (one, one, one, one, one))
    kernels.distinct_courses(np.array([1.0, 361.2, 90.0]))


def _approach() -> None:
    k = _inputs()
    one, z = k.one, k.z
    kernels.target_geometry(one, one, one, one, one, 0.0, 0.0, 1.0, 1.0, np.inf)
    for intrusion in (None, z):
        kernels.collision_cost(z, z, np.zeros(3), z, intrusion, 10.0, 1.0, (1.25, 1.1), (1.0, 1.0, 1.0, 1.0, 1.0, 1.0))
    kernels.target_geometry(one, one, one, one, one, 0.0, 0.0, 1.0, 1.0, 10.0)
    kernels.trigger_screen(one, one, one, 0.0, 0.0, 1.0, 5.0, 60.0)
    kernels.maybe_within(one, one, 0.0, 0.0, one)
    for planned in (False, True):
        kernels.encounter_screen((one, one, one, one, one), (0.0, 0.0, 1.0, 1.0, np.inf, 1.0),
                                 (1.0, 1.0, 10.0, 1.0) if planned else None, 5.0, 60.0)
    kernels.headings_cpa(one, 1.0, 0.0, 0.0, one, one, one, one, one)
    kernels.pairs_closest_approach(np.zeros(2), np.zeros(2), np.ones(2), np.ones(2), np.zeros(1, dtype=int),
                                   np.ones(1, dtype=int), 1.0)


def _cells() -> None:
    k = _inputs()
    one, yes, occ, idx, pad = k.one, k.yes, k.occ, k.idx, k.pad
    kernels.lsda_potential(one, one, 0.0, 0.0, idx, idx, pad, 1, True, 1.0, 1.0, 3.0)
    none, _ = OccupancyGrid(2, 2)._nearest_obstacle_cells()   # a chart without rocks
    kernels.lsda_potential(one, one, 0.0, 0.0, none, none, pad, 1, False, 1.0, 1.0, 3.0)
    kernels.pick_descent(yes, one, 2.0, one, 0.0)
    kernels.pick_descent(yes, one, 2.0, one, 0.0, yes)
    kernels.first_off_water(occ, np.ones((2, 3)), np.ones((2, 3)), 2, (0.0, 0.0), 1.0)
    kernels.on_rocks(occ, one, one, (0.0, 0.0), 1.0)
    kernels.obstacle_distance(one, one, idx, idx, pad, 1)
    kernels.candidate_ring((0.5, 0.5), (3.0, 3.0), 0.0, 45.0, (one, one, one), 1.5, (occ, idx, idx, pad), 1, True,
                           (1.0, 1.0, 3.0))
    kernels.segments_free(occ, 0.5, 0.5, one, one, False)


def _behaviours() -> None:
    """The behaviours' own kernels (one per rule's cost) and the arbiter's."""
    k = _inputs()
    one, c2 = k.one, k.c2
    give_way._cost(one, one, c2, c2, c2, 0, 10.0, 3.0, (1.0, 1.0, 1.0, 1.0, 1.0))
    give_way._port_turns(one, 1.0, 5.0)
    head_on._cost(one, one, c2, c2, c2, 0, one, 3.0, (1.0, 1.0, 1.0, 1.0, 1.0))
    for forward in (False, True):
        overtaking._cost(one, one, c2, c2, c2, 0, 10.0, 3.0, (1.0, 1.0, 1.0, 1.0), forward)
    steadiness._cost(one, one, 1.0, 1.0, (1.0, 1.0, 1.0))
    grounding._cost(one, one, one, 10.0, 1.0)
    for to_end in (False, True):
        waypoint._cost(one, one, c2, c2, to_end, 0.0, 0.0, 1.0, (1.0, 1.0))
    way_back._staged(one, 1, 2.0, np.zeros((1, 2), dtype=bool), k.inputs)
    for cpa in (c2, np.zeros((2, 0))):
        arbiter._picks(one, one, one, cpa, 6)


# every kernel, in parts that compile in about equal times (measured on a cold cache; a part
# may run in a process of its own: ``warm(jobs=2)``)
PARTS = ((warm_distance_field, _approach, _segments, _tracks), (_behaviours, _cells))


def _reach_every_kernel() -> None:
    for group in PARTS:
        for part in group:
            part()


def _compile_group(index: int) -> int:
    """In a process of its own: compile (or load) one group of ``PARTS``; how many compiled."""
    from numba.core import event

    with event.install_recorder("numba:compile") as compiled:
        for part in PARTS[index]:
            part()
    return sum(1 for _, ev in compiled.buffer if ev.is_start)
