"""``simulate --mcap``: the simulator's first guided vessel seen as the daemon's view sees its
boat (the same channels), and ``/truth``: every vessel where she really is.

Times: the recording starts at the Unix time it was made and runs on the simulator's clock, so
Foxglove replays it at the scenario's pace. A scenario without ``grid.geo_origin`` is placed at
0 N 0 E (a map shows it in the Gulf of Guinea: its local metres are what count)."""

from __future__ import annotations

import time

from usv_guidance.geo import LocalFrame
from usv_guidance.view.foxglove_sink import FoxgloveSink
from usv_guidance.wording import decision_text, encounter_text


class SimView:
    def __init__(self, path, scn) -> None:
        self.sink = FoxgloveSink(mcap_path=path)
        self.frame = LocalFrame(*(scn.grid.geo_origin or (0.0, 0.0)))
        self.safe_distance_m = scn.safe_distance_m
        self.watched = next((v.name for v in scn.vessels if v.guided), None)
        self.sea = scn.sea is not None
        self.start_ns = time.time_ns()
        self.started = False

    def _ns(self, t_s: float) -> int:
        return self.start_ns + int(round(t_s * 1e9))

    def __call__(self, t_s, name, own, seen, sp, guidance, truth) -> None:
        if name != self.watched:
            return
        t_ns = self._ns(t_s)
        if not self.started:
            self.started = True
            self.sink.static(t_ns, t_s, self.frame, (own.east_m, own.north_m), guidance.waypoints_m,
                             guidance.planner.grid)
        source = ("ais",) if self.sea else ("truth",)
        self.sink.step(t_ns, t_s, self.frame, own, self.frame.enu2geodetic(own.east_m, own.north_m), seen, sp,
                       guidance.planner, self.safe_distance_m, lambda _tid: source, None)
        self.sink.truth(t_ns, self.frame, truth)
        decision = decision_text(own, sp) if sp.mode == "local" else ""
        for ev in sp.events:
            self.sink.say(t_ns, f"{name}: {encounter_text(ev, decision)}", "notice")

    def close(self) -> None:
        self.sink.close()
