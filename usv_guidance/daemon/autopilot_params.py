"""The autopilot parameters the daemon follows, read with PARAM_REQUEST_READ as a ground
station reads one (and taken again whenever a PARAM_VALUE of theirs passes, as after an
operator's ``param set``):

* ``WP_RADIUS`` (m): a waypoint with no acceptance radius of its own (NAV_WAYPOINT param2)
  counts as reached within it, as Rover's AUTO counts it.

A request that is not answered is asked again every ``RETRY_S``, ``TRIES`` times; an
autopilot without the parameter leaves the planner's own arrival radius in force."""

from __future__ import annotations

import math

from usv_guidance.link.mav import param_name

RETRY_S = 2.0
TRIES = 5
WANTED = ("WP_RADIUS",)


class AutopilotParams:
    def __init__(self) -> None:
        self.values: dict[str, float] = {}
        self._asked: dict[str, tuple[float, int]] = {}   # name -> (last asked, times)

    def requests(self, mav, system: int, component: int, ap_now_s: float) -> list:
        """PARAM_REQUEST_READs due now."""
        out = []
        for name in WANTED:
            if name in self.values:
                continue
            last, times = self._asked.get(name, (-math.inf, 0))
            if times < TRIES and ap_now_s - last >= RETRY_S:
                self._asked[name] = (ap_now_s, times + 1)
                out.append(mav.param_request_read_encode(system, component, name.encode("ascii"), -1))
        return out

    def on_value(self, msg) -> str | None:
        """A PARAM_VALUE from the autopilot: the name it set, if it is one we follow."""
        name = param_name(msg.param_id)
        value = float(msg.param_value)
        if name not in WANTED or not (math.isfinite(value) and value > 0):
            return None
        self.values[name] = value
        return name
