"""Any suite in the imperfect world (``evaluate ... --sea``): a ``[sea]`` table for each run at
its scale, and targets that manoeuvre.

The sea at each scale (``sea_table``): ``ship`` and ``usv`` are real vessels in real water, so
AIS reports at ITU-R M.1371's own intervals and latencies, with GNSS-grade positions (10 m
for a ship's AIS, 3 m for the small craft a USV meets, 1.5 m own GNSS). ``model`` is the usv
world made small: its distances x (model "NM" / usv "NM") and its times -- the reporting
intervals and the latency -- x (model time / usv time, ``Scale.time_factor``), and each
interval chosen for the usv vessel a model stands for (her speed x usv speed / model speed,
``ais_speed_factor``), so that a report comes as often per "NM" sailed as at usv scale.
Everywhere the real hull turns and accelerates at 60 % of its model, and a current of 10 % of
the own speed sets in a direction drawn for the run.

The manoeuvres (``manoeuvre``), drawn for each straight target, from the run's seed alone
(the suite's own draws are untouched, so the same suite with and without ``--sea`` meets the
same ships):

* 40 %: none -- a give-way or head-on ship that never acts;
* 35 %: one turn of 20-90 deg to either side, at 30-80 % of her time to the closest approach;
* 15 %: a late turn the wrong way: 20-45 deg to port at 85-95 % of that time (a head-on ship
  turning across her bow, a give-way ship turning toward her);
* 10 %: she stops, at 30-80 % of that time.

A run's time is stretched by own speed / (own speed - current): the straight passage she can
make good stemming the current, so a suite's "within 1.5 x the passage" (trafficgen) or
"3 x" (random) means the same at sea as in still water.

A turn is scripted as waypoints (a ``straight`` ship steers for each in turn): the point of
the turn, then a point on the new course beyond the end of the run.
"""

from __future__ import annotations

import copy
import math

import numpy as np

from usv_guidance.eval.scales import SCALES, Scale
from usv_guidance.planners.straight import goal_beyond_m
from usv_guidance.sea.spec import SeaSpec

HULL_FACTOR = 0.6
CURRENT_FRACTION = 0.1


def sea_table(scale: Scale, seed: int, rng: np.random.Generator) -> dict:
    usv = SCALES["usv"]
    model = scale.name == "model"
    k_d = scale.nm_m / usv.nm_m if model else 1.0
    k_t = scale.time_factor / usv.time_factor if model else 1.0
    base = SeaSpec()
    return SeaSpec(seed=seed, ais_position_sigma_m=(base.ais_position_sigma_m if scale.name == "ship" else 3.0 * k_d),
                   ais_sog_sigma_mps=base.ais_sog_sigma_mps * (k_d / k_t if model else 1.0),
                   ais_latency_min_s=base.ais_latency_min_s * k_t, ais_latency_max_s=base.ais_latency_max_s * k_t,
                   ais_time_factor=k_t, ais_speed_factor=k_t / k_d,
                   gnss_sigma_m=base.gnss_sigma_m * k_d, gnss_rate_hz=base.gnss_rate_hz / k_t,
                   turn_rate_factor=HULL_FACTOR, accel_factor=HULL_FACTOR,
                   current_mps=CURRENT_FRACTION * scale.own_speed_mps,
                   current_toward_deg=float(rng.uniform(0.0, 360.0))).to_table()


def _tcpa_s(own: dict, ship: dict) -> float:
    """The time of the closest approach of ``ship`` to the own ship, both straight from their starts."""
    def vel(v):
        rad = math.radians(v["heading_deg"])
        return v["speed_mps"] * math.sin(rad), v["speed_mps"] * math.cos(rad)

    (oe, on), (se, sn) = vel(own), vel(ship)
    dx, dy = ship["start_m"][0] - own["start_m"][0], ship["start_m"][1] - own["start_m"][1]
    ve, vn = se - oe, sn - on
    vv = ve * ve + vn * vn
    return max(0.0, -(dx * ve + dy * vn) / vv) if vv > 1e-12 else 0.0


