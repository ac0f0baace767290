"""The real-water suite: passages in NOAA cell US4MD81M (Chesapeake Bay at Annapolis), at
USV and ship draft, with and without traffic.

Every passage is real water read from the chart for the vessel that sails it:

* ``harbour``: from the bay into a harbour's dredged channel or fairway (DRGARE, FAIRWY):
  Fishing Creek, Kent Island, Poplar Island's two access channels, Herring Bay. The cell is
  a 1:80 000 chart: Annapolis harbour itself is one 0.0-1.8 m depth area on it, no water
  for any keel, and a larger-scale cell is what a boat would enter it by;
* ``channel``: along the Chesapeake's main channel, alone or meeting a ship;
* ``bridge``: under the William P Lane (Bay) Bridge: the Chesapeake Channel span (55.4 m
  charted clearance) and the Eastern Channel span (17.6 m); every other span has no
  charted clearance, and a vessel with an air draft passes under none of those;
* ``crossing``: across the main channel with ships in it;
* ``shoal``: a passage whose straight line crosses a shoal or spit.

Two vessels: a ``usv`` (draft 0.5 m + 0.5 m clearance, air draft 3 m, 2 m/s, 15 deg/s,
safe distance 50 m, 10 m cells) and a ``ship`` (draft 6 m + 1 m, air draft 40 m, 5 m/s,
3 deg/s, safe distance 0.25 NM = 463 m, 20 m cells). Traffic is placed to meet her: a
ship's track crosses her straight track where she would be after a given fraction of it,
at that moment. Traffic sails straight, in water deep enough for it. The grid holds the way
round a spit or to another span (``mission.chart.detour_box_m``), which the planner must
find for herself.

``real_water_scenarios(enc)`` returns scenario dicts (``scenario.parse_scenario``), the
chart at ``enc``; ``usv-guidance evaluate real-water --chart .../US4MD81M.000`` runs them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from usv_guidance.geo import LocalFrame
from usv_guidance.geometry import bearing_deg


@dataclass(frozen=True)
class Boat:
    name: str
    draft_m: float
    ukc_m: float
    air_draft_m: float
    speed_mps: float
    turn_rate_deg_s: float
    accel_mps2: float
    safe_distance_m: float
    collision_distance_m: float
    cell_size_m: float
    dt_s: float


USV = Boat("usv", 0.5, 0.5, 3.0, 2.0, 15.0, 0.5, 50.0, 5.0, 10.0, 1.0)
SHIP = Boat("ship", 6.0, 1.0, 40.0, 5.0, 3.0, 0.1, 463.0, 50.0, 20.0, 2.0)
TRAFFIC_SPEED_MPS = 5.0

# (name, kind, boat, start, goal, waypoints, traffic): traffic is (course over ground deg, speed m/s,
# the fraction of her straight passage at which it crosses her track)
PASSAGES = [
    ("usv-harbour-fishing-creek", "harbour", USV, (38.9050, -76.4300), (38.9164, -76.4542), (), ()),
    ("usv-harbour-kent-island", "harbour", USV, (38.9750, -76.3600), (38.9871, -76.3422), (), ()),
    ("usv-harbour-poplar-north-access", "harbour", USV, (38.8000, -76.4000), (38.7983, -76.3690), (), ()),
    ("usv-harbour-poplar-south-access", "harbour", USV, (38.7400, -76.4000), (38.7395, -76.3780), (), ()),
    ("usv-harbour-herring-bay", "harbour", USV, (38.7800, -76.5200), (38.7674, -76.5504), (), ()),
    ("usv-channel-south", "channel", USV, (38.9600, -76.3950), (38.8800, -76.4000), (), ()),
    ("usv-channel-head-on", "channel", USV, (38.8800, -76.4000), (38.9600, -76.3950), (), ((181.0, 5.0, 0.3),)),
    ("usv-channel-overtaken", "channel", USV, (38.9600, -76.3950), (38.8800, -76.4000), (), ((182.0, 5.0, 0.25),)),
    ("usv-bridge-chesapeake-span", "bridge", USV, (38.9800, -76.3820), (38.9985, -76.3820), (), ()),
    ("usv-bridge-eastern-span", "bridge", USV, (38.9800, -76.3584), (38.9985, -76.3584), (), ()),
    ("usv-crossing-one-ship", "crossing", USV, (38.9307, -76.4269), (38.9380, -76.3694), (), ((180.0, 5.0, 0.45),)),
    ("usv-crossing-two-ships", "crossing", USV, (38.9307, -76.4269), (38.9380, -76.3694), (),
     ((180.0, 5.0, 0.35), (2.0, 5.0, 0.55))),
    ("usv-spit-bloody-point", "shoal", USV, (38.8700, -76.3950), (38.8750, -76.3250), (), ()),
    ("usv-shoal-thomas-point", "shoal", USV, (38.9298, -76.4282), (38.8807, -76.4770), (), ()),
    ("usv-shoal-tolly-point", "shoal", USV, (38.9008, -76.4483), (38.9105, -76.3909), (), ()),
    ("usv-shoal-eastern-bay", "shoal", USV, (38.8920, -76.2958), (38.9004, -76.2318), (), ()),
    ("ship-channel-south", "channel", SHIP, (38.9600, -76.3950), (38.7700, -76.4500), (), ()),
    ("ship-channel-head-on", "channel", SHIP, (38.8500, -76.4000), (38.9600, -76.3950), (), ((181.0, 5.0, 0.5),)),
    ("ship-bridge-chesapeake-span", "bridge", SHIP, (38.9600, -76.3950), (38.9985, -76.3820), (), ()),
    ("ship-bridge-not-the-eastern-span", "bridge", SHIP, (38.9748, -76.3628), (38.9985, -76.3600), (), ()),
    ("ship-crossing-one-ship", "crossing", SHIP, (38.9205, -76.4285), (38.9306, -76.3852), (), ((180.0, 5.0, 0.5),)),
    ("ship-shoal-bloody-point-bar", "shoal", SHIP, (38.8313, -76.3457), (38.8056, -76.4108), (), ()),
    ("ship-shoal-eastern-bay", "shoal", SHIP, (38.8407, -76.3314), (38.8785, -76.2464), (), ()),
    ("ship-shoal-poplar-island", "shoal", SHIP, (38.7418, -76.4268), (38.8123, -76.3801), (), ()),
]


def meeting_track_deg(frame: LocalFrame, start_m, goal_m, boat: Boat, cog_deg: float, speed_mps: float, fraction: float,
                      beyond: float = 1.0):
    """(start_deg, goal_deg) of a straight ship that is where she would be after ``fraction``
    of her straight passage, at that moment, on course ``cog_deg``; it sails on ``beyond`` times
    as far again."""
    px = start_m[0] + fraction * (goal_m[0] - start_m[0])
    py = start_m[1] + fraction * (goal_m[1] - start_m[1])
    t = fraction * math.hypot(goal_m[0] - start_m[0], goal_m[1] - start_m[1]) / boat.speed_mps
    vx, vy = speed_mps * math.sin(math.radians(cog_deg)), speed_mps * math.cos(math.radians(cog_deg))
    a = frame.enu2geodetic(px - vx * t, py - vy * t)
    b = frame.enu2geodetic(px + beyond * vx * t, py + beyond * vy * t)
    return [round(a[0], 6), round(a[1], 6)], [round(b[0], 6), round(b[1], 6)]


def real_water_scenarios(enc: str) -> list[dict]:
    """The suite's scenario dicts, sailing in the chart cell ``enc`` (US4MD81M.000)."""
    out = []
    for name, kind, boat, start, goal, waypoints, traffic in PASSAGES:
        frame = LocalFrame(*start)
        s_m, g_m = (0.0, 0.0), frame.geodetic2enu(*goal)
        straight_m = math.hypot(*g_m)
        own = {"name": boat.name, "start_deg": list(start), "goal_deg": list(goal), "speed_mps": boat.speed_mps,
               "max_turn_rate_deg_s": boat.turn_rate_deg_s, "max_accel_mps2": boat.accel_mps2,
               "heading_deg": float(bearing_deg(g_m[0], g_m[1]))}
        if waypoints:
            own["waypoints_deg"] = [list(w) for w in waypoints]
        vessels = [own]
        for k, (cog, speed, fraction) in enumerate(traffic):
            a, b = meeting_track_deg(frame, s_m, g_m, boat, cog, speed, fraction)
            vessels.append({"name": f"ship{k + 1}", "start_deg": a, "goal_deg": b, "speed_mps": speed,
                            "guidance": "straight", "mmsi": 366000001 + k, "heading_deg": cog})
        out.append({
            "name": name, "description": f"{kind}: {boat.name} {straight_m / 1000:.1f} km straight"
                                         + (f", {len(traffic)} ship(s)" if traffic else ""),
            "dt_s": boat.dt_s, "max_time_s": round(4.0 * straight_m / boat.speed_mps + 600.0),
            "safe_distance_m": boat.safe_distance_m, "collision_distance_m": boat.collision_distance_m,
            "chart": {"enc": [str(enc)], "draft_m": boat.draft_m, "ukc_m": boat.ukc_m, "air_draft_m": boat.air_draft_m,
                      "cell_size_m": boat.cell_size_m},
            "vessel": vessels,
        })
    return out
