"""The own ship's position as the daemon believes it: the last plausible GLOBAL_POSITION_INT
(``plausibility.PositionGate``), her heading (the fix's, else its course over ground) and
whether a fix has come since the last control step. Pure: told the fix and its time."""

from __future__ import annotations

from collections import deque

from usv_guidance.daemon import inbound
from usv_guidance.daemon.plausibility import PositionGate


class OwnFix:
    KEEP = 50                       # accepted fixes remembered for ``withdraw_after`` (10 s at 5 Hz)

    def __init__(self, cruise_speed_mps: float) -> None:
        self.gate = PositionGate(cruise_speed_mps)
        self.fix: inbound.OwnFix | None = None
        self.heading_deg = 0.0
        self.fresh = False          # a fix came since the last control step
        # the last accepted fixes, each with the gate's state before it, newest last
        self._accepted: deque[tuple[inbound.OwnFix, tuple | None, float]] = deque(maxlen=self.KEEP)

    def reset(self) -> None:
        """The autopilot restarted: its last fix, and the gate's track, mean nothing now."""
        self.fix = None
        self.gate.reset()
        self._accepted.clear()

    def withdraw_after(self, time_boot_ms: int) -> int:
        """Fixes stamped after ``time_boot_ms`` were stamped ahead of the autopilot's time (the
        clock saw it, ``AutopilotClock`` "back"): forget them, as if never accepted; the last
        fix and the gate's track are the ones before them. Returns how many."""
        withdrawn = 0
        while self._accepted and self._accepted[-1][0].time_boot_ms > time_boot_ms:
            _, gate_last, heading = self._accepted.pop()
            self.gate.last = gate_last
            self.heading_deg = heading
            withdrawn += 1
        if withdrawn:
            self.fix = self._accepted[-1][0] if self._accepted else None
        return withdrawn

    def on_fix(self, fix: inbound.OwnFix, local_s: float) -> str:
        """"duplicate" (not newer than the last), "jump" (refused), "confirmed" (a jump the
        fixes since agree on: believed) or "ok"."""
        if self.fix is not None and fix.time_boot_ms <= self.fix.time_boot_ms:
            return "duplicate"
        gate_before, heading_before = self.gate.last, self.heading_deg
        verdict = self.gate.check(local_s, fix.lat_deg, fix.lon_deg, fix.speed_mps)
        if verdict == "jump":
            return verdict
        self._accepted.append((fix, gate_before, heading_before))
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
