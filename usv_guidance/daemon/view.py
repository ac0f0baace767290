"""The daemon's view: what ``core`` decides each step, stamped with this machine's time and sent
to a ``view.foxglove_sink.FoxgloveSink`` (``run --foxglove``, ``--mcap``). A viewer never stops
the boat: a sink that fails is counted (``view-error``), said once, and left alone."""

from __future__ import annotations

import logging
import time

log = logging.getLogger("usv_guidance.daemon")


class DaemonView:
    def __init__(self, sink, counters, clock_ns=time.time_ns) -> None:
        self.sink = sink
        self.counters = counters
        self.clock_ns = clock_ns
        self.failed = False
        self._pending = None

    def _safely(self, what: str, call, *args) -> None:
        if self.failed:
            return
        try:
            call(self.clock_ns(), *args)
        except Exception as exc:       # a viewer's trouble is never the boat's
            self.counters["view-error"] += 1
            self.failed = True
            log.warning("the Foxglove view failed on %s (%s): no more view this run, the boat sails on", what, exc)

    def started(self, t_s: float, frame, start_m, waypoints_m, grid) -> None:
        self._safely("the mission", self.sink.static, t_s, frame, start_m, waypoints_m, grid)

    def step(self, t_s: float, frame, own, own_lat_lon, traffic, sp, planner, safe_distance_m: float, sources_of,
             ellipse_of) -> None:
        """A control step, kept until ``flush``: the runner sends its setpoint first."""
        self._pending = (t_s, frame, own, own_lat_lon, traffic, sp, planner, safe_distance_m, sources_of, ellipse_of)

    def flush(self) -> None:
        """Send the kept step (after its setpoint is on the wire: a viewer never delays it)."""
        if self._pending is not None:
            step, self._pending = self._pending, None
            self._safely("a step", self.sink.step, *step)

    def say(self, text: str, severity: str) -> None:
        self._safely("a text", self.sink.say, text, severity)

    def close(self) -> None:
        try:
            self.sink.close()
        except Exception as exc:
            log.warning("the Foxglove view did not close cleanly (%s)", exc)
