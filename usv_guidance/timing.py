"""Scale-free timing of the COLREGS layer: every time threshold from what the vessel is.

Nothing here is counted in control steps and nothing is tuned to one size of boat. The
thresholds come from the safe distance m, the own ship's speed v, its turn rate r,
and (through the closing speed) the targets' speeds. The same
``Guidance`` therefore decides alike at 10 Hz in the daemon and at 1 Hz in the
simulator, and alike for a 2 m survey USV and a 200 m ship.

The unit of time is the **manoeuvre time** ``T_m`` -- how long the own ship needs to
open a closest approach of 0 to m by a substantial alteration::

    T_m = 60 deg / r  +  m / v

A 60 deg alteration at the full turn rate takes 60/r seconds; it changes the own
velocity by exactly v (the chord of a 60 deg arc of radius v), so once it is made the
relative track moves sideways at about v and needs m / v to open by m. From ``T_m``:

* ``horizon_s`` = 3 T_m -- Eq. (14)'s t: the give-way vessel acts when the target is
  ``m + v_close * t`` away, leaving three manoeuvre times: "early" (Rule 16).
  A 5 m/s ship (m = 926 m, r = 3 deg/s) gets 615 s; a 2 m/s USV (m = 30 m,
  r = 15 deg/s) 57 s; the paper's 1 kn models (m = 3 m, r = 90 deg/s) 20 s.
* ``prediction_s`` = the horizon, and never under 3 T_m: how far ahead each candidate
  manoeuvre is simulated (a horizon set shorter than the vessel needs to judge a
  manoeuvre must not blind the decision).
* ``rule17_may_s`` = 2 T_m -- Rule 17(a)(ii): with the closest approach still under m
  and this near, a give-way vessel that has held course and speed is plainly not
  acting, and the stand-on vessel may manoeuvre.
* ``rule17_must_s`` = 1.25 T_m -- Rule 17(b): the last moment at which the stand-on
  vessel's own full alteration still opens the closest approach to m, with a quarter of
  margin for the approximations of T_m. From here it must act. ``T_m`` assumes the
  alteration moves the relative track sideways at about v; a ship overtaking from astern
  at a small closing speed closes *faster* as the own ship turns away, so the last moment
  is also measured directly (``kinematics.escape_cpa_m``): Rule 17(b) holds once the best
  full alteration, begun now at the full turn rate, opens the closest approach to no more
  than ``SafetyMargins.last_moment`` (1.25) x m.
* ``give_way_grace_s`` = T_m / 2 -- how long a give-way vessel is watched before it is
  judged "not acting": half a manoeuvre time shows the start of any alteration.
* ``clear_s`` = 60 deg / r -- how long "past and clear" must hold before an encounter
  ends: the time of one alteration, so a boat turning back to its course cannot close
  and re-open an encounter within one turn.
* ``stall_s`` = 360 deg / r + 8 ring radii / v -- a trapped boat circles; no new low of
  the potential within one full circle and eight candidate rings of sailing is a trap.

Each value may be overridden (``EncounterParams``); ``None`` means "derive it". A
horizon given without Rule 17 times stretches them with it (2/3 and 5/12 of the horizon).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

ALTERATION_DEG = 60.0      # the "substantial alteration" that defines the manoeuvre time
HORIZON_MANOEUVRES = 3.0
RULE17_MAY_MANOEUVRES = 2.0
RULE17_MUST_MANOEUVRES = 1.25


@dataclass(frozen=True)
class Timing:
    """Every time threshold of the decision layer, in seconds (see the module docstring)."""

    manoeuvre_s: float
    horizon_s: float
    prediction_s: float
    rule17_may_s: float
    rule17_must_s: float
    give_way_grace_s: float
    clear_s: float
    stall_s: float

    def describe(self) -> str:
        return (f"manoeuvre {self.manoeuvre_s:.1f} s, horizon {self.horizon_s:.1f} s, Rule 17 may "
                f"{self.rule17_may_s:.1f} s / must {self.rule17_must_s:.1f} s, clear {self.clear_s:.1f} s, "
                f"stall {self.stall_s:.1f} s")


def manoeuvre_time_s(safe_distance_m: float, speed_mps: float, turn_rate_deg_s: float) -> float:
    """``T_m``: time to open a closest approach from 0 to m by a substantial alteration."""
    return ALTERATION_DEG / turn_rate_deg_s + safe_distance_m / max(speed_mps, 1e-3)


def derive_timing(
    safe_distance_m: float,
    speed_mps: float,
    turn_rate_deg_s: float,
    *,
    ring_m: float,
    horizon_s: float | None = None,
    rule17_may_s: float | None = None,
    rule17_must_s: float | None = None,
    stall_s: float | None = None,
) -> Timing:
    """The thresholds of one vessel; any argument given overrides the derived value."""
    t_m = manoeuvre_time_s(safe_distance_m, speed_mps, turn_rate_deg_s)
    v = max(speed_mps, 1e-3)
    # a horizon given alone stretches the whole scale: Rule 17 keeps its proportion to it
    unit = t_m if horizon_s is None else horizon_s / HORIZON_MANOEUVRES
    must = RULE17_MUST_MANOEUVRES * unit if rule17_must_s is None else rule17_must_s
    may = RULE17_MAY_MANOEUVRES * unit if rule17_may_s is None else max(rule17_may_s, must)
    return Timing(
        manoeuvre_s=t_m,
        horizon_s=HORIZON_MANOEUVRES * t_m if horizon_s is None else horizon_s,
        prediction_s=max(HORIZON_MANOEUVRES * t_m, horizon_s or 0.0),
        rule17_may_s=may,
        rule17_must_s=must,
        give_way_grace_s=0.5 * t_m,
        clear_s=ALTERATION_DEG / turn_rate_deg_s,
        stall_s=(360.0 / turn_rate_deg_s + 8.0 * ring_m / v) if stall_s is None else stall_s,
    )


def steps_for(duration_s: float, dt_s: float) -> int:
    """How many control steps of ``dt_s`` cover ``duration_s`` (at least one)."""
    return max(1, int(math.ceil(duration_s / dt_s - 1e-9)))
