"""The daemon's traffic picture: every AIS source (MAVLink AIS_VESSEL from the autopilot,
NMEA ``!AIVDM`` from a receiver) feeds one Kalman track per MMSI (``tracking.Tracker``),
with the hull size from static reports widening that target's safety domain; a radar's
ARPA targets (NMEA ``$--TTM``/``$--TLL``, from any NMEA source: ``--radar`` or a multiplexer
on ``--ais``) feed a track per radar target, and a vessel seen by both is one target
(``fusion.SensorFusion``)."""

from __future__ import annotations

import logging
import math
from collections import Counter
from dataclasses import replace

from usv_guidance.ais import AisDecoder, AisPosition, AisStatic
from usv_guidance.fusion import SensorFusion
from usv_guidance.geo import LocalFrame
from usv_guidance.radar import OwnPosition, RadarContact, RadarDecoder
from usv_guidance.tracking import SECOND, Report, TrackerParams
from usv_guidance.traffic import Traffic

log = logging.getLogger("usv_guidance.daemon")


class TrafficPicture:
    def __init__(self, track_timeout_s: float, counters: Counter, safe_distance_m: float = float("inf"),
                 announce=None, own_from_nmea: bool = False) -> None:
        """``own_from_nmea``: the own ship's position comes from the NMEA's GNSS sentences (RMC,
        GGA, GLL: a radar's recording), and the frame is centred on the first position heard --
        the ``ais`` command, which has no autopilot and no mission. The daemon's own position is
        the autopilot's, and its frame the mission's."""
        # what is not known about a target at most doubles the room kept from her (tracking)
        self.fusion = SensorFusion(TrackerParams(timeout_s=track_timeout_s, max_uncertainty_m=safe_distance_m))
        self.tracker = self.fusion.ais
        self.ais = AisDecoder()
        self.radar = RadarDecoder()
        self.utc_minus_local_s: float | None = None    # UTC - the daemon's clock (SYSTEM_TIME), None: unknown
        self.frame: LocalFrame | None = None   # positions are tracked once the mission's frame is known
        self.counters = counters
        # (text, severity): a STATUSTEXT to the ground station; without one, a log line
        self.announce = announce or (lambda text, _severity: log.warning(text))
        self._static: dict[int, tuple[float | None, float | None]] = {}
        self.own_from_nmea = own_from_nmea
        self.radar_names: dict[int, str] = {}    # a radar target's name, if its TTM/TLL gives one

    def set_frame(self, frame) -> None:
        """The mission's local frame (``geo.LocalFrame``): positions are tracked in it from now on."""
        self.frame = frame

    def on_nmea(self, line, t_s: float) -> list:
        """One NMEA line: from an AIS receiver (``!AIVDM``), or a radar's (``$--TTM``, ``$--TLL``);
        returns what it decoded to (AIS reports, radar contacts, own positions)."""
        if _is_sentence(line):
            return self.on_radar_line(line, t_s)
        try:
            reports = self.ais.feed(line)
        except Exception:
            self.counters["nmea-handler-error"] += 1
            log.debug("NMEA handler error", exc_info=True)
            return []
        for r in reports:
            if isinstance(r, AisStatic):
                self.report(None, r, t_s, "NMEA")
            elif isinstance(r, AisPosition):
                self.report(r, None, t_s, "NMEA")
        return reports

    def _frame_at(self, lat_deg: float, lon_deg: float) -> None:
        if self.frame is None and self.own_from_nmea:
            self.frame = LocalFrame(lat_deg, lon_deg)

    def on_radar_line(self, line, t_s: float) -> list:
        try:
            items = self.radar.feed(line)
            for c in items:
                if isinstance(c, OwnPosition):
                    self._on_own_nmea(c, t_s)
                elif isinstance(c, RadarContact):
                    if c.sentence == "TLL":
                        self._frame_at(c.lat_deg, c.lon_deg)
                    self.on_contact(c, t_s)
        except Exception:
            self.counters["radar-handler-error"] += 1
            log.debug("radar handler error", exc_info=True)
            return []
        return items

    def _on_own_nmea(self, p: OwnPosition, t_s: float) -> None:
        if not self.own_from_nmea:           # the daemon's own position is the autopilot's
            self.counters["radar:own-position-unused"] += 1
            return
        self._frame_at(p.lat_deg, p.lon_deg)
        e, n = self.frame.geodetic2enu(p.lat_deg, p.lon_deg)
        ve = vn = 0.0
        if p.cog_deg is not None and p.sog_mps is not None:
            ve, vn = p.sog_mps * math.sin(math.radians(p.cog_deg)), p.sog_mps * math.cos(math.radians(p.cog_deg))
        # her heading is not in these sentences: her course stands for it (a relative bearing's reference)
        self.on_own(self._measured_s(p.utc_s, t_s), e, n, p.cog_deg or 0.0, ve, vn)

    def on_contact(self, c: RadarContact, t_s: float) -> None:
        """A radar contact heard at ``t_s``: measured then, or at its own UTC time when the
        autopilot's SYSTEM_TIME tells what that is on our clock and it is at most
        ``MAX_CONTACT_AGE_S`` old (a radar clock that disagrees is not believed: heard is then)."""
        if c.name:
            self.radar_names[c.target] = c.name
        if self.frame is None:
            self.counters["radar:no-frame-yet"] += 1
            return
        measured_s = self._measured_s(c.utc_s, t_s)
        outcome = self.fusion.on_radar(c, measured_s, self.frame)
        self.counters[f"radar:{outcome}"] += 1
        if outcome in ("conflict", "restarted", "outlier") and log.isEnabledFor(logging.DEBUG):
            log.debug("radar target %d: %s at %.1f s (heard %.1f s), %s from %s", c.target, outcome, measured_s, t_s,
                      c, self.fusion.own.at(measured_s))

    def _measured_s(self, utc_s: float | None, t_s: float) -> float:
        """When a sentence heard at ``t_s`` was measured: at its own UTC time of day if it has
        one, UTC is known on our clock (``set_utc``) and the two agree to within
        ``MAX_CONTACT_AGE_S``; else when it was heard."""
        if utc_s is None or self.utc_minus_local_s is None:
            return t_s
        age_s = ((t_s + self.utc_minus_local_s) - utc_s + 43200.0) % 86400.0 - 43200.0
        if -1.0 <= age_s <= MAX_CONTACT_AGE_S:
            return t_s - max(0.0, age_s)
        self.counters["radar:time-disagrees"] += 1
        return t_s

    def on_own(self, t_s: float, east_m: float, north_m: float, heading_deg: float, ve_mps: float = 0.0,
               vn_mps: float = 0.0) -> None:
        """The own ship's fix: a radar's ranges and bearings are measured from her."""
        self.fusion.note_own(t_s, east_m, north_m, heading_deg, ve_mps, vn_mps)

    def set_utc(self, utc_s: float, local_s: float) -> None:
        """The autopilot's SYSTEM_TIME: UTC ``utc_s`` (Unix seconds) at ``local_s`` on our clock."""
        self.utc_minus_local_s = utc_s - local_s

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
        self._frame_at(position.lat_deg, position.lon_deg)
        if self.frame is None:
            self.counters[f"{source}:no-frame-yet"] += 1
            return
        e, n = self.frame.geodetic2enu(position.lat_deg, position.lon_deg)
        length, beam = self._static.get(position.mmsi, (None, None))
        outcome = self.fusion.on_ais(Report(str(position.mmsi), t_s, e, n, position.cog_deg, position.sog_mps,
                                             position.mmsi, length, beam, position.rot_deg_s))
        self.counters[f"{source}:{outcome}"] += 1
        if outcome == "conflict":       # tracking: two places for one vessel, both kept and avoided
            # her two places: the report began one of them (0 m off), the other is the one it cannot be
            places = [self.tracker.tracks.get(str(position.mmsi) + tail) for tail in ("", SECOND)]
            apart_m = max(math.hypot(t.state[0] - e, t.state[1] - n) for t in places if t is not None)
            self.announce(f"AIS: MMSI {position.mmsi} reported {apart_m:.0f} m from her track, further than she "
                          "can have sailed: both places kept and avoided until her reports show which is real",
                          "warning")

    def ellipse(self, target_id: str, t_s: float) -> tuple[float, float, float] | None:
        """A target's position one-sigma ellipse at ``t_s`` (``Track.position_ellipse``), from the
        track that gives her position (a pair's: the better known of its two)."""
        track = self.fusion.track_of(target_id, t_s)
        if track is None:
            return None
        return track.position_ellipse(max(0.0, t_s - track.t_s), self.fusion.ais.params.accel_noise_mps2)

    def targets(self, t_s: float, own_m: tuple[float, float] | None = None) -> Traffic:
        """The live tracks, predicted to ``t_s``, as arrays (a ``Target`` for any one of them on
        demand); ``own_m`` (the own ship, local metres) tells the tracker which tracks to give up
        first when a flood fills it (``TrackerParams.max_tracks``)."""
        if own_m is not None:
            self.tracker.reference_m = own_m
        return self.fusion.traffic(t_s)


MAX_CONTACT_AGE_S = 10.0   # a radar contact's own time may say it is this old (an ARPA's output is ~1 s behind)


def _is_sentence(line) -> bool:
    """An NMEA ``$`` sentence (radar, GNSS), not an AIS ``!`` one: the first of the two marks
    (bytes as a source gives them, or text; read by the decoder it goes to, not here)."""
    if not isinstance(line, (bytes, str)):
        line = str(line)
    marks = (b"$", b"!") if isinstance(line, bytes) else ("$", "!")
    dollar, bang = line.find(marks[0]), line.find(marks[1])
    return dollar != -1 and (bang == -1 or dollar < bang)
