"""What a vessel decided, in an operator's words -- one wording for the daemon's STATUSTEXTs
and log and for the simulator's ``-v`` log, so that a decision reads the same at sea and
on the bench ("head-on with 257000001: alter to starboard; starboard 75 deg, CPA 206 m")."""

from __future__ import annotations

import math

from usv_guidance.geometry import wrap_deg_180


def counted(n: int, noun: str) -> str:
    """"1 waypoint", "2 waypoints", "0 exclusion zones"."""
    return f"{n} {noun if n == 1 else noun + 's'}"


def decision_text(own, sp) -> str:
    """What the setpoint ``sp`` does to the own ship ``own`` (``OwnShip``): "starboard 35
    deg, CPA 62 m", "course kept, slow to 1.2 m/s"."""
    turn = wrap_deg_180(sp.heading_deg - own.heading_deg)
    parts = ["course kept" if abs(turn) < 2.0 else f"{'starboard' if turn > 0 else 'port'} {abs(turn):.0f} deg"]
    if sp.speed_mps < own.speed_mps - 0.1:
        parts.append("stop" if sp.speed_mps < 0.05 else f"slow to {sp.speed_mps:.1f} m/s")
    if math.isfinite(sp.predicted_cpa_m):
        parts.append(f"CPA {sp.predicted_cpa_m:.0f} m")
    return ", ".join(parts)


def encounter_text(ev, decision: str = "") -> str:
    """An encounter event (``EncounterEvent``): the meeting, the rule's action and what was
    decided (longer than 50 characters, a STATUSTEXT goes out in MAVLink 2 chunks:
    ``outbound.statustexts``)."""
    if not ev.started:
        return f"clear of {ev.other} ({ev.type})"
    text = f"{ev.type} with {ev.other}: {ev.action}"
    return f"{text}; {decision}" if decision else text
