"""AIS and radar as one traffic picture: a track per vessel, whichever sensor sees her.

AIS reports go to one ``tracking.Tracker`` (keyed by MMSI), radar (ARPA) contacts to another
(keyed ``radar:N`` by the radar's target number), each with its own sensor's accuracy: AIS
positions at ``TrackerParams.pos_sigma_m``, radar positions at ``radar.RadarParams`` for their
range, ARPA course and speed at the radar's accuracy. The two are not folded into one
filter: AIS reports arrive 1-3 s late and out of step with the radar's scans, and one filter
would refuse the older of two reports as stale. Instead the tracks are **associated**:

* a radar track and an AIS track are the same vessel when, at the radar report's time, their
  positions differ by no more than ``GATE_SIGMAS`` (3) standard deviations of the two tracks'
  positions together plus half her AIS length (an AIS antenna may be anywhere along her hull,
  a radar sees the middle of her echo), and their velocities by no more than ``GATE_SIGMAS``
  standard deviations of the two velocities plus ``SPEED_SLACK_MPS`` (0.5 m/s);
* a pair is made after ``CONFIRM_REPORTS`` (3) radar reports in a row pass the gate against
  the same AIS track, and undone after as many in a row fail it -- one coincidence of two
  vessels passing each other does not merge them, and a pair stays put through one bad scan.
  A pair is judged again only on an AIS report newer than when it was last judged: an AIS
  track that has heard nothing since is a prediction, and a vessel that slowed or turned
  meanwhile is still the one the radar sees (the pair then takes the radar's picture of her,
  below). Each track has at most one partner (the nearest, when two would pass);
* a pair hands the planner **one target**: her AIS identity (MMSI, name, hull) and the
  position and velocity of whichever of the two tracks knows better where she is now (the
  smaller position uncertainty, ``Tracker.unknown_m``): mostly AIS near by, the radar when the
  AIS report is old (a Class B vessel's 30 s, a late or lost report) or far off. Its room is
  her hull plus that track's uncertainty;
* a radar track without a partner is its own target, without an MMSI or a hull: a kayak, a
  fishing boat, a ship whose AIS is off. It is avoided like any other;
* a radar target the radar reports lost (``L``) is not updated; it coasts and is given up
  ``RADAR_TIMEOUT_S`` (30 s: about ten scans of a 24 rpm radar, twice what IMO asks an ARPA to
  keep a fading target for -- 5 scans of 10) after its last tracked report.

``sources(target_id)`` says which sensors a target of the picture comes from: ``("ais",)``,
``("radar",)`` or ``("ais", "radar")``.

A TTM's range and bearing are measured from the own ship at the sentence's time:
``OwnTrack`` keeps her recent positions (``note_own``), and a contact is placed from where
she was then (``own_at``), interpolated between fixes; a contact more than
``OWN_GAP_S`` from any known own position is not placed (``no-own-position``).

Pure: times and positions come from the caller (the daemon, the ``ais`` command, the tests).
"""

from __future__ import annotations

import math
from collections import Counter, deque
from dataclasses import replace

import numpy as np

from usv_guidance.radar import OwnAt, RadarContact, RadarParams, contact_position_m, contact_sigma_m, contact_velocity
from usv_guidance.tracking import Report, Track, Tracker, TrackerParams
from usv_guidance.traffic import Traffic

GATE_SIGMAS = 3.0
SPEED_SLACK_MPS = 0.5
CONFIRM_REPORTS = 3
RADAR_TIMEOUT_S = 30.0
OWN_GAP_S = 5.0           # a radar contact this far in time from every own position is not placed
OWN_KEEP_S = 120.0        # how much of her own track is kept
RADAR = "radar:"          # the prefix of a radar track's id


