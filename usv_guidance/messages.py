"""Small frozen messages passed between the parts (units in every field name)."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class OwnShip:
    """The own ship's state in the local frame."""

    east_m: float
    north_m: float
    heading_deg: float
    speed_mps: float
    t_s: float = 0.0


@dataclass(frozen=True)
class Target:
    """Another vessel as a tracker reports it: position now, course and speed over ground."""

    target_id: str
    east_m: float
    north_m: float
    cog_deg: float
    sog_mps: float
    mmsi: int | None = None
    radius_m: float = 0.0   # half the hull's larger dimension, when known: added to the safe distance
    fixed_s: float | None = None   # when her latest report was made (a tracker's); None: seen as she is now


@dataclass(frozen=True)
class EncounterEvent:
    """An encounter started, re-opened, escalated (Rule 17) or ended; ``type`` and ``action``
    are COLREGS words. ``kind`` is ``start``, ``reopen`` (the same meeting again: its class
    is kept), ``rule17`` (a stand-on vessel's stage changed) or ``end``."""

    t_s: float
    other: str
    type: str
    action: str
    kind: str
    range_m: float
    cpa_m: float
    tcpa_s: float

    @property
    def started(self) -> bool:
        return self.kind != "end"

    def describe(self) -> str:
        verb = {"end": "ended: ", "reopen": "re-opened: ", "rule17": ""}.get(self.kind, "")
        return (
            f"{verb}{self.type} with {self.other}: {self.action} "
            f"(range {self.range_m:.1f} m, CPA {self.cpa_m:.1f} m in {self.tcpa_s:.1f} s)"
        )


@dataclass(frozen=True)
class Move:
    """What a planner decided for the next control step.

    ``mode`` is one of ``global`` (Eq. 14 = 0: following the goal / global path),
    ``local`` (Eq. 14 = 1: avoiding another vessel), ``arrived``, ``stuck`` (the
    planner cannot make progress and says so honestly) or ``blocked`` (no
    collision-free move exists this step; the vessel holds position). ``backing_out``:
    found inside the rocks' margin (a late command, a current, a poor fix), the move
    takes her out of it by the shortest way to open water (still Eq. 14 = 0: ``global``).
    ``discrimination`` is the paper's v_status: true while escaping a local minimum.
    """

    target_east_m: float
    target_north_m: float
    heading_deg: float
    speed_mps: float
    mode: str
    reason: str = ""
    discrimination: bool = False
    potential: float = float("nan")
    events: tuple[EncounterEvent, ...] = field(default=())
    rule: str = ""                   # the rule or behaviour that decided a local move
    rule_target: str = ""            # the vessel it is about
    predicted_cpa_m: float = float("nan")   # closest approach to the nearest vessel, as decided
    backing_out: bool = False        # found inside the rocks' margin, she is backing out of it (mode global)
