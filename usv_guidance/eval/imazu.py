"""The Imazu problem (Imazu 1987; 22 cases as tabulated by Sawada et al. 2021, J. Mar.
Sci. Technol.): the standard encounter set, as scenarios.

The table is ``data/imazu_cases.txt``, with this note. Positions in NM with x = north, y = east; headings in degrees clockwise from north;
speed 3.0 = the own ship's speed. The own ship starts at (-6, 0) heading 0 for its
goal at (6, 0); holding course and speed, every ship reaches (0, 0) at the same
moment as the own ship (the 2.1 ships, overtaken, start 4.2 NM out). Published
copies repeat case 5 as case 8 and case 15 as case 22; they are kept, so that the
numbering matches the literature. Targets hold course and speed (``straight``): the
own ship copes alone, Rule 17 included when it is the stand-on vessel.

Scale (``ImazuScale``): 1 NM = 1852 m, own speed 5 m/s (about 10 kn), safe distance
0.5 NM, collision distance 0.1 NM, Eq. (14) look-ahead 600 s, 100 m cells, a control
step of 10 s (ships move 50 m in it), turn rate 3 deg/s and 0.1 m/s^2 for a ship.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

NM_M = 1852.0

def _table() -> str:
    from importlib import resources

    return (resources.files("usv_guidance") / "data" / "imazu_cases.txt").read_text(encoding="utf-8")



@dataclass(frozen=True)
class ImazuScale:
    nm_m: float = NM_M
    own_speed_mps: float = 5.0
    safe_distance_nm: float = 0.5
    collision_distance_nm: float = 0.1
    lookahead_s: float = 600.0
    cell_size_m: float = 100.0
    dt_s: float = 10.0
    max_turn_rate_deg_s: float = 3.0
    max_accel_mps2: float = 0.1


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


def imazu_scenarios(scale: ImazuScale = ImazuScale(), planner: str = "lsda-apf") -> list[dict]:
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
        out.append({"name": f"imazu-{num:02d}", "dt_s": scale.dt_s, "max_time_s": 3.0 * 12 * nm / v,
                    "safe_distance_m": scale.safe_distance_nm * nm,
                    "collision_distance_m": scale.collision_distance_nm * nm, "lookahead_s": scale.lookahead_s,
                    "grid": {"cell_size_m": scale.cell_size_m, "width": cells, "height": cells,
                             "origin_m": [-half, -half]},
                    "vessel": vessels})
    return out
