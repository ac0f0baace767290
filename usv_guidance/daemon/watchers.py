"""What the daemon watches each control step, and says when it changes: pure, no clock read,
no message sent. Each watcher is told what it needs, remembers its own state and returns
the STATUSTEXTs to send as ``(text, severity)`` pairs (the daemon sends them), shaped like
``authority.Authority``.

* ``Failsafe``: no position, or nothing from the autopilot, for ``failsafe_s``: stop; said
  once, and again when both are back;
* ``Stopped``: the planner keeps her stopped (no hold asked) for ``stopped_warn_s``: said
  and counted, and said again when she is under way;
* ``BackOut``: found inside the rocks' margin the planner backs her out
  (``Move.backing_out``): said when it begins and when she is out, and counted;
* ``Delay``: the one-way link delay (TIMESYNC, ``latency``) slows her above
  ``max_link_delay_s`` and holds her above twice it: said when the state changes.
"""

from __future__ import annotations

from collections import Counter

from usv_guidance.daemon.latency import LinkDelay, delay_response

Texts = list[tuple[str, str]]


class Failsafe:
    def __init__(self, failsafe_s: float) -> None:
        self.failsafe_s = failsafe_s
        self.active = False

    def observe(self, fix_age_s: float, beat_age_s: float) -> tuple[bool, Texts]:
        """(stop now, what to say) for a fix and an autopilot message this old."""
        if fix_age_s > self.failsafe_s or beat_age_s > self.failsafe_s:
            if self.active:
                return True, []
            self.active = True
            what = "position" if fix_age_s > self.failsafe_s else "message from the autopilot"
            return True, [(f"failsafe: no {what} for {self.failsafe_s:.0f} s: stopping", "critical")]
        if self.active:
            self.active = False
            return False, [("position back: resuming", "info")]
        return False, []


class Stopped:
    def __init__(self, warn_s: float, counters: Counter) -> None:
        self.warn_s = warn_s
        self.counters = counters
        self.since_s: float | None = None   # the planner has asked for zero speed since (no hold)
        self.warned = False

    def observe(self, now_s: float, speed_mps: float, mode: str, reason: str) -> Texts:
        """A hold the mission asked for is not a stop."""
        if speed_mps > 0 or mode == "hold":
            texts = [(f"planner: under way again after {now_s - self.since_s:.0f} s stopped", "info")] if self.warned else []
            self.since_s, self.warned = None, False
            return texts
        if self.since_s is None:
            self.since_s = now_s
        elif not self.warned and now_s - self.since_s >= self.warn_s:
            self.warned = True
            self.counters["planner-stopped"] += 1
            return [(f"planner: stopped for {now_s - self.since_s:.0f} s ({mode}: {reason})", "warning")]
        return []


class BackOut:
    def __init__(self, counters: Counter) -> None:
        self.counters = counters
        self.inside = False

    def observe(self, backing_out: bool, reason: str) -> Texts:
        texts: Texts = []
        if backing_out and not self.inside:
            self.counters["inside-margin"] += 1
            texts.append((reason, "warning"))
        elif self.inside and not backing_out:
            texts.append(("out of the rocks' margin: sailing on", "info"))
        self.inside = backing_out
        return texts


class Delay:
    """The link's delay (``latency.LinkDelay``: TIMESYNC round trips) and what it lets her do."""

    def __init__(self, max_link_delay_s: float) -> None:
        self.bound_s = max_link_delay_s
        self.link = LinkDelay()
        self.state = "ok"          # ok | slow | hold

    def factor(self, delay_s: float) -> tuple[float, Texts]:
        """The speed factor a one-way delay of ``delay_s`` allows, and what to say of a change."""
        state, factor = delay_response(delay_s, self.bound_s)
        if state == self.state:
            return factor, []
        self.state = state
        if state == "hold":
            return factor, [(f"link delay {delay_s:.1f} s, over twice {self.bound_s:.1f} s: holding", "critical")]
        if state == "slow":
            return factor, [(f"link delay {delay_s:.1f} s over {self.bound_s:.1f} s: slowing to {factor:.0%}",
                             "warning")]
        return factor, [(f"link delay back to {delay_s:.1f} s: full speed", "info")]
