"""Target tracking: one constant-velocity Kalman filter per vessel (filterpy).

State ``x = [east_m, north_m, ve_mps, vn_mps]`` in the local frame. A report
gives a position and, when valid, course and speed over ground; both update the
filter (position-only reports update the position). Times come from the caller
(the daemon's autopilot clock, the simulator's clock): nothing here reads a clock.

Choices, as a seaman would expect them:

* process noise: white acceleration of ``accel_noise_mps2`` (0.05 m/s^2, a ship
  that changes speed or course gently between AIS reports);
* measurement noise: ``pos_sigma_m`` (10 m, AIS/GNSS), or the report's own ``pos_sigma_m``
  where it gives one (a radar's, which grows with range: ``fusion``; its reach, below, grows by
  ``gate_sigma`` of it), and the velocity at AIS accuracy,
  worked out per report from its own speed: along the course ``sog_sigma_mps`` (0.1 m/s:
  ITU-R M.1371 reports SOG to 0.1 kn, from a GNSS good to about that), across it the COG's
  ``cog_sigma_deg`` (2 deg) times the speed -- a fast ship's course is known far better in
  metres per second than a drifting boat's;
* manoeuvres: a velocity innovation beyond ``manoeuvre_nis`` (13.8, the 99.9 % point of
  chi-square with 2 degrees of freedom) says the vessel has turned or changed speed since
  the last report, which the white-acceleration model cannot follow in one step: the
  filter's velocity uncertainty is raised to the innovation itself (and its position
  uncertainty by that velocity over the time since the last report) before the update, so
  the reported course and speed are taken at their own accuracy at once (counted in
  ``stats.manoeuvres``). Without it a 60 deg turn was followed 14 s late with Class A reports
  and 28 s late with Class B;
* rate of turn: a Class A report's ROT (``Report.rot_deg_s``) is kept, and between reports the
  track is predicted along the arc it gives (for at most ``rot_horizon_s``, 10 s: the Class A
  interval; the next report is due by then) -- a turning ship's course now, not at her last
  report;
* gating: a report whose position lies more than ``gate_sigma`` (5) standard
  deviations from the prediction is rejected and counted as an outlier; after
  ``max_outliers`` (3) rejections in a row the track is restarted from the new
  report (the old one was wrong, or the target jumped);
* two places for one vessel: a report further from her track than she can have sailed since
  (``reach_speed_factor`` x the faster of her speeds + ``reach_margin_mps``, over the time
  since, plus ``reach_slack_m``) is no outlier of hers: it opens a second hypothesis for that
  MMSI (``target_id + SECOND``), and both are predicted and handed to the planner -- room is
  kept from each -- while each later report goes to the one it can belong to. Issue 31: AIS
  reports for a ferry's MMSI from 5 km away (a spoofer's, or a second transponder set to the
  same number) restarted her track there twice, no head-on was declared, and she passed the
  boat at 10 m. The conflict is counted (``stats.conflicts``); it is settled when one of them
  has had ``confirm_reports`` reports since the other's last, and the other is not the nearer
  to the own ship (``reference_m``): a near vessel is never given up for a far report -- it
  expires as any track does, after ``timeout_s`` without a report. A report that fits neither
  replaces the farther of the two;
* expiry: a track with no report for ``timeout_s`` (216 s, 1.2 x the longest interval
  ITU-R M.1371 allows: a Class B boat under 2 kn, or a Class A ship at anchor, reports
  every 3 min -- and is no less in the way for it; 60 s dropped such a vessel between every
  two of her reports) is dropped.
* what is not known is room kept: each track's ``radius_m`` (which the planner adds to the
  safe distance) is half her hull's larger dimension plus ``uncertainty_sigmas`` (2, about 95 %)
  standard deviations of her position by her next report (``Track.position_sigma_m``: the
  filter's covariance grown over one reporting interval, or over her age once she is
  overdue), at most ``max_uncertainty_m`` (the daemon and the simulator set it to the safe
  distance: what is not known at most doubles the room). A Class A ship reporting every
  10 s keeps a few metres more; a Class B boat on 30 s, or one overdue, keeps tens. The
  planner's margin thus grows with the track's covariance and with the age of its report,
  and holds still between reports;
* a bounded picture: at most ``max_tracks`` (2,000; a busy port holds a few hundred).
  When a new vessel would exceed it, the expired tracks go first, then the farthest from
  ``reference_m`` (the own ship, set by the caller; the stalest when it is unknown) until
  a tenth of the room is free again. The nearest vessels -- the real threats -- are never
  the ones dropped, and the work of a flood of MMSIs stays bounded (one sort per
  ``max_tracks / 10`` new vessels). Dropped tracks are counted (``stats.evicted``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from filterpy.kalman import KalmanFilter

from usv_guidance.geometry import bearing_deg
from usv_guidance.kinematics import reach_m
from usv_guidance.messages import Target
from usv_guidance.traffic import Traffic


@dataclass(frozen=True)
class TrackerParams:
    accel_noise_mps2: float = 0.05
    pos_sigma_m: float = 10.0
    sog_sigma_mps: float = 0.1
    cog_sigma_deg: float = 2.0
    manoeuvre_nis: float = 13.8
    uncertainty_sigmas: float = 2.0
    max_uncertainty_m: float = math.inf
    rot_horizon_s: float = 10.0
    gate_sigma: float = 5.0
    max_outliers: int = 3
    timeout_s: float = 216.0
    max_tracks: int = 2000
    reach_speed_factor: float = 2.0      # as the own fix's plausibility gate (daemon.plausibility)
    reach_margin_mps: float = 2.0
    reach_slack_m: float = 100.0         # AIS positions ten metres off, a late report, a long hull's antenna
    confirm_reports: int = 5


SECOND = "/2"          # the second hypothesis of a vessel's id (``Tracker``: two places for one vessel)


@dataclass(frozen=True)
class Report:
    """One observation of a vessel in the local frame; ``cog_deg``/``sog_mps`` None when unknown."""

    target_id: str
    t_s: float
    east_m: float
    north_m: float
    cog_deg: float | None = None
    sog_mps: float | None = None
    mmsi: int | None = None
    length_m: float | None = None
    beam_m: float | None = None
    rot_deg_s: float | None = None     # AIS rate of turn (Class A), deg/s, + = to starboard
    pos_sigma_m: float | None = None   # this report's position accuracy (a radar's grows with range); None: the params'


@dataclass
class Track:
    target_id: str
    kf: KalmanFilter
    t_s: float
    last_report_s: float
    mmsi: int | None = None
    length_m: float | None = None
    beam_m: float | None = None
    outliers_in_row: int = 0
    updates: int = 1
    rot_deg_s: float | None = None       # the last report's rate of turn (Class A), deg/s
    interval_s: float = 0.0              # the time between her last two reports (0: one so far)
    rival_reports: int = 0               # reports of her other hypothesis since her last (SECOND)
    # the filter's state as plain floats (east, north, ve, vn, cog_deg, sog_mps), set whenever the
    # filter changes: ``targets`` reads it every control tick for every track, and a filter changes
    # only with a report (about one track in fifty per tick at 10 Hz)
    state: tuple[float, float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    # the filter's covariance per axis as plain floats, (P_ee, P_e,ve, P_ve,ve, P_nn, P_n,vn, P_vn,vn):
    # how far it is from knowing where she is, grown to any later time by ``position_sigma_m``
    spread: tuple[float, float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        self.refresh()

    def refresh(self) -> None:
        """Read the filter's state into ``state``: after every change of ``kf``."""
        x = self.kf.x
        ve, vn = float(x[2]), float(x[3])
        sog = math.hypot(x[2], x[3])
        cog = float(bearing_deg(ve, vn)) if sog > 1e-6 else 0.0
        self.state = (float(x[0]), float(x[1]), ve, vn, cog, float(sog))
        P = self.kf.P
        self.spread = (float(P[0, 0]), float(P[0, 2]), float(P[2, 2]), float(P[1, 1]), float(P[1, 3]), float(P[3, 3]))

    def position_ellipse(self, dt_s: float, accel_noise_mps2: float) -> tuple[float, float, float]:
        """Her position's one-sigma ellipse ``dt_s`` after the filter's time: (semi-major m,
        semi-minor m, the major axis's direction in degrees from north, clockwise, 0-180) -- the
        filter's full position covariance carried forward as ``position_sigma_m`` carries its axes."""
        P = self.kf.P
        g = accel_noise_mps2 ** 2 * dt_s ** 4 / 4.0
        # P_pos(dt) = P_pp + dt (P_pv + P_vp) + dt^2 P_vv + q dt^4 / 4 I  (east, north)
        ee = P[0, 0] + 2.0 * dt_s * P[0, 2] + dt_s * dt_s * P[2, 2] + g
        nn = P[1, 1] + 2.0 * dt_s * P[1, 3] + dt_s * dt_s * P[3, 3] + g
        en = P[0, 1] + dt_s * (P[0, 3] + P[2, 1]) + dt_s * dt_s * P[2, 3]
        mean, half = 0.5 * (ee + nn), math.hypot(0.5 * (ee - nn), en)
        major, minor = math.sqrt(max(mean + half, 0.0)), math.sqrt(max(mean - half, 0.0))
        east_of_major = 0.5 * math.atan2(2.0 * en, ee - nn)      # radians from east, anticlockwise
        return major, minor, (90.0 - math.degrees(east_of_major)) % 180.0

    def position_sigma_m(self, dt_s: float, accel_noise_mps2: float) -> float:
        """One standard deviation of her position ``dt_s`` after the filter's time, along the
        worse axis: the filter's position and velocity uncertainty carried forward, and the
        white acceleration's ``q dt^4 / 4``."""
        pee, pev, pvv, pnn, pnv, pww = self.spread
        grow = accel_noise_mps2 ** 2 * dt_s ** 4 / 4.0
        east = pee + 2.0 * dt_s * pev + dt_s * dt_s * pvv + grow
        north = pnn + 2.0 * dt_s * pnv + dt_s * dt_s * pww + grow
        return math.sqrt(max(east, north, 0.0))