class OwnTrack:
    """The own ship's recent positions (local frame), to place a TTM from where she was."""

    def __init__(self) -> None:
        self._points: deque[tuple[float, float, float, float, float, float]] = deque()

    def note(self, t_s: float, east_m: float, north_m: float, heading_deg: float, ve_mps: float = 0.0,
             vn_mps: float = 0.0) -> None:
        if not all(math.isfinite(v) for v in (t_s, east_m, north_m, heading_deg, ve_mps, vn_mps)):
            return
        pts = self._points
        if pts and t_s < pts[-1][0]:        # a fix older than the last: the history is newest last
            return
        pts.append((t_s, east_m, north_m, heading_deg, ve_mps, vn_mps))
        while pts and pts[0][0] < t_s - OWN_KEEP_S:
            pts.popleft()

    def clear(self) -> None:
        self._points.clear()

    def at(self, t_s: float) -> OwnAt | None:
        """Where she was at ``t_s``: between two positions, interpolated; before the first or after
        the last, carried on at her velocity for up to ``OWN_GAP_S``; None beyond that."""
        pts = self._points
        if not pts:
            return None
        if t_s >= pts[-1][0] or t_s <= pts[0][0]:
            p = pts[-1] if t_s >= pts[-1][0] else pts[0]
            dt = t_s - p[0]
            if abs(dt) > OWN_GAP_S:
                return None
            return OwnAt(p[1] + p[4] * dt, p[2] + p[5] * dt, p[3], p[4], p[5])
        hi = next(k for k in range(len(pts) - 1, -1, -1) if pts[k][0] <= t_s) + 1
        a, b = pts[hi - 1], pts[hi]
        if b[0] - a[0] > 2.0 * OWN_GAP_S:      # a gap in her fixes: nothing known in between
            return None
        w = (t_s - a[0]) / (b[0] - a[0]) if b[0] > a[0] else 1.0
        turn = (b[3] - a[3] + 180.0) % 360.0 - 180.0
        return OwnAt(a[1] + w * (b[1] - a[1]), a[2] + w * (b[2] - a[2]), (a[3] + w * turn) % 360.0,
                     a[4] + w * (b[4] - a[4]), a[5] + w * (b[5] - a[5]))


def _predicted(track: Track, t_s: float) -> tuple[float, float, float, float]:
    """(east, north, ve, vn) of a track at ``t_s``, straight on from its filter's time."""
    e, n, ve, vn, _, _ = track.state
    dt = t_s - track.t_s
    return e + ve * dt, n + vn * dt, ve, vn


def _velocity_sigma_mps(track: Track) -> float:
    return math.sqrt(max(track.spread[2], track.spread[5], 0.0))


