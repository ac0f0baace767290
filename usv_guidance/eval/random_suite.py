"""Random encounters, reproducible from a seed.

The own ship sails north at ``own_speed_mps`` from (0, -R) to (0, R). Each target is
placed so that if nobody acts it would pass within the collision distance: a meeting
time T and point P on the own ship's track are drawn, a course and speed by the
encounter type, and the target starts at P - its velocity x T. Ranges:

* head-on: course 170-190 deg, speed 0.6-1.2 x own;
* crossing from starboard (the own ship gives way): course 200-340 deg, 0.6-1.2 x own;
* crossing from port (the own ship stands on): course 20-160 deg, 0.6-1.2 x own;
* overtaking (the own ship overtakes): course -15..15 deg, 0.3-0.6 x own;
* overtaken: course -15..15 deg, 1.4-1.8 x own;
* T: 600-1400 s; the miss distance at P: up to a third of the collision distance.

``mixed`` draws 1-4 targets of random types, meeting 200 s or more apart. Static
obstacles (``obstacles``): 0-6 round islets of 100-300 m placed off the own track.
"""

from __future__ import annotations

import math

import numpy as np

from usv_guidance.eval.imazu import ImazuScale

TYPES = ("head-on", "crossing-starboard", "crossing-port", "overtaking", "overtaken")
_COURSE = {"head-on": (170, 190), "crossing-starboard": (200, 340), "crossing-port": (20, 160),
           "overtaking": (-15, 15), "overtaken": (-15, 15)}
_SPEED = {"head-on": (0.6, 1.2), "crossing-starboard": (0.6, 1.2), "crossing-port": (0.6, 1.2),
          "overtaking": (0.3, 0.6), "overtaken": (1.4, 1.8)}


def random_scenarios(count: int, seed: int = 1, kind: str = "mixed", obstacles: bool = False,
                     scale: ImazuScale = ImazuScale(), planner: str = "lsda-apf") -> list[dict]:
    if kind != "mixed" and kind not in TYPES:
        raise ValueError(f"kind must be mixed or one of {', '.join(TYPES)}")
    rng = np.random.default_rng(seed)
    v = scale.own_speed_mps
    nm = scale.nm_m
    R = 1800.0 * v * 0.5  # the own ship sails 1800 s
    half = R + 4.0 * nm
    cells = int(round(2 * half / scale.cell_size_m))
    coll = scale.collision_distance_nm * nm
    out = []
    for i in range(count):
        n_targets = int(rng.integers(1, 5)) if kind == "mixed" else 1
        vessels = [{"name": "OWN", "start_m": [0.0, -R], "goal_m": [0.0, R], "speed_mps": v, "heading_deg": 0.0,
                    "guidance": planner, "max_turn_rate_deg_s": scale.max_turn_rate_deg_s,
                    "max_accel_mps2": scale.max_accel_mps2}]
        types = []
        t_meet = float(rng.uniform(600, 1400))
        for k in range(n_targets):
            typ = TYPES[int(rng.integers(len(TYPES)))] if kind == "mixed" else kind
            types.append(typ)
            if k:
                t_meet = float(min(1700.0, t_meet + rng.uniform(200, 400)))
            course = float(rng.uniform(*_COURSE[typ])) % 360.0
            speed = v * float(rng.uniform(*_SPEED[typ]))
            px = float(rng.uniform(-coll / 3, coll / 3))
            py = -R + v * t_meet
            rad = math.radians(course)
            start = [px - speed * t_meet * math.sin(rad), py - speed * t_meet * math.cos(rad)]
            vessels.append({"name": f"T{k + 1}", "start_m": start, "heading_deg": course, "speed_mps": speed,
                            "guidance": "straight"})
        circles = []
        if obstacles:
            for _ in range(int(rng.integers(0, 7))):
                r = float(rng.uniform(100, 300))
                side = 1.0 if rng.random() < 0.5 else -1.0
                circles.append([side * float(rng.uniform(r + 600.0, 3000.0)), float(rng.uniform(-R, R)), r])
        out.append({"name": f"random-{seed}-{i:04d}", "description": "types: " + ", ".join(types),
                    "dt_s": scale.dt_s, "max_time_s": 3.0 * 2 * R / v, "safe_distance_m": scale.safe_distance_nm * nm,
                    "collision_distance_m": coll, "lookahead_s": scale.lookahead_s,
                    "grid": {"cell_size_m": scale.cell_size_m, "width": cells, "height": cells,
                             "origin_m": [-half, -half], "obstacle_circles": circles},
                    "vessel": vessels})
    return out
