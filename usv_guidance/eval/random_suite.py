"""Random encounters, reproducible from a seed, at any scale.

The own ship sails north at the scale's speed from (0, -R) to (0, R). Each target is
placed so that if nobody acts it would pass within the collision distance: a meeting
time T and point P on the own ship's track are drawn, a course and speed by the
encounter type, and the target starts at P - its velocity x T. Ranges:

* head-on: course 170-190 deg, speed 0.6-1.2 x own;
* crossing from starboard (the own ship gives way): course 200-340 deg, 0.6-1.2 x own;
* crossing from port (the own ship stands on): course 20-160 deg, 0.6-1.2 x own;
* overtaking (the own ship overtakes): course -15..15 deg, 0.3-0.6 x own;
* overtaken: course -15..15 deg, 1.4-1.8 x own;
* the miss distance at P: up to a third of the collision distance.

Times and distances are the ship-scale figures stretched to the scale (``Scale.time_factor``
and the scale's "NM"): at ship scale the own ship sails 1800 s, T is 600-1400 s and
targets meet 200-400 s apart. ``mixed`` draws 1-4 targets of random types. A quarter of
the head-on, crossing and overtaken-by-own targets (``COOPERATING_FRACTION``) run LSDA-APF
themselves, bound for the point their straight course would reach after 2 T: two
rule-following vessels must not mirror each other into a collision (one that would start
within twice the safe distance of another vessel, or be bound that near another's goal,
sails straight instead). The run lasts three times the longest straight passage of a
guided vessel (the own ship's, or a slow cooperating ship's), plus the time her goal is held:
while a ship sailing straight is within the safe distance of a guided vessel's goal, that
goal cannot be reached lawfully, and a vessel that waits for it to clear (as she should)
must not be counted late for it. Only the holding from the moment she could first be there
(her straight passage at cruise speed) counts: a ship that crosses the goal while she is
still far off delays nothing (``goal_held_s``; a cooperating ship's track is not known
ahead, so only the straight ships count). Static obstacles
(``obstacles``): 0-6 round islets of 0.054-0.16 NM, placed off the own track and at least
the safe distance clear of every vessel's straight track over the run (never a ship on
an islet).
"""

from __future__ import annotations

import math

import numpy as np

from usv_guidance.eval.scales import NM_M, SCALES, Scale
from usv_guidance.geometry import segment_distance

TYPES = ("head-on", "crossing-starboard", "crossing-port", "overtaking", "overtaken")
_COURSE = {"head-on": (170, 190), "crossing-starboard": (200, 340), "crossing-port": (20, 160),
           "overtaking": (-15, 15), "overtaken": (-15, 15)}
_SPEED = {"head-on": (0.6, 1.2), "crossing-starboard": (0.6, 1.2), "crossing-port": (0.6, 1.2),
          "overtaking": (0.3, 0.6), "overtaken": (1.4, 1.8)}
COOPERATING_FRACTION = 0.25
_COOPERATIVE_TYPES = ("head-on", "crossing-starboard", "crossing-port", "overtaking")


