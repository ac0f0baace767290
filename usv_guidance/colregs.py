"""COLREGS encounter rules (Rules 13-17) and closest-approach geometry.

Sector limits (degrees of relative bearing, 0 = dead ahead, clockwise):

* **head-on** (Rule 14): each vessel sees the other within ``HEAD_ON_HALF_SECTOR_DEG``
  (15) of its own bow. Rule 14 speaks of "ahead or nearly ahead" on "reciprocal or
  nearly reciprocal courses"; 15 deg on both bows is the usual reading and keeps a
  potential-field path that wiggles by a few degrees in the head-on class.
* **overtaking** (Rule 13): the own ship comes up from more than 22.5 deg abaft the
  target's beam, i.e. the own ship lies in the target's stern sector
  (112.5, 247.5), and the target lies forward of the own ship's beams.
* **overtaken**: the mirror case (the target is in the own ship's stern sector).
* **crossing give-way** (Rule 15): otherwise, target on the starboard side,
  relative bearing in (0, 112.5].
* **crossing stand-on** (Rule 15/17): otherwise, target on the port side.

Actions: head-on, overtaking and give-way alter course to starboard (give-way may
slow instead when no starboard heading clears); stand-on and overtaken keep
course and speed until Rule 17 applies: (a)(ii) they may act once the give-way
vessel is plainly not acting, (b) they must act once she alone can no longer
avoid collision (``encounters`` and ``timing`` say when).
"""

from __future__ import annotations

from enum import Enum

import numpy as np

from usv_guidance.geometry import bearing_deg, wrap_deg_180, wrap_deg_360

HEAD_ON_HALF_SECTOR_DEG = 15.0
STERN_SECTOR_DEG = (112.5, 247.5)


class EncounterType(str, Enum):
    HEAD_ON = "head-on"
    OVERTAKING = "overtaking"
    OVERTAKEN = "overtaken"
    CROSSING_GIVE_WAY = "crossing-give-way"
    CROSSING_STAND_ON = "crossing-stand-on"

    def __str__(self) -> str:
        return self.value

    @property
    def sided(self) -> bool:
        """Rules 14 and 15 fix the side: head-on and crossing give-way meetings forbid a turn to
        port until the other is finally past, and end only with her abaft the beam."""
        return self in (EncounterType.HEAD_ON, EncounterType.CROSSING_GIVE_WAY)


class Action(str, Enum):
    STARBOARD = "alter to starboard"
    SLOW = "slow down"
    KEEP = "keep course and speed"
    RULE17_MAY = "rule 17(a)(ii): give-way not acting, may act"
    RULE17_MUST = "rule 17(b): must act"

    def __str__(self) -> str:
        return self.value


def relative_bearing_deg(own_east_m, own_north_m, own_heading_deg, tgt_east_m, tgt_north_m):
    """Relative bearing of a target from the own ship's bow, [0, 360), clockwise.

    Eq. (3) combines the arctangent of the position difference with the own
    heading; written in the nautical convention it is the bearing to the target
    minus the own heading.
    """
    # Eq. (3): phi = atan((x_obs - x_usv) / (y_obs - y_usv)) - phi_usv (nautical form)
    return wrap_deg_360(bearing_deg(tgt_east_m - own_east_m, tgt_north_m - own_north_m) - own_heading_deg)


def _in_stern_sector(rel_deg: float) -> bool:
    return STERN_SECTOR_DEG[0] < rel_deg < STERN_SECTOR_DEG[1]


def classify(
    own_east_m: float,
    own_north_m: float,
    own_heading_deg: float,
    own_speed_mps: float,
    tgt_east_m: float,
    tgt_north_m: float,
    tgt_cog_deg: float,
    tgt_sog_mps: float,
) -> EncounterType:
    """Encounter class of the own ship with respect to one target (see module docstring)."""
    beta = relative_bearing_deg(own_east_m, own_north_m, own_heading_deg, tgt_east_m, tgt_north_m)
    beta_t = relative_bearing_deg(tgt_east_m, tgt_north_m, tgt_cog_deg, own_east_m, own_north_m)
    if abs(wrap_deg_180(beta)) <= HEAD_ON_HALF_SECTOR_DEG and abs(wrap_deg_180(beta_t)) <= HEAD_ON_HALF_SECTOR_DEG:
        return EncounterType.HEAD_ON
    if _in_stern_sector(beta_t) and not _in_stern_sector(beta) and own_speed_mps > tgt_sog_mps:
        return EncounterType.OVERTAKING
    if _in_stern_sector(beta) and not _in_stern_sector(beta_t) and tgt_sog_mps > own_speed_mps:
        return EncounterType.OVERTAKEN
    if beta <= STERN_SECTOR_DEG[0]:
        return EncounterType.CROSSING_GIVE_WAY
    return EncounterType.CROSSING_STAND_ON


def is_stand_on(kind: EncounterType) -> bool:
    """The other vessel is to keep out of the way (Rules 13 and 15): the own ship stands on (Rule 17)."""
    return kind in (EncounterType.CROSSING_STAND_ON, EncounterType.OVERTAKEN)


def planned_action(kind: EncounterType) -> Action:
    """The first action the rules ask of the own ship for an encounter class."""
    if is_stand_on(kind):
        return Action.KEEP
    return Action.STARBOARD


def cpa_tcpa(rel_east_m, rel_north_m, rel_ve_mps, rel_vn_mps, horizon_s: float = np.inf):
    """Distance and time of closest approach for relative position/velocity (vectorised).

    ``rel_*`` are the target's position and velocity minus the own ship's. The
    returned time is signed: negative once the closest approach has passed (the
    range is opening). The distance is taken at that time clamped to
    ``[0, horizon_s]``, so a passed approach reports the present range; with zero
    relative speed the closest approach is the present range at time 0 (never an
    infinity).
    """
    if all(isinstance(x, (int, float)) for x in (rel_east_m, rel_north_m, rel_ve_mps, rel_vn_mps)):
        # one pair (the simulator's collision checks, per step and pair): the same arithmetic
        # in plain floats, without four array conversions and a clip
        v2 = rel_ve_mps * rel_ve_mps + rel_vn_mps * rel_vn_mps
        t = -(rel_east_m * rel_ve_mps + rel_north_m * rel_vn_mps) / v2 if v2 > 1e-12 else 0.0
        tc = min(max(t, 0.0), horizon_s)
        return float(np.hypot(rel_east_m + rel_ve_mps * tc, rel_north_m + rel_vn_mps * tc)), float(t)
    rx = np.asarray(rel_east_m, dtype=float)
    ry = np.asarray(rel_north_m, dtype=float)
    vx = np.asarray(rel_ve_mps, dtype=float)
    vy = np.asarray(rel_vn_mps, dtype=float)
    v2 = vx * vx + vy * vy
    moving = v2 > 1e-12
    t = np.where(moving, -(rx * vx + ry * vy) / np.where(moving, v2, 1.0), 0.0)
    tc = np.clip(t, 0.0, horizon_s)
    cpa = np.hypot(rx + vx * tc, ry + vy * tc)
    if np.ndim(cpa) == 0:
        return float(cpa), float(t)
    return cpa, t
