"""How late the daemon's world is, and what it does about it (paper Sec. 2.4's satellite
link).

The daemon's clock is the autopilot's ``time_boot_ms`` as it arrives, so it runs one link
delay behind the autopilot, and a fix looks fresh however late it came. The delay is
measured instead with MAVLink's TIMESYNC: every ``INTERVAL_S`` of local time the daemon
asks (``tc1 = 0``, ``ts1`` = its own clock), the autopilot answers with ``ts1`` echoed, and
the round trip is the local time since. The estimate is the median of the last ``WINDOW``
round trips, in the autopilot's seconds (times the clock's rate: a SITL at ``--speedup``
runs faster). With no answer at all it stays 0 -- an autopilot that does not speak
TIMESYNC -- and nothing below changes.

Answers that arrive together (within ``BURST_S`` of local time) were held up together, at
the autopilot or on the way -- not each by its own round trip: only the newest request's,
the shortest, is a sample. Issue 31: after an autopilot frozen for 4 s, the answers to
the four requests sent meanwhile came at once, counted as round trips of 1-4 s (x10 at
the SITL's rate: "link delay 52.4 s ... holding"), and she held for 0.7-2 s for nothing.
An answer to a request older than one already answered came late behind a newer one
(reordered on the way): not a sample either. The issue asked to ignore every answer
older than the request in flight; on a link slower than ``INTERVAL_S`` each way every
answer is, and the delay the daemon exists to measure would never be measured.

What the round trip ``rtt`` does to each control step (``GuidanceDaemon._control``):

* the own ship is dead-reckoned forward by the fix's age plus ``rtt``: the fix was half a
  round trip old on arrival, and the setpoint acts half a round trip after it is sent --
  the plan is made for where she will be when it takes effect; the traffic is predicted
  to the same moment;
* the rocks' margin grows by the distance sailed in that time: the planner's stopping
  path (``PlannerConfig.latency_s``) is checked a control period plus ``rtt`` longer;
* above ``slow_delay_s`` one way (config ``max_link_delay_s``, default 2.5 s) the speed is
  scaled down by ``slow_delay_s / delay`` -- the distance sailed blind stays what it was
  at the bound -- and above twice that the boat holds (zero speed), each said once in a
  STATUSTEXT and said again when the delay is back under the bound.
"""

from __future__ import annotations

import statistics
from collections import deque

INTERVAL_S = 1.0
WINDOW = 5
BURST_S = 0.05         # answers this close together came together: one sample, the newest's


class LinkDelay:
    def __init__(self) -> None:
        self._asked: dict[int, float] = {}      # ts1 (ns) -> local time asked
        self._rtts: deque[float] = deque(maxlen=WINDOW)
        self._last_ask_wall = -float("inf")
        self._last_answer_wall = -float("inf")
        self._newest_answered = -1               # ts1 of the newest request answered so far
        self.held_up = 0                         # answers that came in a burst with, or behind, a newer one

    def request(self, mav, wall_s: float):
        """A TIMESYNC request when one is due, else None."""
        if wall_s - self._last_ask_wall < INTERVAL_S:
            return None
        self._last_ask_wall = wall_s
        ts1 = int(wall_s * 1e9)
        self._asked[ts1] = wall_s
        if len(self._asked) > 4 * WINDOW:       # answers that never came
            for k in sorted(self._asked)[:-WINDOW]:
                del self._asked[k]
        return mav.timesync_encode(0, ts1)

    def on_timesync(self, msg, wall_s: float) -> bool:
        """An answer to one of our requests: True when it was one (a round trip measured)."""
        if msg.tc1 == 0:
            return False
        asked = self._asked.pop(int(msg.ts1), None)
        if asked is None:
            return False
        if int(msg.ts1) < self._newest_answered:
            self.held_up += 1                    # overtaken by a newer request's answer: late, not a round trip
            return True
        self._newest_answered = int(msg.ts1)
        rtt = max(0.0, wall_s - asked)
        if self._rtts and wall_s - self._last_answer_wall <= BURST_S:
            self.held_up += 1                    # one sample for the burst: its shortest round trip
            self._rtts[-1] = min(self._rtts[-1], rtt)
        else:
            self._rtts.append(rtt)
        self._last_answer_wall = wall_s
        return True

    def rtt_s(self, clock_rate: float) -> float:
        """The round trip in the autopilot's seconds (0 before any answer)."""
        return statistics.median(self._rtts) * clock_rate if self._rtts else 0.0


def delay_response(delay_s: float, bound_s: float) -> tuple[str, float]:
    """What a one-way delay makes her do: ("ok" | "slow" | "hold", speed factor)."""
    if delay_s > 2.0 * bound_s:
        return "hold", 0.0
    if delay_s > bound_s:
        return "slow", bound_s / delay_s
    return "ok", 1.0
