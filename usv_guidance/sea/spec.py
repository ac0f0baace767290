"""A scenario's ``[sea]`` table: the imperfect world a run sails in.

Every key is optional; a ``[sea]`` table with none gives a real ship's AIS picture and a
hull that answers more slowly than its model. Without the table the world is perfect (every
vessel sees every other's true position, course and speed; the hull is its model)::

    # --8<-- [start:sea_keys]
    [sea]
    seed = 7                     # the run's chance: the same seed, the same sea
    ais_class_b_fraction = 0.3   # targets with a Class B (CS) transponder: 30 s, 3 min under 2 kn
    ais_position_sigma_m = 10.0  # AIS position noise (1 sigma, each axis)
    ais_cog_sigma_deg = 2.0      # COG noise
    ais_sog_sigma_mps = 0.1      # SOG noise
    ais_loss_fraction = 0.05     # reports lost (each receiver on its own)
    ais_latency_min_s = 1.0      # a report reaches the planner this much after its fix ...
    ais_latency_max_s = 3.0      # ... up to this (uniform); it keeps its own time stamp
    ais_time_factor = 1.0        # ITU-R M.1371's intervals x this (a Froude model's sensors)
    ais_speed_factor = 1.0       # ... chosen for her speed x this (the speed a model stands for)
    gnss_sigma_m = 1.5           # the own position fix's noise (1 sigma, each axis)
    gnss_rate_hz = 5.0           # the own fixes: the planner reads the newest
    turn_rate_factor = 0.6       # the real hull turns at this x the model's rate ...
    accel_factor = 0.6           # ... and speeds up or slows at this x its acceleration
    current_mps = 0.0            # a current setting toward current_toward_deg
    current_toward_deg = 0.0
    leeway_mps = 0.0             # wind drift (leeway) toward leeway_toward_deg
    leeway_toward_deg = 0.0
    # --8<-- [end:sea_keys]

The defaults are the conditions of the at-sea study (issue 29): Class A and B per ITU-R
M.1371-5 with 30 % Class B, GNSS-grade AIS positions (10 m), 2 deg COG, 0.1 m/s SOG, 5 %
lost, 1-3 s late; own GNSS 1.5 m at 5 Hz; a hull at 60 % of its model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields



@dataclass(frozen=True)
class SeaSpec:
    seed: int = 0
    ais_class_b_fraction: float = 0.3
    ais_position_sigma_m: float = 10.0
    ais_cog_sigma_deg: float = 2.0
    ais_sog_sigma_mps: float = 0.1
    ais_loss_fraction: float = 0.05
    ais_latency_min_s: float = 1.0
    ais_latency_max_s: float = 3.0
    ais_time_factor: float = 1.0
    ais_speed_factor: float = 1.0
    gnss_sigma_m: float = 1.5
    gnss_rate_hz: float = 5.0
    turn_rate_factor: float = 0.6
    accel_factor: float = 0.6
    current_mps: float = 0.0
    current_toward_deg: float = 0.0
    leeway_mps: float = 0.0
    leeway_toward_deg: float = 0.0

    @property
    def drift_mps(self) -> tuple[float, float]:
        """(east, north) of the current and the leeway together: how the water and the wind carry
        the own hull over the ground, beyond her own way through the water."""
        e = n = 0.0
        for speed, toward in ((self.current_mps, self.current_toward_deg), (self.leeway_mps, self.leeway_toward_deg)):
            rad = math.radians(toward)
            e += speed * math.sin(rad)
            n += speed * math.cos(rad)
        return e, n

    def to_table(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


_FRACTIONS = {"ais_class_b_fraction", "ais_loss_fraction"}
_FACTORS = {"ais_time_factor", "ais_speed_factor", "turn_rate_factor", "accel_factor", "gnss_rate_hz"}
_DIRECTIONS = {"current_toward_deg", "leeway_toward_deg"}


def parse_sea(r, table) -> SeaSpec:
    """``table`` (a scenario's ``[sea]``) as a ``SeaSpec``; ``r`` is the scenario reader, whose
    ``fail`` names the field (``sea.ais_loss_fraction: must be ...``)."""
    if not isinstance(table, dict):
        raise r.fail("sea", "must be a table")
    known = {f.name for f in fields(SeaSpec)}
    r.keys(table, known, "sea")
    values: dict = {}
    for key, value in table.items():
        where = f"sea.{key}"
        if key == "seed":
            values[key] = r.integer(table, key, where, minimum=0)
            continue
        if key in _FRACTIONS:
            values[key] = r.number(table, key, where, minimum=0.0, maximum=1.0)
        elif key in _FACTORS:
            values[key] = r.number(table, key, where, positive=True, maximum=1000.0)
        elif key in _DIRECTIONS:
            values[key] = r.number(table, key, where) % 360.0
        else:
            values[key] = r.number(table, key, where, minimum=0.0, maximum=1.0e6)
    spec = SeaSpec(**values)
    if spec.ais_latency_max_s < spec.ais_latency_min_s:
        raise r.fail("sea.ais_latency_max_s", f"must be at least ais_latency_min_s ({spec.ais_latency_min_s:g})")
    return spec
