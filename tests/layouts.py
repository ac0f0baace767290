"""Trap layouts shared by the tests and the benchmarks: scenario dicts in cell units."""

from __future__ import annotations


def _scenario(name, width, height, cells, start, goal, cell_size_m, escape=None, speed_cells_s=1.0):
    c = cell_size_m
    data = {
        "name": name,
        "max_time_s": 2000.0,
        "safe_distance_m": 3.0 * c,
        "collision_distance_m": 0.5 * c,
        "grid": {"cell_size_m": c, "width": width, "height": height, "obstacles": [list(x) for x in sorted(set(cells))]},
        "vessel": [{
            "name": "USV", "start_m": [start[0] * c, start[1] * c], "goal_m": [goal[0] * c, goal[1] * c],
            "speed_mps": speed_cells_s * c, "guidance": "lsda-apf",
            "max_accel_mps2": 1.0 * c,
        }],
    }
    if escape:
        data["planner"] = {"escape": escape}
    return data


def u_bay(cell_size_m=1.0, escape=None):
    """A U-shaped bay opening toward the start, on the straight line to the goal."""
    cells = [(24, y) for y in range(6, 19)] + [(x, 6) for x in range(16, 25)] + [(x, 18) for x in range(16, 25)]
    return _scenario("u-bay", 40, 24, cells, (3.5, 12.5), (37.5, 12.5), cell_size_m, escape)


def wall_with_gap(cell_size_m=1.0, escape=None):
    """A long wall across the way with a single gap near one end."""
    cells = [(20, y) for y in range(0, 30) if y not in (3, 4)]
    return _scenario("wall-gap", 40, 30, cells, (5.5, 20.5), (35.5, 20.5), cell_size_m, escape)


def c_among_rocks(cell_size_m=1.0, escape=None):
    """A C-shaped reef opening toward the start, with rocks scattered around it."""
    cells = [(22, y) for y in range(8, 23)] + [(x, 8) for x in range(15, 23)] + [(x, 22) for x in range(15, 23)]
    cells += [(15, 9), (15, 21)]  # the C's lips curl inward
    rocks = [(8, 5), (9, 5), (10, 25), (27, 12), (28, 12), (27, 20), (30, 5), (31, 26), (12, 15), (33, 15)]
    return _scenario("c-rocks", 40, 30, cells + rocks, (3.5, 15.5), (37.5, 15.5), cell_size_m, escape)


TRAPS = {"u-bay": u_bay, "wall-gap": wall_with_gap, "c-rocks": c_among_rocks}