@dataclass
class TrackerStats:
    reports: int = 0
    outliers: int = 0
    restarts: int = 0
    expired: int = 0
    stale_reports: int = 0
    manoeuvres: int = 0
    created: int = 0
    evicted: int = 0
    conflicts: int = 0      # reports she cannot have sailed to: a second hypothesis opened or moved
    settled: int = 0        # conflicts settled: one hypothesis given up
    by_reason: dict = field(default_factory=dict)


class Tracker:
    def __init__(self, params: TrackerParams | None = None) -> None:
        self.params = params or TrackerParams()
        self.tracks: dict[str, Track] = {}
        self.stats = TrackerStats()
        self.reference_m: tuple[float, float] | None = None   # the own ship: the far tracks go first

    # --- filter construction ------------------------------------------------------
    def _new_filter(self, r: Report) -> KalmanFilter:
        p = self.params
        kf = KalmanFilter(dim_x=4, dim_z=4)
        ve, vn = _velocity(r)
        kf.x = np.array([r.east_m, r.north_m, ve or 0.0, vn or 0.0])
        sigma = self._pos_sigma_m(r)
        kf.P = np.eye(4) * sigma**2
        kf.P[2:, 2:] = self._velocity_noise(r) if ve is not None else np.eye(2) * 25.0  # unknown speed: +-5 m/s
        kf.H = np.eye(4)
        kf.R = np.diag([p.pos_sigma_m**2, p.pos_sigma_m**2, 1.0, 1.0])   # per report: _fold
        return kf

    def _pos_sigma_m(self, r: Report) -> float:
        """The report's own position accuracy if it gives one (a radar's), else ``pos_sigma_m``."""
        s = r.pos_sigma_m
        return s if s is not None and math.isfinite(s) and s > 0.0 else self.params.pos_sigma_m

    def _velocity_noise(self, r: Report) -> np.ndarray:
        """[2, 2] (east, north) covariance of a report's velocity: ``sog_sigma_mps`` along its
        course, ``cog_sigma_deg`` x its speed across it (at least 0.05 m/s either way)."""
        p = self.params
        along = max(p.sog_sigma_mps, 0.05) ** 2
        across = max(r.sog_mps * math.radians(p.cog_sigma_deg), 0.05) ** 2
        rad = math.radians(r.cog_deg)
        u = np.array([math.sin(rad), math.cos(rad)])        # along the course (east, north)
        w = np.array([math.cos(rad), -math.sin(rad)])       # across it
        return along * np.outer(u, u) + across * np.outer(w, w)

    def _predict(self, track: Track, t_s: float) -> None:
        dt = t_s - track.t_s
        if dt <= 0:
            return
        q = self.params.accel_noise_mps2**2
        kf = track.kf
        kf.F = np.array([[1, 0, dt, 0], [0, 1, 0, dt], [0, 0, 1, 0], [0, 0, 0, 1]], dtype=float)
        # white-acceleration process noise, Q = G G' q with G = [dt^2/2, dt]
        g2, g3, g4 = dt * dt, dt**3 / 2.0, dt**4 / 4.0
        kf.Q = q * np.array([[g4, 0, g3, 0], [0, g4, 0, g3], [g3, 0, g2, 0], [0, g3, 0, g2]])
        kf.predict()  # x = F x, P = F P F' + Q
        track.t_s = t_s
        track.refresh()

    # --- public -------------------------------------------------------------------
    def update(self, r: Report) -> str:
        """Fold one report in; returns what happened: created | updated | outlier | restarted | stale."""
        self.stats.reports += 1
        if not all(math.isfinite(v) for v in (r.t_s, r.east_m, r.north_m)):
            return self._count("non-finite")
        if r.target_id not in self.tracks and r.target_id + SECOND not in self.tracks:   # a vessel not seen yet
            self.tracks[r.target_id] = self._start(r.target_id, r)
            self.stats.created += 1
            if len(self.tracks) > self.params.max_tracks:
                self._make_room(r.t_s)
                if r.target_id not in self.tracks:
                    return self._count("dropped-far")
            return "created"
        key = self._hypothesis(r)
        if key is None:
            return "conflict"
        if r.t_s < self.tracks[key].last_report_s:  # older than what we have of her: out of order, ignore
            self.stats.stale_reports += 1
            return self._count("stale")
        return self._fold(self.tracks[key], key, r)

    def _hypothesis(self, r: Report) -> str | None:
        """The key of the track ``r`` can belong to (its own, or its second hypothesis), or None
        when it can belong to neither: then a second hypothesis was opened, or the farther of the
        two moved, at ``r`` (see the module docstring)."""
        keys = [k for k in (r.target_id, r.target_id + SECOND) if k in self.tracks]
        fits = []
        for k in keys:
            tr = self.tracks[k]
            self._predict(tr, r.t_s)       # (a report older than the filter: compared where it is now)
            d = math.hypot(r.east_m - tr.state[0], r.north_m - tr.state[1])
            if d <= self._reach_m(tr, r):
                fits.append((d, k))
        if fits:
            return min(fits)[1]
        self.stats.conflicts += 1
        if len(keys) < 2:          # the free one of the two (her first may have expired, her second kept)
            key = r.target_id + SECOND if keys[0] == r.target_id else r.target_id
        else:      # a third place: the farther of the two is moved there, the nearer is never given up
            key = max(keys, key=self._range_m)
        self.tracks[key] = self._start(key, r, like=self.tracks[keys[0]])
        return None

    def _start(self, key: str, r: Report, like: Track | None = None) -> Track:
        """A track begun at ``r``, keeping what ``like`` (the vessel's track so far) knew of her
        identity and hull where ``r`` does not say it."""
        mmsi, length, beam = r.mmsi, r.length_m, r.beam_m
        if like is not None:
            mmsi, length, beam = mmsi or like.mmsi, length or like.length_m, beam or like.beam_m
        return Track(key, self._new_filter(r), r.t_s, r.t_s, mmsi, length, beam, rot_deg_s=_rot(r))

    def _reach_m(self, track: Track, r: Report) -> float:
        """How far from ``track``'s prediction the vessel can be at ``r``: she cannot have sailed
        further since her last report."""
        p = self.params
        fastest = max(track.state[5], r.sog_mps if r.sog_mps is not None and math.isfinite(r.sog_mps) else 0.0)
        # a report that says how far off it may be (a radar's, tens of metres at a few km) may be that much more
        slack = p.reach_slack_m + (p.gate_sigma * self._pos_sigma_m(r) if r.pos_sigma_m is not None else 0.0)
        return reach_m(fastest, r.t_s - track.last_report_s, factor=p.reach_speed_factor,
                       margin_mps=p.reach_margin_mps, slack_m=slack)

    def _range_m(self, key: str) -> float:
        """A track's distance from the own ship (``reference_m``); unknown: her report's age, so
        that the stalest counts as the farthest."""
        tr = self.tracks[key]
        if self.reference_m is None:
            return -tr.last_report_s
        return math.hypot(tr.state[0] - self.reference_m[0], tr.state[1] - self.reference_m[1])

    def _settle(self, key: str) -> None:
        """``key`` was just updated: its rival (the other hypothesis) is given up once it has
        gone ``confirm_reports`` of these without one of its own, unless it is the nearer."""
        base = key[:-len(SECOND)] if key.endswith(SECOND) else key
        other = base if key != base else base + SECOND
        rival = self.tracks.get(other)
        if rival is None:
            return
        rival.rival_reports += 1
        self.tracks[key].rival_reports = 0
        if rival.rival_reports < self.params.confirm_reports or self._range_m(other) < self._range_m(key):
            return
        del self.tracks[other]
        self.stats.settled += 1
        if key != base:        # the second hypothesis was the real one: it takes the vessel's id
            track = self.tracks.pop(key)
            track.target_id = base
            self.tracks[base] = track

    def _fold(self, track: Track, key: str, r: Report) -> str:
        """Fold ``r`` into ``track`` (already predicted to its time, by ``_hypothesis``)."""
        kf = track.kf
        ve, vn = _velocity(r)
        var = self._pos_sigma_m(r) ** 2
        if ve is None:
            H = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0]])
            R = np.diag([var] * 2)
            z = np.array([r.east_m, r.north_m])
        else:
            H, R = kf.H, kf.R.copy()
            R[0, 0] = R[1, 1] = var
            R[2:, 2:] = self._velocity_noise(r)
            z = np.array([r.east_m, r.north_m, ve, vn])
            self._manoeuvre(track, z[2:], R[2:, 2:], r.t_s)
        # gate on position: Mahalanobis distance of the innovation
        S = kf.P[:2, :2] + np.diag([var] * 2)
        nu = z[:2] - kf.x[:2]
        d2 = float(nu @ np.linalg.solve(S, nu))
        if d2 > self.params.gate_sigma**2:
            track.outliers_in_row += 1
            self.stats.outliers += 1
            if track.outliers_in_row >= self.params.max_outliers:
                self.tracks[key] = self._start(key, r, like=track)
                self.stats.restarts += 1
                self._settle(key)
                return "restarted"
            return "outlier"
        kf.update(z, R=R, H=H)  # x = x + K (z - H x)
        track.refresh()
        track.outliers_in_row = 0
        track.interval_s = r.t_s - track.last_report_s
        track.last_report_s = r.t_s
        track.updates += 1
        track.mmsi = r.mmsi or track.mmsi
        track.length_m = r.length_m or track.length_m
        track.beam_m = r.beam_m or track.beam_m
        track.rot_deg_s = _rot(r)
        self._settle(key)
        return "updated"

    def _manoeuvre(self, track: Track, v: np.ndarray, r_v: np.ndarray, t_s: float) -> None:
        """Raise the filter's uncertainty where the reported velocity ``v`` cannot be the one the
        track holds (its innovation beyond ``manoeuvre_nis``): she has manoeuvred since the last report."""
        kf = track.kf
        y = v - kf.x[2:]
        s_v = kf.P[2:, 2:] + r_v
        if float(y @ np.linalg.solve(s_v, y)) <= self.params.manoeuvre_nis:
            return
        dt = max(0.0, t_s - track.last_report_s)
        kf.P[2:, 2:] += np.outer(y, y)
        kf.P[:2, :2] += np.outer(y, y) * (0.5 * dt) ** 2
        self.stats.manoeuvres += 1

    def set_static(self, target_id: str, *, length_m: float | None = None, beam_m: float | None = None) -> None:
        """Dimensions from a static report (no position): kept for the track if it exists."""
        track = self.tracks.get(target_id)
        if track is not None:
            track.length_m = length_m or track.length_m
            track.beam_m = beam_m or track.beam_m

    def targets(self, t_s: float) -> list[Target]:
        """Every live track predicted to ``t_s``; tracks silent for longer than the timeout are dropped."""
        return list(self.traffic(t_s))

    def traffic(self, t_s: float) -> Traffic:
        """``targets`` as arrays (``usv_guidance.traffic``): the planner screens them all at once and
        makes a ``Target`` only for those near enough to look at."""
        ids, east, north, cog, sog, mmsi, radius, fixed = [], [], [], [], [], [], [], []
        for tid in list(self.tracks):
            track = self.tracks[tid]
            if t_s - track.last_report_s > self.params.timeout_s:
                del self.tracks[tid]
                self.stats.expired += 1
                continue
            dt = max(0.0, t_s - track.t_s)
            e, n, ve, vn, c, v = track.state
            # predicted without touching the filter: straight on, or along her reported turn
            ids.append(tid)
            rot = track.rot_deg_s
            if rot is not None and abs(rot) > 1e-3 and v > 0.0:
                turning = min(dt, self.params.rot_horizon_s)
                w = math.radians(rot)
                h0 = math.radians(c)
                h1 = h0 + w * turning
                e += v / w * (math.cos(h0) - math.cos(h1)) + v * math.sin(h1) * (dt - turning)
                n += v / w * (math.sin(h1) - math.sin(h0)) + v * math.cos(h1) * (dt - turning)
                c = math.degrees(h1) % 360.0
            else:
                e, n = e + ve * dt, n + vn * dt
            east.append(e)
            north.append(n)
            cog.append(c)
            sog.append(v)
            mmsi.append(track.mmsi)
            # her hull, and how far from where the track puts her she may be (``uncertainty_sigmas``)
            radius.append(0.5 * max(track.length_m or 0.0, track.beam_m or 0.0) + self.unknown_m(track, dt))
            fixed.append(track.last_report_s)
        return Traffic(ids, east, north, cog, sog, radius, mmsi, fixed)

    def unknown_m(self, track: Track, dt_s: float) -> float:
        """The room kept for where she may be: ``uncertainty_sigmas`` x her position's sigma by
        her next report (at least one reporting interval on from the filter's time, more once
        she is overdue), at most ``max_uncertainty_m``. Over one interval it holds still: room
        that grew and shrank with every report would swing the planner's choice with it."""
        p = self.params
        ahead = max(dt_s, track.interval_s)
        return min(p.max_uncertainty_m, p.uncertainty_sigmas * track.position_sigma_m(ahead, p.accel_noise_mps2))

    def _make_room(self, t_s: float) -> None:
        """Expired tracks first, then the farthest (or stalest), down to 90 % of ``max_tracks``."""
        timeout = self.params.timeout_s
        for tid in [tid for tid, tr in self.tracks.items() if t_s - tr.last_report_s > timeout]:
            del self.tracks[tid]
            self.stats.expired += 1
        keep = int(0.9 * self.params.max_tracks)
        if len(self.tracks) <= keep:
            return
        ids = list(self.tracks)
        if self.reference_m is not None:
            e0, n0 = self.reference_m
            order = np.argsort(np.fromiter(((tr.kf.x[0] - e0) ** 2 + (tr.kf.x[1] - n0) ** 2
                                            for tr in self.tracks.values()), float, len(ids)), kind="stable")
        else:
            order = np.argsort(-np.fromiter((tr.last_report_s for tr in self.tracks.values()), float, len(ids)),
                               kind="stable")
        for k in order[keep:]:
            del self.tracks[ids[k]]
            self.stats.evicted += 1

    def _count(self, reason: str) -> str:
        self.stats.by_reason[reason] = self.stats.by_reason.get(reason, 0) + 1
        return reason


def _rot(r: Report) -> float | None:
    return r.rot_deg_s if r.rot_deg_s is not None and math.isfinite(r.rot_deg_s) else None


def _velocity(r: Report) -> tuple[float | None, float | None]:
    if r.cog_deg is None or r.sog_mps is None or not (math.isfinite(r.cog_deg) and math.isfinite(r.sog_mps)):
        return None, None
    rad = math.radians(r.cog_deg)
    return r.sog_mps * math.sin(rad), r.sog_mps * math.cos(rad)
