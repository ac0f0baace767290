"""The daemon's traffic picture: every AIS source (MAVLink AIS_VESSEL from the autopilot,
NMEA ``!AIVDM`` from a receiver) feeds one Kalman track per MMSI (``tracking.Tracker``),
with the hull size from static reports widening that target's safety domain."""

from __future__ import annotations

import logging
import math
from collections import Counter
from dataclasses import replace

from usv_guidance.ais import AisDecoder, AisPosition, AisStatic
from usv_guidance.geo import LocalFrame
from usv_guidance.tracking import SECOND, Report, Tracker, TrackerParams
from usv_guidance.traffic import Traffic

log = logging.getLogger("usv_guidance.daemon")


class TrafficPicture:
    def __init__(self, track_timeout_s: float, counters: Counter, safe_distance_m: float = float("inf"),
                 announce=None) -> None:
        # what is not known about a target at most doubles the room kept from her (tracking)
        self.tracker = Tracker(TrackerParams(timeout_s=track_timeout_s, max_uncertainty_m=safe_distance_m))
        self.ais = AisDecoder()
        self.frame: LocalFrame | None = None   # positions are tracked once the mission's frame is known
        self.counters = counters
        # (text, severity): a STATUSTEXT to the ground station; without one, a log line
        self.announce = announce or (lambda text, _severity: log.warning(text))
        self._static: dict[int, tuple[float | None, float | None]] = {}

    def set_frame(self, frame) -> None:
        """The mission's local frame (``geo.LocalFrame``): positions are tracked in it from now on."""
        self.frame = frame

    def on_nmea(self, line, t_s: float) -> None:
        """One NMEA line from an AIS receiver (``!AIVDM``)."""
        try:
            reports = self.ais.feed(line)
        except Exception:
            self.counters["nmea-handler-error"] += 1
            log.debug("NMEA handler error", exc_info=True)
            return
        for r in reports:
            if isinstance(r, AisStatic):
                self.report(None, r, t_s, "NMEA")
            elif isinstance(r, AisPosition):
                self.report(r, None, t_s, "NMEA")

    def report(self, position: AisPosition | None, static: AisStatic | None, t_s: float, source: str) -> None:
        """A report of an MMSI updates that MMSI's track, whatever its source."""
        if static is not None and not static.plausible_size:     # counted, and the hull not taken
            self.counters[f"{source}:implausible-dimensions"] += 1
            if self.counters[f"{source}:implausible-dimensions"] in (1, 10, 100, 1000):
                log.warning("%s: MMSI %d reports a hull of %.0f x %.0f m, more than AIS can say: its size is not "
                            "used (%d so far)", source, static.mmsi, static.length_m or 0.0, static.beam_m or 0.0,
                            self.counters[f"{source}:implausible-dimensions"])
            static = replace(static, length_m=None, beam_m=None)
        if static is not None:
            self._static[static.mmsi] = (static.length_m, static.beam_m)
            self.tracker.set_static(str(static.mmsi), length_m=static.length_m, beam_m=static.beam_m)
            if position is None:
                self.counters[f"{source}:static"] += 1
        if position is None:
            return
        if self.frame is None:
            self.counters[f"{source}:no-frame-yet"] += 1
            return
        e, n = self.frame.geodetic2enu(position.lat_deg, position.lon_deg)
        length, beam = self._static.get(position.mmsi, (None, None))
        outcome = self.tracker.update(Report(str(position.mmsi), t_s, e, n, position.cog_deg, position.sog_mps,
                                             position.mmsi, length, beam, position.rot_deg_s))
        self.counters[f"{source}:{outcome}"] += 1
        if outcome == "conflict":       # tracking: two places for one vessel, both kept and avoided
            # her two places: the report began one of them (0 m off), the other is the one it cannot be
            places = [self.tracker.tracks.get(str(position.mmsi) + tail) for tail in ("", SECOND)]
            apart_m = max(math.hypot(t.state[0] - e, t.state[1] - n) for t in places if t is not None)
            self.announce(f"AIS: MMSI {position.mmsi} reported {apart_m:.0f} m from her track, further than she "
                          "can have sailed: both places kept and avoided until her reports show which is real",
                          "warning")

    def targets(self, t_s: float, own_m: tuple[float, float] | None = None) -> Traffic:
        """The live tracks, predicted to ``t_s``, as arrays (a ``Target`` for any one of them on
        demand); ``own_m`` (the own ship, local metres) tells the tracker which tracks to give up
        first when a flood fills it (``TrackerParams.max_tracks``)."""
        if own_m is not None:
            self.tracker.reference_m = own_m
        return self.tracker.traffic(t_s)