def random_scenarios(count: int, seed: int = 1, kind: str = "mixed", obstacles: bool = False,
                     scale: Scale = SCALES["ship"], planner: str = "lsda-apf") -> list[dict]:
    if kind != "mixed" and kind not in TYPES:
        raise ValueError(f"kind must be mixed or one of {', '.join(TYPES)}")
    rng = np.random.default_rng(seed)
    v = scale.own_speed_mps
    nm = scale.nm_m
    k_t = scale.time_factor
    R = 1800.0 * k_t * v * 0.5  # the own ship sails 1800 ship-seconds
    half = R + 4.0 * nm
    cells = int(round(2 * half / scale.cell_size_m))
    coll = scale.collision_distance_nm * nm
    safe = scale.safe_distance_nm * nm
    limits = {"max_turn_rate_deg_s": scale.max_turn_rate_deg_s, "max_accel_mps2": scale.max_accel_mps2}
    out = []
    for i in range(count):
        n_targets = int(rng.integers(1, 5)) if kind == "mixed" else 1
        vessels = [{"name": "OWN", "start_m": [0.0, -R], "goal_m": [0.0, R], "speed_mps": v, "heading_deg": 0.0,
                    "guidance": planner, **limits}]
        tracks = [((0.0, -R), (0.0, R))]
        types = []
        t_meet = float(rng.uniform(600, 1400)) * k_t
        for k in range(n_targets):
            typ = TYPES[int(rng.integers(len(TYPES)))] if kind == "mixed" else kind
            if k:
                t_meet = float(min(1700.0 * k_t, t_meet + rng.uniform(200, 400) * k_t))
            course = float(rng.uniform(*_COURSE[typ])) % 360.0
            speed = v * float(rng.uniform(*_SPEED[typ]))
            cooperating = typ in _COOPERATIVE_TYPES and bool(rng.random() < COOPERATING_FRACTION)
            px = float(rng.uniform(-coll / 3, coll / 3))
            py = -R + v * t_meet
            rad = math.radians(course)
            start = [px - speed * t_meet * math.sin(rad), py - speed * t_meet * math.cos(rad)]
            end = [px + speed * t_meet * math.sin(rad), py + speed * t_meet * math.cos(rad)]
            ship = {"name": f"T{k + 1}", "start_m": start, "heading_deg": course, "speed_mps": speed,
                    "guidance": "straight"}
            inside = all(abs(c) < half - 2 * safe for c in (*start, *end))
            if cooperating and inside:
                ship.update(guidance=planner, goal_m=end, **limits)
                typ += " (cooperating)"
            types.append(typ)
            vessels.append(ship)
        # a cooperating ship that would start within twice the safe distance of another vessel
        # starts at close quarters, and one bound for a point that close to another vessel's goal
        # would lie there for ever: she sails straight instead (as scenery)
        for k, ship in enumerate(vessels[1:], start=1):
            if ship["guidance"] != "straight" and any(
                    math.dist(ship["start_m"], other["start_m"]) < 2.0 * safe
                    or ("goal_m" in other and math.dist(ship["goal_m"], other["goal_m"]) < 2.0 * safe)
                    for j, other in enumerate(vessels) if j != k):
                for key in ("goal_m", "max_turn_rate_deg_s", "max_accel_mps2"):
                    ship.pop(key)
                ship["guidance"] = "straight"
                types[k - 1] = types[k - 1].replace(" (cooperating)", "")
        # every guided vessel gets three times its straight passage, as the own ship does, and
        # the time traffic holds her goal; the holding is reckoned over the longest of those
        # passages, and once more over the run that results
        straights = [x for x in vessels[1:] if "goal_m" not in x]
        passage = {k: math.dist(x["start_m"], x["goal_m"]) / x["speed_mps"]
                   for k, x in enumerate(vessels) if "goal_m" in x}
        run_time = 3.0 * max(passage.values())
        for _ in range(2):
            run_time = max(3.0 * t + goal_held_s(vessels[k]["goal_m"], straights, safe, t, run_time)
                           for k, t in passage.items())
        for ship in vessels[1:]:
            if "goal_m" in ship:
                tracks.append((tuple(ship["start_m"]), tuple(ship["goal_m"])))
            else:
                rad = math.radians(ship["heading_deg"])
                tracks.append((tuple(ship["start_m"]), (ship["start_m"][0] + ship["speed_mps"] * run_time * math.sin(rad),
                                                        ship["start_m"][1] + ship["speed_mps"] * run_time * math.cos(rad))))
        circles = []
        if obstacles:
            for _ in range(int(rng.integers(0, 7))):
                r = float(rng.uniform(100, 300)) * nm / NM_M
                for _try in range(20):  # never on a vessel's track
                    side = 1.0 if rng.random() < 0.5 else -1.0
                    c = (side * float(rng.uniform(r + 600.0 * nm / NM_M, 3000.0 * nm / NM_M)), float(rng.uniform(-R, R)))
                    if all(segment_distance(c, a, b) > r + 2.0 * safe for a, b in tracks):
                        circles.append([c[0], c[1], r])
                        break
        out.append({"name": f"random-{seed}-{i:04d}", "description": "types: " + ", ".join(types),
                    "dt_s": scale.dt_s, "max_time_s": run_time, "safe_distance_m": safe,
                    "collision_distance_m": coll,
                    "grid": {"cell_size_m": scale.cell_size_m, "width": cells, "height": cells,
                             "origin_m": [-half, -half], "obstacle_circles": circles},
                    "vessel": vessels})
    return out


def goal_held_s(goal_m, ships: list[dict], safe_distance_m: float, from_s: float, until_s: float) -> float:
    """How long, within ``[from_s, until_s]``, some ship sailing straight lies within the safe
    distance of ``goal_m``: the union of the intervals in which each of them does. A ship with
    ``between_s`` = (t0, t1) sails that line only then (one leg of a route: ``start_m`` is
    where the line would have put her at 0 s)."""
    spans = []
    for ship in ships:
        t0, t1 = ship.get("between_s", (from_s, until_s))
        rad = math.radians(ship["heading_deg"])
        ux, uy = ship["speed_mps"] * math.sin(rad), ship["speed_mps"] * math.cos(rad)
        px, py = ship["start_m"][0] - goal_m[0], ship["start_m"][1] - goal_m[1]
        # |p + u t| < m  <=>  a t^2 + 2 b t + c < 0
        a, b, c = ux * ux + uy * uy, px * ux + py * uy, px * px + py * py - safe_distance_m ** 2
        if a == 0.0:
            if c < 0.0:
                spans.append((max(from_s, t0), min(until_s, t1)))
            continue
        disc = b * b - a * c
        if disc <= 0.0:
            continue
        root = math.sqrt(disc)
        lo, hi = max((-b - root) / a, from_s, t0), min((-b + root) / a, until_s, t1)
        if lo < hi:
            spans.append((lo, hi))
    held, end = 0.0, 0.0
    for lo, hi in sorted(spans):
        lo = max(lo, end)
        if hi > lo:
            held += hi - lo
            end = hi
    return held
