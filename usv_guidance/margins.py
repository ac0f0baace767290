"""Every multiple of the safe distance m the planner and the encounter book use, in one place,
each with its reason. ``MARGINS`` is the one instance the code reads."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class SafetyMargins:
    # the safety behaviour counts a closest approach under risk x m as a risk: a quarter of m to
    # spare, so that the straight-line prediction's small errors do not bring her under m
    risk: float = 1.25
    # a meeting is clear once resuming her course keeps the other beyond clear_cpa x m over the
    # horizon (the collision-risk term's "near" band ends there too) ...
    clear_cpa: float = 1.1
    # ... and the range has opened beyond clear_range x m
    clear_range: float = 1.2
    # a side rule weighs a candidate by how close it passes: 1 at a zero closest approach, 0 from
    # closeness x m out (crossing ahead far off is no breach)
    closeness: float = 3.0
    # Rule 17(b): the last moment is when the best full alteration opens the closest approach to
    # no more than last_moment x m
    last_moment: float = 1.25


MARGINS = SafetyMargins()
