"""The daemon's pacing and the mission's progress as the autopilot is told it. Pure."""

from __future__ import annotations

import logging
import math

log = logging.getLogger("usv_guidance.daemon")


class Pace:
    """A heartbeat every second of wall time; a control step once a period of autopilot time,
    or at once on a fresh position (at most 5x the rate when positions bunch up)."""

    def __init__(self, rate_hz: float) -> None:
        self.period_s = 1.0 / rate_hz
        self._last_control_ap = -math.inf
        self._last_heartbeat_wall = -math.inf

    def heartbeat_due(self, wall_s: float) -> bool:
        if wall_s - self._last_heartbeat_wall < 1.0:
            return False
        self._last_heartbeat_wall = wall_s
        return True

    def control_due(self, ap_now_s: float, fresh_fix: bool) -> bool:
        since = ap_now_s - self._last_control_ap
        # since < 0: the clock went back (it had been pulled ahead: AutopilotClock "back"), and a
        # step is due now, not once it has caught up with the time it wrongly showed
        if (fresh_fix and since >= 0.2 * self.period_s) or since >= self.period_s or since < 0:
            self._last_control_ap = ap_now_s
            return True
        return False


class Progress:
    """Which waypoint she sails for, and which mission item the autopilot was told it is
    (MISSION_SET_CURRENT for a mission downloaded from it: the ground station shows the
    progress, AUTO would go on from there, and a restarted daemon picks the mission up there);
    the command latency the planner was last given; what the planner last said."""

    def __init__(self) -> None:
        self.ap_seq: int | None = None   # the autopilot's MISSION_CURRENT, as last heard
        self.sailing_index = 0           # the waypoint the guidance sails for, as last told
        self.retell = False              # after an autopilot restart: MISSION_SET_CURRENT again
        self.latency_told_s = -1.0
        self.last_mode = ""

    def started(self, index: int) -> None:
        self.sailing_index = index

    def item_to_tell(self, index: int, n_waypoints: int, seqs) -> int | None:
        """The mission item to set current now that she sails for waypoint ``index`` (None: nothing
        to tell); a waypoint reached is logged."""
        if index == self.sailing_index and not self.retell:
            return None
        self.retell = False
        if index != self.sailing_index and index < n_waypoints:
            log.info("waypoint %d of %d reached: on to waypoint %d", index, n_waypoints, index + 1)
        self.sailing_index = index
        if seqs is None or index >= len(seqs) or seqs[index] is None:
            return None
        return seqs[index]

    def latency_changed(self, latency_s: float) -> bool:
        """True when the planner must be told a command latency this different (over 0.05 s)."""
        if abs(latency_s - self.latency_told_s) <= 0.05:
            return False
        self.latency_told_s = latency_s
        return True
