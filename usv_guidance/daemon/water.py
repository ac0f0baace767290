"""Does the daemon know its water? A small watcher, pure like ``authority``.

The static world is the nautical chart (``--chart``) and the mission's fences. With
neither, the planner sees no rocks: the daemon says so in a STATUSTEXT when the mission is
ready and again every ``every_s``, and it does not arm the boat itself (``--arm``) unless
the operator has said the water is open (``--open-water``). An operator who arms and
selects GUIDED by hand is obeyed: the boat is theirs to send, and they have been told.
"""

from __future__ import annotations

import math

BLIND = "no chart and no fence: the planner sees no rocks"


class WaterWatch:
    def __init__(self, chart_known: bool, open_water: bool, every_s: float = 60.0) -> None:
        self.chart_known = chart_known
        self.open_water = open_water
        self.every_s = every_s
        self.blind: bool | None = None       # None until a mission's grid is known
        self._last_said_s = -math.inf

    def may_arm(self, arm: bool) -> bool:
        """May the daemon arm the boat itself (``arm``: it was asked to, ``--arm``)?"""
        return arm and (not self.blind or self.open_water)

    def on_mission(self, fences_known: bool, arm: bool, now_s: float) -> list[tuple[str, str]]:
        """A mission's grid was built (``fences_known``: the mission brought its own static world:
        a plan's fences, a scenario's grid); ``arm``: the daemon was to arm the boat. Returns the
        texts to say, with their severity."""
        self.blind = not (self.chart_known or fences_known)
        if not self.blind:
            return []
        self._last_said_s = now_s
        if self.open_water:
            return [(f"{BLIND} (--open-water: sailing as told)", "warning")]
        if arm:
            return [(f"{BLIND}: --arm refused; give --chart CELL.000, a mission with fences, or --open-water",
                     "critical")]
        return [(f"{BLIND}: give --chart CELL.000 or a mission with fences", "warning")]

    def poll(self, now_s: float) -> str | None:
        """The reminder, every ``every_s`` while blind."""
        if self.blind and now_s - self._last_said_s >= self.every_s:
            self._last_said_s = now_s
            return BLIND + (" (--open-water)" if self.open_water else "")
        return None
