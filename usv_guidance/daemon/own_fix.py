"""The own ship's position as the daemon believes it: the last plausible GLOBAL_POSITION_INT
(``plausibility.PositionGate``), her heading (the fix's, else its course over ground) and
whether a fix has come since the last control step. Pure: told the fix and its time."""

from __future__ import annotations

from usv_guidance.daemon import inbound
from usv_guidance.daemon.plausibility import PositionGate


class OwnFix:
    def __init__(self, cruise_speed_mps: float) -> None:
        self.gate = PositionGate(cruise_speed_mps)
        self.fix: inbound.OwnFix | None = None
        self.heading_deg = 0.0
        self.fresh = False          # a fix came since the last control step

    def reset(self) -> None:
        """The autopilot restarted: its last fix, and the gate's track, mean nothing now."""
        self.fix = None
        self.gate.reset()

    def on_fix(self, fix: inbound.OwnFix, local_s: float) -> str:
        """"duplicate" (not newer than the last), "jump" (refused), "confirmed" (a jump the
        fixes since agree on: believed) or "ok"."""
        if self.fix is not None and fix.time_boot_ms <= self.fix.time_boot_ms:
            return "duplicate"
        verdict = self.gate.check(local_s, fix.lat_deg, fix.lon_deg, fix.speed_mps)
        if verdict == "jump":
            return verdict
        self.fix = fix
        self.fresh = True
        if fix.heading_deg is not None:
            self.heading_deg = fix.heading_deg
        elif fix.cog_deg is not None:
            self.heading_deg = fix.cog_deg
        return verdict if verdict == "confirmed" else "ok"

    @property
    def last_jump_m(self) -> float:
        return self.gate.last_jump_m
