"""The autopilot this daemon serves, its clock, and the redundant links to it (paper Sec.
2.4: 5G + satellite).

``AutopilotLink`` finds the autopilot by its heartbeat -- of the configured system only
(another vehicle's, or a second component of ours claiming to be one, is counted and
ignored) -- keeps its clock from ``time_boot_ms`` and the links' health from where its
heartbeats arrive.

``LinkHealth`` decides which link carries the setpoints: the first (primary)
while messages from its autopilot are fresh (any message, not only heartbeats),
the second when the primary has been silent for ``failover_s``, and the primary
again as soon as it is back.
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
from collections.abc import Callable

from usv_guidance.daemon.inbound import AutopilotBeat
from usv_guidance.link.mav import MODE_NAMES, would_serve

log = logging.getLogger("usv_guidance.daemon")


class AutopilotClock:
    """The autopilot's time, with its faults handled (each ``observe`` says which):

    * ``"old"``: a message older than the clock (out of order, or a duplicate): the clock keeps.
    * ``"reboot"``: ``time_boot_ms`` went back by more than ``REBOOT_BACKSTEP_S`` on
      ``REBOOT_CONFIRM`` messages in a row that agree with each other, *and* the time since
      boot they show is one a new boot can have: no more than the silence since the clock's
      last frame (at the rate seen), plus ``REBOOT_SLACK_S`` and the jitter allowance below
      (``JUMP_AHEAD_WALL_S`` of local time: the old boot's last frame may have waited in the
      socket a little longer than the new one's; a link's steady delay delays both alike)
      -- the autopilot restarted. The clock follows the new boot, and runs on without a step: ``now_s`` is
      the autopilot's time plus an offset that absorbs each reboot, so track ages,
      encounter times and timers carry on, and the new boot's positions are not dropped as
      duplicates. A single late frame is only "old". ``local_s`` turns a message's
      ``time_boot_ms`` into this clock's time, ``autopilot_ms`` back.
    * ``"back"``: the same run of frames behind the clock, but an uptime no new boot can have
      shown so soon (an autopilot up 1,000 s that spoke 0.1 s ago): no reboot -- the clock
      had been pulled ahead by frames stamped ahead of the autopilot's time (a spoofer's,
      within the jump allowance below) and goes back to the autopilot's own. Issue 31:
      positions stamped 5 s ahead made every genuine frame after them "a reboot" (283 of
      them), and the daemon re-engaged a boat its operator held in HOLD. A reboot needs the
      evidence of time: a spoofer cannot make an autopilot that has been heard all along
      look newly booted.
    * ``"jump"``: a time further ahead than the clock can have run since the last message
      (``JUMP_AHEAD_S`` of autopilot time, or ``JUMP_AHEAD_WALL_S`` of local time at the rate
      seen, whichever is more): refused, so one frame with ``time_boot_ms`` = 2^32 - 1 cannot
      throw the clock hours ahead, and one stamped 5 s ahead cannot make the genuine frames
      after it look late. ``JUMP_CONFIRM`` such frames in a row that agree with each
      other are believed (the autopilot's time really moved) and the clock follows them.
      The allowance is how far ahead a genuine frame can look: the clock runs from the last
      frame read, which may have waited in the socket up to one frame interval of the
      autopilot's stream (5 Hz: 0.2 s) before this one came promptly; so 0.25 s of local
      time at the rate seen, and at least 2 s of the autopilot's (``REBOOT_BACKSTEP_S``, the
      same allowance as behind). It was 10 s and 2 s (issue 12's 2^32 - 1 only); a genuine
      frame refused by it costs that one frame, and the next ones agree and are believed.
    """

    REBOOT_BACKSTEP_S = 2.0
    REBOOT_CONFIRM = 2
    REBOOT_SLACK_S = 2.0        # of autopilot time: a new boot's uptime beyond the silence seen
    JUMP_AHEAD_S = 2.0
    JUMP_AHEAD_WALL_S = 0.25
    JUMP_CONFIRM = 3

    def __init__(self) -> None:
        self._ap_s: float | None = None
        self._wall_s = 0.0
        self._rate = 1.0                  # autopilot seconds per local second, until measured
        self._rate_measured = False
        self._anchor: tuple[float, float] | None = None
        self._behind: list[tuple[float, float]] = []    # (ap_s, wall_s) of consecutive backward frames
        self._ahead: list[tuple[float, float]] = []     # ... and of consecutive implausible jumps
        self._offset_s = 0.0                              # now_s minus the autopilot's own time

    @property
    def rate(self) -> float:
        return self._rate

    @property
    def started(self) -> bool:
        return self._ap_s is not None

    def observe(self, time_boot_ms: int, wall_s: float) -> str:
        """Take one ``time_boot_ms``; returns "ok", "old", "reboot", "back" or "jump" (see the class)."""
        ap_s = time_boot_ms / 1000.0
        if self._ap_s is None:
            self._restart(ap_s, wall_s)
            return "ok"
        if ap_s < self._ap_s:
            self._ahead.clear()
            if ap_s + self.REBOOT_BACKSTEP_S >= self._ap_s:
                self._behind.clear()
                return "old"
            if self._behind and not self._consistent(self._behind[-1], ap_s, wall_s):
                self._behind.clear()
            self._behind.append((ap_s, wall_s))
            if len(self._behind) < self.REBOOT_CONFIRM:
                return "old"
            if not self._could_be_a_new_boot(*self._behind[0]):
                self._restart(ap_s, wall_s)         # the offset stays: the time it was pulled ahead is undone
                return "back"
            before = self.now_s(wall_s)
            self._restart(ap_s, wall_s)
            self._offset_s = before - ap_s
            return "reboot"
        self._behind.clear()
        allowed = max(self.JUMP_AHEAD_S, self.JUMP_AHEAD_WALL_S * self._rate)
        if ap_s > self._raw_now_s(wall_s) + allowed:
            if self._ahead and not self._consistent(self._ahead[-1], ap_s, wall_s):
                self._ahead.clear()
            self._ahead.append((ap_s, wall_s))
            if len(self._ahead) < self.JUMP_CONFIRM:
                return "jump"
            self._restart(ap_s, wall_s)
            return "ok"
        self._ahead.clear()
        if self._anchor is None:
            self._anchor = (ap_s, wall_s)
        else:
            a_ap, a_wall = self._anchor
            if wall_s - a_wall >= 0.5:  # estimate the rate over at least half a second
                rate = (ap_s - a_ap) / (wall_s - a_wall)
                if math.isfinite(rate) and 0.05 <= rate <= 200.0:
                    # the first measurement is taken whole (x1 was only a guess: a SITL at x20
                    # had the failsafe's 3 s last a minute of its time for the first second),
                    # then smoothed
                    self._rate = rate if not self._rate_measured else 0.5 * self._rate + 0.5 * rate
                    self._rate_measured = True
                self._anchor = (ap_s, wall_s)
        self._ap_s, self._wall_s = ap_s, wall_s
        return "ok"

    def _could_be_a_new_boot(self, ap_s: float, wall_s: float) -> bool:
        """A frame ``ap_s`` seconds after a boot, read at ``wall_s``, can be a boot that began
        after the clock's last frame: its uptime is no more than the silence since then."""
        silence_ap_s = max(0.0, wall_s - self._wall_s) * self._rate
        return ap_s <= silence_ap_s + self.REBOOT_SLACK_S + self.JUMP_AHEAD_WALL_S * self._rate

    def _consistent(self, last: tuple[float, float], ap_s: float, wall_s: float) -> bool:
        """``ap_s`` follows the frame ``last`` as a clock running at the seen rate would."""
        expected = last[0] + (wall_s - last[1]) * self._rate
        return -self.REBOOT_BACKSTEP_S <= ap_s - expected <= max(self.JUMP_AHEAD_S, self.JUMP_AHEAD_WALL_S * self._rate)

    def _restart(self, ap_s: float, wall_s: float) -> None:
        self._ap_s, self._wall_s = ap_s, wall_s
        self._anchor = (ap_s, wall_s)
        self._behind.clear()
        self._ahead.clear()

    def _raw_now_s(self, wall_s: float) -> float:
        return self._ap_s + (wall_s - self._wall_s) * self._rate

    def now_s(self, wall_s: float) -> float:
        if self._ap_s is None:
            return 0.0
        return self._raw_now_s(wall_s) + self._offset_s

    def local_s(self, time_boot_ms: int) -> float:
        """A message's ``time_boot_ms`` on this clock (the same, until the autopilot reboots)."""
        return time_boot_ms / 1000.0 + self._offset_s

    def autopilot_ms(self, local_s: float) -> int:
        """This clock's ``local_s`` as the autopilot's ``time_boot_ms``."""
        return max(0, int(round((local_s - self._offset_s) * 1000.0)))


class LinkHealth:
    def __init__(self, n_links: int, failover_s: float = 2.0) -> None:
        self.last_beat_ap = [-math.inf] * n_links
        self.failover_s = failover_s
        self.active = 0

    def heard(self, link: int, ap_s: float) -> None:
        """Anything from the autopilot arrived on ``link`` (not only its 1 Hz heartbeat: at 30 %
        packet loss the heartbeat alone falls silent for seconds while positions still flow)."""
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
    def __init__(self, system_id: int | None, n_links: int, failover_s: float, counters: Counter,
                 announce: Callable[[str, str], None] | None = None,
                 on_pin: Callable[[int], None] | None = None) -> None:
        self.system_id = system_id        # None: pinned to the first surface-boat autopilot heard
        self.on_pin = on_pin
        self.clock = AutopilotClock()
        self.links = LinkHealth(n_links, failover_s)
        self.autopilot: AutopilotBeat | None = None
        self.counters = counters
        # (text, severity): a STATUSTEXT to the ground station; without one, a log line
        self.announce = announce or (lambda text, _severity: log.warning(text))
        self._strangers: set[tuple[int, int]] = set()
        self._boats: Counter = Counter()          # surface-boat heartbeats by (system, link), before a pin
        self._undecided_said = False

    CHOOSE_BEATS = 2     # heartbeats of one surface boat on one link, and of no other boat, before she is pinned

    def on_heartbeat(self, beat: AutopilotBeat, link: int, wall_s: float) -> None:
        """Pin the autopilot: ``system_id``, or without one the autopilot of a surface boat
        (MAV_TYPE_SURFACE_BOAT, as ArduPilot Rover in boat frame reports itself) once
        ``CHOOSE_BEATS`` of her heartbeats have come on one link and no other boat's (a
        second heartbeat, 1 s at Rover's rate: the first seconds of listening). Two boats heard
        before that: the daemon does not guess -- it says so and serves neither until it is
        given ``--autopilot-sysid`` (issue 31: an impostor heard first was served). Any
        other autopilot is never followed and said once (``_stranger``)."""
        if self.system_id is None:
            if not would_serve(None, beat.system, beat.vehicle_type):
                self._stranger(beat, link, f"not a surface boat: ignored; give --system-id {beat.system} to serve it")
                return
            self._boats[(beat.system, link)] += 1
            if len({system for system, _ in self._boats}) > 1:
                if not self._undecided_said:
                    self._undecided_said = True
                    systems = sorted({system for system, _ in self._boats})
                    text = (f"{len(systems)} surface-boat autopilots heard (systems "
                            f"{', '.join(str(x) for x in systems)}): not guessing which to serve; "
                            "give --autopilot-sysid")
                    self.announce(text, "critical")
                self.counters["heartbeat-undecided"] += 1
                return
            if self._boats[(beat.system, link)] < self.CHOOSE_BEATS:
                return
            self.system_id = beat.system
            if self.on_pin is not None:
                self.on_pin(beat.system)
        if not would_serve(self.system_id, beat.system, beat.vehicle_type) or (
                self.autopilot is not None
                and (beat.system, beat.component) != (self.autopilot.system, self.autopilot.component)):
            # another vehicle's autopilot, or a second one claiming ours: never followed, said loudly
            self._stranger(beat, link, "ignored, this daemon serves " + (
                f"system {self.autopilot.system} component {self.autopilot.component}"
                if self.autopilot is not None else f"system {self.system_id}"))
            return
        if self.autopilot is None:
            log.info("autopilot found: system %d component %d (MAV_TYPE %d) on link %d",
                     beat.system, beat.component, beat.vehicle_type, link)
        if self.autopilot and beat.custom_mode != self.autopilot.custom_mode:
            log.info("autopilot mode %s", MODE_NAMES.get(beat.custom_mode, beat.custom_mode))
        self.autopilot = beat
        self.links.heard(link, self.clock.now_s(wall_s))

    def _stranger(self, beat: AutopilotBeat, link: int, verdict: str) -> None:
        """An autopilot not served: counted, and said once per system and component."""
        self.counters["heartbeat-other-system"] += 1
        if (beat.system, beat.component) in self._strangers:
            return
        self._strangers.add((beat.system, beat.component))
        text = (f"{'second ' if self.autopilot is not None or self.system_id is not None else ''}autopilot heard: "
                f"system {beat.system} component {beat.component} (MAV_TYPE {beat.vehicle_type}) on link {link}: "
                f"{verdict}")
        self.announce(text, "warning")

    def from_autopilot(self, msg) -> bool:
        ap = self.autopilot
        return ap is not None and msg.get_srcSystem() == ap.system and msg.get_srcComponent() == ap.component

    def observe_time(self, msg, wall_s: float) -> str:
        """Feed the clock from ``msg``'s ``time_boot_ms``, if it has one: "ok", "old", "reboot",
        "back" or "jump" (``AutopilotClock.observe``)."""
        boot_ms = getattr(msg, "time_boot_ms", None)
        if isinstance(boot_ms, int):
            return self.clock.observe(boot_ms, wall_s)
        return "ok"