def manoeuvre(ship: dict, own: dict, run_time_s: float, scale: Scale, rng: np.random.Generator) -> str:
    """Script one straight target's manoeuvre (see the module); returns what it is, for the
    run's description."""
    draw = float(rng.random())
    t_cpa = _tcpa_s(own, ship)
    if draw < 0.40 or t_cpa <= 0.0:
        return "straight"
    if draw < 0.75:
        turn = float(rng.uniform(20.0, 90.0)) * (1.0 if rng.random() < 0.5 else -1.0)
        at = float(rng.uniform(0.3, 0.8)) * t_cpa
        what = f"turns {abs(turn):.0f} deg to {'starboard' if turn > 0 else 'port'} at {at:.0f} s"
    elif draw < 0.90:
        turn = -float(rng.uniform(20.0, 45.0))
        at = float(rng.uniform(0.85, 0.95)) * t_cpa
        what = f"turns late, {abs(turn):.0f} deg to port, at {at:.0f} s"
    else:
        at = float(rng.uniform(0.3, 0.8)) * t_cpa
        ship["stop_at_s"] = at
        return f"stops at {at:.0f} s"
    rad = math.radians(ship["heading_deg"])
    v = ship["speed_mps"]
    te, tn = ship["start_m"][0] + v * at * math.sin(rad), ship["start_m"][1] + v * at * math.cos(rad)
    ship["waypoints_m"] = [[te, tn]]
    ship["goal_m"] = goal_beyond_m((te, tn), ship["heading_deg"] + turn, v, run_time_s, scale.nm_m)
    ship["max_turn_rate_deg_s"] = scale.max_turn_rate_deg_s
    ship["max_accel_mps2"] = scale.max_accel_mps2
    return what


def with_sea(specs: list[dict], scale: Scale, seed: int) -> list[dict]:
    """Each scenario of a suite at ``scale`` in the imperfect world: its ``[sea]`` (seed
    ``seed`` + its index) and its straight targets' manoeuvres, drawn from that seed."""
    out = []
    for k, spec in enumerate(specs):
        spec = copy.deepcopy(spec)
        rng = np.random.default_rng([seed, k])
        spec["sea"] = sea_table(scale, seed + k, rng)
        own = next(v for v in spec["vessel"] if v.get("guidance", "lsda-apf") != "straight")
        # her straight passage in the current is the one she can make good: at worst stemming it
        current = spec["sea"]["current_mps"]
        if 0.0 < current < own["speed_mps"]:
            spec["max_time_s"] = spec["max_time_s"] * own["speed_mps"] / (own["speed_mps"] - current)
        notes = []
        for ship in spec["vessel"]:
            if ship.get("guidance") == "straight" and "goal_m" not in ship and "waypoints_m" not in ship:
                notes.append(f"{ship['name']} {manoeuvre(ship, own, spec['max_time_s'], scale, rng)}")
        spec["description"] = (spec.get("description", "") + "; at sea: " + ", ".join(notes)).lstrip("; ")
        out.append(spec)
    return out


def nearest_scale(safe_distance_m: float) -> Scale:
    """The scale whose safe distance lies nearest ``safe_distance_m`` (by ratio): the sea a
    scenario file without a ``[sea]`` of its own gets from ``simulate --sea``."""
    return min(SCALES.values(), key=lambda s: abs(math.log(s.safe_distance_nm * s.nm_m / safe_distance_m)))


def scenario_with_sea(data: dict, seed: int) -> dict:
    """A scenario table in the imperfect world: its own ``[sea]`` with ``seed``, or the sea of
    its nearest scale (``nearest_scale``) with its straight targets as they are written."""
    data = copy.deepcopy(data)
    if "sea" in data and isinstance(data["sea"], dict):
        data["sea"]["seed"] = seed
        return data
    scale = nearest_scale(float(data.get("safe_distance_m", 3.0)))
    data["sea"] = sea_table(scale, seed, np.random.default_rng([seed]))
    return data
