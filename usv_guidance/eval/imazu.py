"""The Imazu problem (Imazu 1987; 22 cases as tabulated by Sawada et al. 2021, J. Mar.
Sci. Technol.): the standard encounter set, as scenarios.

The table is ``data/imazu_cases.txt``, with this note. Positions in NM with x = north, y = east; headings in degrees clockwise from north;
speed 3.0 = the own ship's speed. The own ship starts at (-6, 0) heading 0 for its
goal at (6, 0); holding course and speed, every ship reaches (0, 0) at the same
moment as the own ship (the 2.1 ships, overtaken, start 4.2 NM out). Published
copies repeat case 5 as case 8 and case 15 as case 22; they are kept, so that the
numbering matches the literature. Targets hold course and speed (``straight``): the
own ship copes alone, Rule 17 included when it is the stand-on vessel.

Scales (``scales``): ship (1 NM = 1852 m, 5 m/s), usv (a 60 m "NM", 2 m/s) and model (the
paper's 1 m cells and knots). Safe distance 0.5 NM, collision distance 0.1 NM; no horizon is
written into the scenarios: the planner derives its own.
"""

from __future__ import annotations

import re

from usv_guidance.eval.scales import SCALES, Scale

def _table() -> str:
    from importlib import resources

    return (resources.files("usv_guidance") / "data" / "imazu_cases.txt").read_text(encoding="utf-8")



def cases() -> dict[int, list[tuple[float, float, float, float]]]:
    out = {}
    for line in _table().splitlines():
        if not line.strip() or line.startswith("#"):
            continue
        num, rest = line.split(None, 1)
        ships = []
        for part in rest.split("|"):
            m = re.match(r"\s*\(([-\d.]+),([-\d.]+)\)\s+([-\d.]+)\s+([\d.]+)\s*$", part)
            ships.append(tuple(float(v) for v in m.groups()))
        out[int(num)] = ships
    return out


def imazu_scenarios(scale: Scale = SCALES["ship"], planner: str = "lsda-apf") -> list[dict]:
    """The 22 cases as scenario dicts (``scenario.parse_scenario`` takes them)."""
    nm, v = scale.nm_m, scale.own_speed_mps
    half = 7.5 * nm
    cells = int(round(2 * half / scale.cell_size_m))
    out = []
    for num, ships in cases().items():
        vessels = [{"name": "OWN", "start_m": [0.0, -6 * nm], "goal_m": [0.0, 6 * nm], "speed_mps": v,
                    "heading_deg": 0.0, "guidance": planner, "max_turn_rate_deg_s": scale.max_turn_rate_deg_s,
                    "max_accel_mps2": scale.max_accel_mps2}]
        for k, (x, y, heading, speed) in enumerate(ships, start=1):
            vessels.append({"name": f"T{k}", "start_m": [y * nm, x * nm], "heading_deg": heading % 360.0,
                            "speed_mps": v * speed / 3.0, "guidance": "straight"})
        out.append({"name": f"imazu-{num:02d}", "description": f"Imazu case {num} at {scale.name} scale", "dt_s": scale.dt_s, "max_time_s": 3.0 * 12 * nm / v,
                    "safe_distance_m": scale.safe_distance_nm * nm,
                    "collision_distance_m": scale.collision_distance_nm * nm,
                    "grid": {"cell_size_m": scale.cell_size_m, "width": cells, "height": cells,
                             "origin_m": [-half, -half]},
                    "vessel": vessels})
    return out
