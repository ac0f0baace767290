"""The other vessels of a scenario, and their AIS_VESSEL reports.

Traffic sails by the scenario's guidance (``straight`` or a planner) and sees
the MAVLink boat as a target. AIS reports come at irregular intervals as class A
transponders underway send them (uniform 2-10 s, seeded) with Gaussian position
noise (``position_noise_m``, 3 m by default), as MAVLink AIS_VESSEL and/or as NMEA
``!AIVDM`` sentences (types 1 and 5), so that OpenCPN or the daemon's ``--ais`` can
take them. A vessel without an MMSI carries no AIS.

A radar beside the autopilot (``usv-sitl --radar-out``) sees every vessel within its range,
AIS or not, once a scan (``RADAR_SCAN_S``, 2.5 s: a 24 rpm antenna), and its ARPA sends each
as a ``$RATTM`` (range and true bearing from the boat, true course and speed; or a ``$RATLL``,
its latitude and longitude) with the errors ``radar.RadarParams`` allows, at the scenario's UTC
time (the SYSTEM_TIME's clock).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from pyais import encode_dict

from usv_guidance.link.mav import mavlink
from usv_guidance.geo import LocalFrame
from usv_guidance.guidance import Guidance, Snapshot
from usv_guidance.kinematics import KinematicState, VesselLimits, step
from usv_guidance.messages import OwnShip, Target
from usv_guidance.radar import RadarParams, encode_tll, encode_ttm
from usv_guidance.scenario import KNOT_MPS, Scenario, VesselSpec
from usv_guidance.sim.world import guidance_for
from sitl_bridge.record import Thinned


RADAR_SCAN_S = 2.5
RADAR_RANGE_M = 12 * 1852.0   # IMO MSC.192(79) 5.25.1.3: tracking to at least 12 NM


@dataclass
class Ship:
    spec: VesselSpec
    guidance: Guidance
    limits: VesselLimits
    state: KinematicState
    next_report_s: float = 0.0
    reports: int = 0
    track: list = field(default_factory=Thinned)     # bounded (sitl_bridge.record)
    done: bool = False

    def as_target(self) -> Target:
        s = self.state
        return Target(self.spec.name, s.east_m, s.north_m, s.heading_deg, s.speed_mps, self.spec.mmsi)


class Traffic:
    def __init__(self, scenario: Scenario, grid, rng: np.random.Generator, frame: LocalFrame,
                 position_noise_m: float = 3.0, interval_s: tuple[float, float] = (2.0, 10.0)) -> None:
        self.frame = frame
        self.rng = rng
        self.noise_m = position_noise_m
        self.interval_s = interval_s
        self.ships: list[Ship] = []
        self.next_scan_s = 0.0
        for spec in scenario.vessels:
            if spec.guidance == "mavlink":
                continue
            _, guidance = guidance_for(scenario, spec, grid, None)
            state = KinematicState(spec.start_m[0], spec.start_m[1], spec.heading_deg, spec.speed_mps)
            ship = Ship(spec, guidance, VesselLimits(spec.max_turn_rate_deg_s, spec.max_accel_mps2), state,
                        next_report_s=float(rng.uniform(0.0, interval_s[0])))
            self.ships.append(ship)

    def step(self, t_s: float, dt_s: float, boat: Target) -> None:
        targets = [s.as_target() for s in self.ships] + [boat]
        for i, ship in enumerate(self.ships):
            if ship.done:
                continue
            s = ship.state
            own = OwnShip(s.east_m, s.north_m, s.heading_deg, s.speed_mps, t_s)
            sp = ship.guidance.step(Snapshot(own, tuple(t for j, t in enumerate(targets) if j != i)))
            if sp.mode == "arrived":
                ship.done = True
                ship.state = KinematicState(s.east_m, s.north_m, s.heading_deg, 0.0)
            else:
                ship.state = step(s, sp.heading_deg, sp.speed_mps, dt_s, ship.limits)

    def record(self, t_s: float) -> None:
        for ship in self.ships:
            s = ship.state
            ship.track.append([round(t_s, 3), round(s.east_m, 3), round(s.north_m, 3), round(s.heading_deg, 2),
                               round(s.speed_mps, 3)])

    def due(self, t_s: float) -> list[tuple[Ship, float, float]]:
        """Ships whose next AIS report is due, each with its reported (noisy) position (lat, lon)."""
        out = []
        for ship in self.ships:
            if t_s < ship.next_report_s or ship.spec.mmsi is None:
                continue
            ship.next_report_s = t_s + float(self.rng.uniform(*self.interval_s))
            s = ship.state
            e = s.east_m + float(self.rng.normal(0.0, self.noise_m))
            n = s.north_m + float(self.rng.normal(0.0, self.noise_m))
            ship.reports += 1
            out.append((ship, *self.frame.enu2geodetic(e, n)))
        return out

    def radar(self, t_s: float, utc_s: float, boat: Target, range_m: float = RADAR_RANGE_M, tll: bool = False,
              params: RadarParams | None = None) -> list[str]:
        """A scan's ARPA sentences, if one is due at ``t_s``: one per vessel within ``range_m``
        of ``boat`` (the target number is her place in the scenario, from 1), with range, bearing,
        course and speed errors of one standard deviation of ``params``."""
        if t_s < self.next_scan_s:
            return []
        self.next_scan_s = t_s + RADAR_SCAN_S
        p = params or RadarParams()
        rng = self.rng
        out = []
        for number, ship in enumerate(self.ships, start=1):
            s = ship.state
            de, dn = s.east_m - boat.east_m, s.north_m - boat.north_m
            true_range = math.hypot(de, dn)
            if true_range > range_m or number > 99:      # TTM's target numbers are two digits
                continue
            rng_m = max(0.0, true_range + float(rng.normal(0.0, max(p.range_sigma_m, p.range_sigma_fraction * true_range))))
            brg = math.degrees(math.atan2(de, dn)) + float(rng.normal(0.0, p.bearing_sigma_deg))
            speed = max(0.0, s.speed_mps + float(rng.normal(0.0, p.speed_sigma_mps)))
            course = s.heading_deg + float(rng.normal(0.0, p.course_sigma_deg))
            name = ship.spec.name.upper()[:12]
            if tll:
                e = boat.east_m + rng_m * math.sin(math.radians(brg))
                n = boat.north_m + rng_m * math.cos(math.radians(brg))
                out.append(encode_tll(number, *self.frame.enu2geodetic(e, n), utc_s, name=name))
            else:
                out.append(encode_ttm(number, rng_m, brg, speed, course, utc_s, name=name))
        return out

    def ais_vessel(self, ship: Ship, mav, lat: float, lon: float):
        s = ship.state
        length = ship.spec.length_m or 20.0
        beam = ship.spec.beam_m or 6.0
        flags = (mavlink.AIS_FLAGS_POSITION_ACCURACY | mavlink.AIS_FLAGS_VALID_COG | mavlink.AIS_FLAGS_VALID_VELOCITY
                 | mavlink.AIS_FLAGS_VALID_DIMENSIONS | mavlink.AIS_FLAGS_VALID_NAME)
        bow = int(round(length * 0.6))
        return mav.ais_vessel_encode(
            ship.spec.mmsi, int(round(lat * 1e7)), int(round(lon * 1e7)),
            int(round(s.heading_deg * 100)) % 36000, int(round(s.heading_deg * 100)) % 36000,
            min(65534, int(round(s.speed_mps * 100))), 0, mavlink.AIS_NAV_STATUS_UNDER_WAY, mavlink.AIS_TYPE_CARGO,
            bow, int(round(length)) - bow, int(round(beam / 2)), int(round(beam)) - int(round(beam / 2)),
            b"", ship.spec.name.encode("ascii", "replace")[:20], 0, flags)

    def nmea(self, ship: Ship, lat: float, lon: float) -> list[str]:
        """The same report as NMEA ``!AIVDM`` sentences (pyais): type 1 each time, type 5 (name,
        dimensions) with the first report and every tenth after, as a class A transponder does."""
        s = ship.state
        out = encode_dict({"type": 1, "mmsi": ship.spec.mmsi, "status": 0, "lat": lat, "lon": lon,
                           "speed": round(s.speed_mps / KNOT_MPS, 1), "course": round(s.heading_deg, 1) % 360,
                           "heading": int(round(s.heading_deg)) % 360, "accuracy": 1}, radio_channel="A", talker_id="AI", sentence_type="VDM")
        if ship.reports % 10 == 1:
            length = ship.spec.length_m or 20.0
            beam = ship.spec.beam_m or 6.0
            bow = int(round(length * 0.6))
            out += encode_dict({"type": 5, "mmsi": ship.spec.mmsi, "shipname": ship.spec.name.upper()[:20],
                                "to_bow": bow, "to_stern": int(round(length)) - bow, "to_port": int(round(beam / 2)),
                                "to_starboard": int(round(beam)) - int(round(beam / 2)), "ship_type": 70},
                               radio_channel="A", talker_id="AI", sentence_type="VDM", seq_id=ship.reports % 10)
        return out
