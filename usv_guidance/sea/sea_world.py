"""One run's imperfect sea: what each guided vessel is told, and how her real hull moves.

* **Targets through the tracker.** Every vessel transmits on the ``AisChannel``; each guided
  vessel has her own ``Tracker`` (the daemon's, ``usv_guidance.tracking``) and her planner sees
  only its tracks, predicted to the step's time -- never another vessel's true state.
  The tracker is told what the channel promises (``tracker_params``): the position, COG and
  SOG noise, and a timeout that
  outlasts the longest reporting interval in force (a Class B vessel under 2 kn, 3 min:
  a vessel at anchor is no less in the way for reporting seldom).
* **Own GNSS.** The planner reads her newest fix: her true position plus Gaussian noise of
  ``gnss_sigma_m`` per axis. At ``gnss_rate_hz`` above the planner's rate each step's fix is
  a new one; below it, the fix held since the last one.
* **The real hull.** Her turn rate and acceleration are the model's times the spec's
  factors (the planner keeps its model: it does not know), and the current and leeway
  carry her over the ground each step.
"""

from __future__ import annotations

import math

import numpy as np

from usv_guidance.kinematics import VesselLimits
from usv_guidance.sea.ais_channel import AisChannel
from usv_guidance.sea.spec import SeaSpec
from usv_guidance.tracking import Report, Tracker, TrackerParams
from usv_guidance.traffic import Traffic


def tracker_params(spec: SeaSpec, safe_distance_m: float = math.inf) -> TrackerParams:
    """The daemon's tracker, told the channel's accuracy: position ``ais_position_sigma_m``,
    SOG and COG noise as the channel's; the tracker's own expiry (1.2 x AIS's longest reporting
    interval, ``TrackerParams.timeout_s``) and its turn carried on for one Class A interval,
    both in the channel's time (x ``ais_time_factor``); the velocity noise the tracker works
    out per report, from its own speed; the room kept for what is not known at most
    ``safe_distance_m`` more (``TrackerParams.max_uncertainty_m``)."""
    return TrackerParams(pos_sigma_m=max(spec.ais_position_sigma_m, 1e-3), sog_sigma_mps=spec.ais_sog_sigma_mps,
                         cog_sigma_deg=spec.ais_cog_sigma_deg,
                         timeout_s=TrackerParams.timeout_s * spec.ais_time_factor,
                         rot_horizon_s=TrackerParams.rot_horizon_s * spec.ais_time_factor,
                         max_uncertainty_m=safe_distance_m)


class SeaWorld:
    def __init__(self, spec: SeaSpec, vessels, guided: list[str], dt_s: float, safe_distance_m: float = math.inf) -> None:
        """``vessels``: every vessel's ``VesselSpec`` (all transmit); ``guided``: the names of those
        that receive (each with her own tracker)."""
        self.spec = spec
        self.rng = np.random.default_rng(spec.seed)
        self.dt_s = dt_s
        self.statics = {v.name: (v.mmsi, v.length_m, v.beam_m) for v in vessels}
        self.channel = AisChannel(spec, self.rng, [v.name for v in vessels], guided)
        params = tracker_params(spec, safe_distance_m)
        self.trackers = {name: Tracker(params) for name in guided}
        self._heading: dict[str, float] = {}
        self._fix: dict[str, tuple[float, float, float]] = {}   # name -> (t_s, east, north) of the newest fix
        self.drift_m = tuple(v * dt_s for v in spec.drift_mps)

    def hull(self, limits: VesselLimits) -> VesselLimits:
        """The real hull of a guided vessel whose model is ``limits``."""
        return VesselLimits(limits.max_turn_rate_deg_s * self.spec.turn_rate_factor,
                            limits.max_accel_mps2 * self.spec.accel_factor)

    def transmit(self, t_s: float, states: dict[str, tuple[float, float, float, float]]) -> None:
        """Every vessel's reports due at ``t_s``; ``states``: name -> (east, north, heading, speed)
        true, the heading's change since the last call giving her rate of turn."""
        truths = []
        for name, (e, n, h, v) in states.items():
            before = self._heading.get(name, h)
            rot = ((h - before + 180.0) % 360.0 - 180.0) / self.dt_s
            self._heading[name] = h
            mmsi, length, beam = self.statics[name]
            truths.append(Report(name, t_s, e, n, h, v, mmsi, length, beam, rot))
        self.channel.transmit(t_s, truths)

    def traffic_for(self, name: str, t_s: float) -> Traffic:
        """What ``name``'s planner sees at ``t_s``: her tracker after the reports that reached her."""
        tracker = self.trackers[name]
        for report in self.channel.deliver(name, t_s):
            tracker.update(report)
        return tracker.traffic(t_s)

    def fix(self, name: str, t_s: float, east_m: float, north_m: float) -> tuple[float, float]:
        """Her GNSS position at ``t_s``: a new fix when one is due at ``gnss_rate_hz``, else the last."""
        held = self._fix.get(name)
        if held is None or t_s - held[0] >= 1.0 / self.spec.gnss_rate_hz - 1e-9:
            sigma = self.spec.gnss_sigma_m
            held = (t_s, east_m + float(self.rng.normal(0.0, sigma)), north_m + float(self.rng.normal(0.0, sigma)))
            self._fix[name] = held
        return held[1], held[2]
