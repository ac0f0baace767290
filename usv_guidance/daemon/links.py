"""Redundant links (paper Sec. 2.4: 5G + satellite) and the autopilot clock.

``LinkHealth`` decides which link carries the setpoints: the first (primary)
while its autopilot heartbeats are fresh, the second when the primary's have
been silent for ``failover_s``, and the primary again as soon as it is back.
Setpoints go on the active link only, never on both.

``AutopilotClock`` is the daemon's clock: the autopilot's ``time_boot_ms``,
advanced between messages at the rate the autopilot's time has been seen to run
against the local monotonic clock (so a SITL at ``--speedup 20`` works unchanged,
and a silent autopilot's clock keeps running for the failsafes).
"""

from __future__ import annotations

import math


class AutopilotClock:
    def __init__(self) -> None:
        self._ap_s: float | None = None
        self._wall_s = 0.0
        self._rate = 1.0
        self._anchor: tuple[float, float] | None = None

    @property
    def rate(self) -> float:
        return self._rate

    @property
    def started(self) -> bool:
        return self._ap_s is not None

    def observe(self, time_boot_ms: int, wall_s: float) -> None:
        ap_s = time_boot_ms / 1000.0
        if self._ap_s is not None and ap_s + 1.0 < self._ap_s:  # the autopilot rebooted
            self._anchor = None
            self._rate = 1.0
        if self._ap_s is not None and ap_s < self._ap_s:
            return  # an older message, out of order
        if self._anchor is None:
            self._anchor = (ap_s, wall_s)
        else:
            a_ap, a_wall = self._anchor
            if wall_s - a_wall >= 0.5:  # estimate the rate over at least half a second
                rate = (ap_s - a_ap) / (wall_s - a_wall)
                if math.isfinite(rate) and 0.05 <= rate <= 200.0:
                    self._rate = 0.5 * self._rate + 0.5 * rate if self._rate else rate
                self._anchor = (ap_s, wall_s)
        self._ap_s, self._wall_s = ap_s, wall_s

    def now_s(self, wall_s: float) -> float:
        if self._ap_s is None:
            return 0.0
        return self._ap_s + (wall_s - self._wall_s) * self._rate


class LinkHealth:
    def __init__(self, n_links: int, failover_s: float = 2.0) -> None:
        self.last_beat_ap = [-math.inf] * n_links
        self.failover_s = failover_s
        self.active = 0

    def heartbeat(self, link: int, ap_s: float) -> None:
        self.last_beat_ap[link] = ap_s

    def fresh(self, link: int, ap_now_s: float) -> bool:
        return ap_now_s - self.last_beat_ap[link] < self.failover_s

    def choose(self, ap_now_s: float) -> tuple[int, bool]:
        """The link for setpoints now, and whether that changed."""
        best = next((i for i in range(len(self.last_beat_ap)) if self.fresh(i, ap_now_s)), self.active)
        changed = best != self.active
        self.active = best
        return best, changed
