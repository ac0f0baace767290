"""The three scales at which every suite runs, with nothing but the vessel changed.

A suite's geometry is written in "NM" and its times follow from the own speed, so one
case means the same encounter at every scale. No scale sets a horizon or a Rule 17
time: the planner derives them (``usv_guidance.timing``), and that is what is tested.

=======  ===========  =========  ==========  ==========  =========  ======  ====  ========
scale    1 "NM"       own speed  safe (m)    collision   turn rate  accel   cell  step
=======  ===========  =========  ==========  ==========  =========  ======  ====  ========
ship     1852 m       5 m/s      926 (0.5)   185 (0.1)   3 deg/s    0.1     100   10 s
usv      60 m         2 m/s      30          6           15 deg/s   0.5     5     1 s
model    6 m          2 kn       3           0.6         90 deg/s   1.0     1     1 s
=======  ===========  =========  ==========  ==========  =========  ======  ====  ========

``ship`` is a 10 kn ship on the classic Imazu table; ``usv`` a 2-4 m survey USV; ``model``
the paper's scale (1 m cells, knots, a 3 m safe distance, the default ``VesselLimits``).
"""

from __future__ import annotations

from dataclasses import dataclass

from usv_guidance.kinematics import MODEL_BOAT
from usv_guidance.units import KNOT_MPS, NM_M


@dataclass(frozen=True)
class Scale:
    name: str = "ship"
    nm_m: float = NM_M
    own_speed_mps: float = 5.0
    safe_distance_nm: float = 0.5
    collision_distance_nm: float = 0.1
    cell_size_m: float = 100.0
    dt_s: float = 10.0
    max_turn_rate_deg_s: float = 3.0
    max_accel_mps2: float = 0.1

    @property
    def time_factor(self) -> float:
        """Seconds here per second at ship scale: the time to sail one "NM", relative."""
        return (self.nm_m / self.own_speed_mps) / (NM_M / 5.0)


SCALES = {
    "ship": Scale(),
    "usv": Scale("usv", 60.0, 2.0, 0.5, 0.1, 5.0, 1.0, 15.0, 0.5),
    "model": Scale("model", 6.0, 2.0 * KNOT_MPS, 0.5, 0.1, 1.0, 1.0, MODEL_BOAT.max_turn_rate_deg_s, MODEL_BOAT.max_accel_mps2),
}