class SensorFusion:
    """The AIS tracker, the radar tracker and the pairs between them (see the module docstring)."""

    def __init__(self, ais_params: TrackerParams | None = None, radar_params: RadarParams | None = None,
                 radar_timeout_s: float = RADAR_TIMEOUT_S) -> None:
        ais_params = ais_params or TrackerParams()
        self.radar_params = radar_params or RadarParams()
        rp = self.radar_params
        self.ais = Tracker(ais_params)
        # the radar's tracks: its accuracy; AIS's reach, room and bounds otherwise
        self.radar = Tracker(replace(ais_params, pos_sigma_m=rp.range_sigma_m, sog_sigma_mps=rp.speed_sigma_mps,
                                     cog_sigma_deg=rp.course_sigma_deg, timeout_s=radar_timeout_s))
        self.own = OwnTrack()
        self.pairs: dict[str, str] = {}          # radar track id -> AIS track id
        self._candidate: dict[str, tuple[str, int]] = {}   # radar id -> (AIS id, reports in a row in the gate)
        self._misses: Counter = Counter()        # radar id -> reports in a row out of its partner's gate
        self._judged: dict[str, float] = {}      # radar id -> its partner's last report when the pair was judged
        self.stats: Counter = Counter()

    # --- input --------------------------------------------------------------------
    def note_own(self, t_s: float, east_m: float, north_m: float, heading_deg: float, ve_mps: float = 0.0,
                 vn_mps: float = 0.0) -> None:
        """The own ship's position at ``t_s`` (a fix), for the TTMs measured from her."""
        self.own.note(t_s, east_m, north_m, heading_deg, ve_mps, vn_mps)

    def on_ais(self, report: Report) -> str:
        return self.ais.update(report)

    def on_radar(self, c: RadarContact, t_s: float, frame) -> str:
        """Fold one radar contact measured at ``t_s`` in; returns what happened: lost (a lost
        target: nothing to fold), no-own-position, or the tracker's outcome."""
        if c.status == "L":
            return "lost"
        own = self.own.at(t_s)
        where = contact_position_m(c, own, frame)
        if where is None or not all(math.isfinite(v) for v in where):
            return "no-own-position"
        cog, sog = contact_velocity(c, own)
        rid = f"{RADAR}{c.target}"
        outcome = self.radar.update(Report(rid, t_s, where[0], where[1], cog, sog,
                                           pos_sigma_m=contact_sigma_m(c, self.radar_params, own, where)))
        if outcome in ("created", "updated", "restarted"):
            self._associate(rid, t_s)
        return outcome

    # --- association --------------------------------------------------------------
    def same_vessel(self, radar_track: Track, ais_track: Track, t_s: float) -> bool:
        """The gate of the module docstring: could these two tracks be one vessel at ``t_s``?"""
        return self._apart_m(radar_track, ais_track, t_s) is not None

    def _apart_m(self, radar_track: Track, ais_track: Track, t_s: float) -> float | None:
        """How far apart the two tracks put her at ``t_s`` when they pass the gate, else None."""
        er, nr, ver, vnr = _predicted(radar_track, t_s)
        ea, na, vea, vna = _predicted(ais_track, t_s)
        apart_m = math.hypot(er - ea, nr - na)
        accel = self.ais.params.accel_noise_mps2
        sr = radar_track.position_sigma_m(max(0.0, t_s - radar_track.t_s), accel)
        sa = ais_track.position_sigma_m(max(0.0, t_s - ais_track.t_s), accel)
        if apart_m > GATE_SIGMAS * math.hypot(sr, sa) + 0.5 * (ais_track.length_m or 0.0):
            return None
        gate_mps = GATE_SIGMAS * math.hypot(_velocity_sigma_mps(radar_track), _velocity_sigma_mps(ais_track))
        return apart_m if math.hypot(ver - vea, vnr - vna) <= gate_mps + SPEED_SLACK_MPS else None

    def _associate(self, rid: str, t_s: float) -> None:
        rtrack = self.radar.tracks[rid]
        partner = self.pairs.get(rid)
        if partner is not None:
            atrack = self.ais.tracks.get(partner)
            if atrack is not None and atrack.last_report_s <= self._judged.get(rid, -math.inf):
                return                           # nothing new from her AIS: the pair stands
            if atrack is not None:
                self._judged[rid] = atrack.last_report_s
            if atrack is not None and self.same_vessel(rtrack, atrack, t_s):
                self._misses.pop(rid, None)
                return
            self._misses[rid] += 1
            if atrack is not None and self._misses[rid] < CONFIRM_REPORTS:
                return
            del self.pairs[rid]                  # she and that AIS track part: each its own target again
            self._misses.pop(rid, None)
            self._judged.pop(rid, None)
            self.stats["separated"] += 1
        taken = set(self.pairs.values())
        best = None
        for aid, atrack in self.ais.tracks.items():
            d = None if aid in taken else self._apart_m(rtrack, atrack, t_s)
            if d is not None and (best is None or d < best[0]):
                best = (d, aid)
        if best is None:
            self._candidate.pop(rid, None)
            return
        aid = best[1]
        was, count = self._candidate.get(rid, (None, 0))
        count = count + 1 if was == aid else 1
        if count < CONFIRM_REPORTS:
            self._candidate[rid] = (aid, count)
            return
        self._candidate.pop(rid, None)
        self.pairs[rid] = aid
        self._judged[rid] = self.ais.tracks[aid].last_report_s
        self.stats["associated"] += 1

    # --- output -------------------------------------------------------------------
    def partner(self, target_id: str) -> str | None:
        """The other track of a pair: the AIS id of a radar track, the radar id of an AIS one."""
        if target_id in self.pairs:
            return self.pairs[target_id]
        return next((r for r, a in self.pairs.items() if a == target_id), None)

    def radar_knows_better(self, radar_track: Track, ais_track: Track, t_s: float) -> bool:
        """Of a pair, the radar's track gives her position and velocity at ``t_s``: its room for
        what is not known (``Tracker.unknown_m``) is the smaller."""
        return (self.radar.unknown_m(radar_track, max(0.0, t_s - radar_track.t_s))
                < self.ais.unknown_m(ais_track, max(0.0, t_s - ais_track.t_s)))

    def track_of(self, target_id: str, t_s: float) -> Track | None:
        """The track that gives a target of ``traffic`` her position at ``t_s``."""
        if target_id.startswith(RADAR):
            return self.radar.tracks.get(target_id)
        atrack = self.ais.tracks.get(target_id)
        rtrack = self.radar.tracks.get(self.partner(target_id) or "")
        if atrack is not None and rtrack is not None and self.radar_knows_better(rtrack, atrack, t_s):
            return rtrack
        return atrack

    def sources(self, target_id: str) -> tuple[str, ...]:
        """Which sensors a target of ``traffic`` comes from."""
        if target_id.startswith(RADAR):
            return ("ais", "radar") if target_id in self.pairs else ("radar",)
        return ("ais", "radar") if target_id in self.pairs.values() else ("ais",)

    def traffic(self, t_s: float) -> Traffic:
        """Every vessel once, predicted to ``t_s``: the AIS tracks, each paired one with the better
        known of its two tracks' position and velocity, and the radar tracks without a partner.
        With no radar track this is the AIS tracker's traffic itself."""
        ais = self.ais.traffic(t_s)
        if not self.radar.tracks:
            return ais
        radar = self.radar.traffic(t_s)          # (gives up the radar tracks silent too long)
        for rid in [r for r, a in self.pairs.items() if r not in self.radar.tracks or a not in self.ais.tracks]:
            del self.pairs[rid]                  # one of the two expired: the other goes on alone
            self._judged.pop(rid, None)
            self.stats["separated"] += 1
        if not len(radar):
            return ais
        where = {tid: i for i, tid in enumerate(ais.ids)}
        east, north, cog, sog = (list(a) for a in (ais.east_m, ais.north_m, ais.cog_deg, ais.sog_mps))
        radius = list(ais.radius_m)
        fixed = list(ais.fixed_s) if ais.fixed_s is not None else [math.inf] * len(ais)
        ids, mmsi = list(ais.ids), list(ais.mmsi)
        for j, rid in enumerate(radar.ids):
            i = where.get(self.pairs.get(rid, ""))
            if i is None:                        # radar only: her own target
                ids.append(rid)
                mmsi.append(None)
                east.append(radar.east_m[j]), north.append(radar.north_m[j])
                cog.append(radar.cog_deg[j]), sog.append(radar.sog_mps[j])
                radius.append(radar.radius_m[j]), fixed.append(radar.fixed_s[j])
                continue
            atrack = self.ais.tracks[ais.ids[i]]
            if self.radar_knows_better(self.radar.tracks[rid], atrack, t_s):
                hull_m = 0.5 * max(atrack.length_m or 0.0, atrack.beam_m or 0.0)
                east[i], north[i], cog[i], sog[i] = radar.east_m[j], radar.north_m[j], radar.cog_deg[j], radar.sog_mps[j]
                radius[i], fixed[i] = hull_m + radar.radius_m[j], radar.fixed_s[j]
        return Traffic(ids, np.array(east), np.array(north), np.array(cog), np.array(sog), np.array(radius), mmsi,
                       np.array(fixed))
