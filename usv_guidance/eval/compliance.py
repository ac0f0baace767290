"""COLREGS compliance of each encounter, judged from the track as an examiner would.

* alter to starboard (head-on, give-way, overtaking, Rule 17): between the start of
  the encounter and the closest approach, the heading turns to starboard by at
  least ``MIN_ALTERATION_DEG`` (10) -- or, for a give-way vessel, the speed drops by
  at least a third ("starboard or slow") -- and never more than 5 deg to port of
  the course held when it began (never to port across a target's bow);
* keep course and speed (stand-on, overtaken): until Rule 17 applies (or the
  closest approach), the heading stays within 2 deg and the speed within 0.2 m/s.
"""

from __future__ import annotations

from usv_guidance.geometry import wrap_deg_180

MIN_ALTERATION_DEG = 10.0


def _window(track: list, t0: float, t1: float) -> list:
    return [r for r in track if t0 <= r[0] <= t1] or [min(track, key=lambda r: abs(r[0] - t0))]


def encounter_compliance(vessel: dict, t_cpa_by_other: dict[str, float]) -> list[dict]:
    """One verdict per encounter of a vessel of ``SimResult.to_json()['vessels']``."""
    track = vessel["track"]
    events = vessel["encounters"]
    out = []
    for k, ev in enumerate(events):
        if ev["event"] != "start" or ev["action"].startswith("rule 17"):
            continue
        other = ev["other"]
        t0 = ev["t_s"]
        later = [e for e in events[k + 1:] if e["other"] == other]
        t_end = next((e["t_s"] for e in later if e["event"] == "end"), track[-1][0])
        t_rule17 = next((e["t_s"] for e in later if e["action"].startswith("rule 17")), None)
        t_cpa = t_cpa_by_other.get(other, t_end)
        rows = _window(track, t0, max(t0, min(t_end, t_cpa)))
        h0, v0 = rows[0][3], rows[0][4]
        turns = [float(wrap_deg_180(r[3] - h0)) for r in rows]
        speeds = [r[4] for r in rows]
        if ev["action"] == "keep course and speed":
            until = min(x for x in (t_rule17, t_end, t_cpa) if x is not None)
            held = _window(track, t0, until)
            ok = all(abs(float(wrap_deg_180(r[3] - h0))) <= 2.0 and abs(r[4] - v0) <= 0.2 for r in held)
            detail = "held course and speed" if ok else "changed course or speed as stand-on"
            if t_rule17 is not None:
                detail += f"; rule 17 at {t_rule17:.0f} s"
        else:
            turned = max(turns) >= MIN_ALTERATION_DEG
            slowed = ev["type"] == "crossing-give-way" and min(speeds) <= (2.0 / 3.0) * v0
            to_port = min(turns) < -5.0
            ok = (turned or slowed) and not to_port
            detail = ("turned to port" if to_port else
                      f"altered {max(turns):.0f} deg to starboard" if turned else
                      "slowed down" if slowed else "did not alter")
        out.append({"t_s": t0, "other": other, "type": ev["type"], "action": ev["action"], "compliant": ok,
                    "detail": detail})
    return out
