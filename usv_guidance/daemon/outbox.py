"""What the daemon sends, gathered between two ticks: messages for the active link (or a
given one), STATUSTEXTs (logged too, and kept: the last 1000) and setpoints (counted, the
last one kept).

STATUSTEXTs are rate-limited per kind (the text with its measures taken out, ``text_kind``): a burst of
``BURST`` goes out at once, then one per ``REFILL_S`` of the daemon's clock (``now_s``, set
by the daemon as its clock runs); the ones held back are counted (``suppressed``) and the
next one of that kind says how many. Every one is still logged. Issue 31: MANUAL <-> GUIDED
flapping every second sent 50 STATUSTEXTs a minute over the radio.
"""

from __future__ import annotations

import logging
import re
from collections import deque

from usv_guidance.daemon import outbound

log = logging.getLogger("usv_guidance.daemon")

BURST = 3            # STATUSTEXTs of one kind that go out at once
REFILL_S = 10.0      # then one per this many seconds of the daemon's clock
_NUMBER = re.compile(r"(?<!\d)[-+]?\d{1,5}(?:\.\d+)?(?!\d)")


def text_kind(text: str) -> str:
    """What makes two STATUSTEXTs "the same": the words, not the measures -- but a vessel's
    identity (an MMSI: six digits or more) is part of the words, so that a meeting with one
    ship never holds back the news of a meeting with another."""
    return _NUMBER.sub("#", text)


class Outbox:
    def __init__(self, mav) -> None:
        self.mav = mav
        self.pending: list[tuple[int | None, object]] = []   # (link or None for the active one, message)
        self.statustexts: deque[str] = deque(maxlen=1000)    # what it said, the last 1000
        self.setpoints_sent = 0
        self.last_setpoint: tuple[float, float] | None = None   # (heading_deg, speed_mps)
        self._text_id = 0          # MAVLink 2 STATUSTEXT id of the last long text
        self.now_s = 0.0           # the daemon's clock, for the rate limit
        self._tokens: dict[str, tuple[float, float]] = {}   # kind -> (tokens, at now_s)
        self._held: dict[str, int] = {}                      # kind -> held back since the last sent
        self.suppressed = 0
        self.view = None           # the daemon's view (daemon.view.DaemonView), told every word said, or none

    def put(self, msg, link: int | None = None) -> None:
        self.pending.append((link, msg))

    def extend(self, msgs) -> None:
        self.pending.extend((None, m) for m in msgs)

    def say(self, text: str, severity: str = "info") -> None:
        """STATUSTEXT to the autopilot (and so to the ground station) plus a log line (and the view)."""
        log.log(logging.WARNING if severity in ("warning", "critical") else logging.INFO, "%s", text)
        if self.view is not None:
            self.view.say(text, severity)
        kind = text_kind(text)
        tokens, at = self._tokens.get(kind, (float(BURST), self.now_s))
        tokens = min(float(BURST), tokens + max(0.0, self.now_s - at) / REFILL_S)
        if tokens < 1.0:
            self._tokens[kind] = (tokens, self.now_s)
            self._held[kind] = self._held.get(kind, 0) + 1
            self.suppressed += 1
            return
        self._tokens[kind] = (tokens - 1.0, self.now_s)
        held = self._held.pop(kind, 0)
        if held:
            text = f"{text} (+{held} like it not sent)"
        if len(self._tokens) > 1000:      # kinds are few; a flood of new ones forgets the full buckets
            self._tokens = {k: v for k, v in self._tokens.items() if v[0] < BURST - 1e-9}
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
