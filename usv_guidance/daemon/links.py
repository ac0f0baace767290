"""The autopilot this daemon serves, its clock, and the redundant links to it (paper Sec.
2.4: 5G + satellite).

``AutopilotLink`` finds the autopilot by its heartbeat -- of the configured system only
(another vehicle's, or a second component of ours claiming to be one, is counted and
ignored) -- keeps its clock from ``time_boot_ms`` and the links' health from where its
heartbeats arrive.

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

import logging
import math
from collections import Counter

from usv_guidance.daemon.inbound import AutopilotBeat
from usv_guidance.link.mav import MODE_NAMES

log = logging.getLogger("usv_guidance.daemon")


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


class AutopilotLink:
    def __init__(self, system_id: int, n_links: int, failover_s: float, counters: Counter) -> None:
        self.system_id = system_id
        self.clock = AutopilotClock()
        self.links = LinkHealth(n_links, failover_s)
        self.autopilot: AutopilotBeat | None = None
        self.counters = counters

    def on_heartbeat(self, beat: AutopilotBeat, link: int, wall_s: float) -> None:
        if beat.system != self.system_id:   # another vehicle's autopilot: not ours to steer
            if not self.counters["heartbeat-other-system"]:
                log.warning("ignoring the autopilot of system %d: this daemon serves system %d (system_id)",
                            beat.system, self.system_id)
            self.counters["heartbeat-other-system"] += 1
            return
        if self.autopilot is None:
            log.info("autopilot found: system %d component %d (MAV_TYPE %d) on link %d",
                     beat.system, beat.component, beat.vehicle_type, link)
        elif (beat.system, beat.component) != (self.autopilot.system, self.autopilot.component):
            self.counters["heartbeat-other-system"] += 1
            return
        if self.autopilot and beat.custom_mode != self.autopilot.custom_mode:
            log.info("autopilot mode %s", MODE_NAMES.get(beat.custom_mode, beat.custom_mode))
        self.autopilot = beat
        self.links.heartbeat(link, self.clock.now_s(wall_s))

    def from_autopilot(self, msg) -> bool:
        ap = self.autopilot
        return ap is not None and msg.get_srcSystem() == ap.system and msg.get_srcComponent() == ap.component

    def observe_time(self, msg, wall_s: float) -> None:
        boot_ms = getattr(msg, "time_boot_ms", None)
        if isinstance(boot_ms, int):
            self.clock.observe(boot_ms, wall_s)
