"""What the daemon sends, gathered between two ticks: messages for the active link (or a
given one), STATUSTEXTs (logged too, and kept: the last 1000) and setpoints (counted, the
last one kept)."""

from __future__ import annotations

import logging
from collections import deque

from usv_guidance.daemon import outbound

log = logging.getLogger("usv_guidance.daemon")


class Outbox:
    def __init__(self, mav) -> None:
        self.mav = mav
        self.pending: list[tuple[int | None, object]] = []   # (link or None for the active one, message)
        self.statustexts: deque[str] = deque(maxlen=1000)    # what it said, the last 1000
        self.setpoints_sent = 0
        self.last_setpoint: tuple[float, float] | None = None   # (heading_deg, speed_mps)
        self._text_id = 0          # MAVLink 2 STATUSTEXT id of the last long text

    def put(self, msg, link: int | None = None) -> None:
        self.pending.append((link, msg))

    def extend(self, msgs) -> None:
        self.pending.extend((None, m) for m in msgs)

    def say(self, text: str, severity: str = "info") -> None:
        """STATUSTEXT to the autopilot (and so to the ground station) plus a log line."""
        log.log(logging.WARNING if severity in ("warning", "critical") else logging.INFO, "%s", text)
        self.statustexts.append(text)
        self._text_id = self._text_id % 65535 + 1
        self.extend(outbound.statustexts(self.mav, text, severity, self._text_id))

    def setpoint(self, time_ms: int, system: int, component: int, heading_deg: float, speed_mps: float) -> None:
        self.last_setpoint = (heading_deg, speed_mps)
        self.setpoints_sent += 1
        self.put(outbound.velocity_setpoint(self.mav, time_ms, system, component, heading_deg, speed_mps))

    def take(self, active_link: int) -> list[tuple[int, object]]:
        """Everything pending, each on its link (the active one where none was given)."""
        out = [(active_link if link is None else link, msg) for link, msg in self.pending]
        self.pending.clear()
        return out
