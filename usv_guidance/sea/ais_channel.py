"""The AIS channel: when each vessel reports, and what the report says when it arrives.

Reporting intervals, ITU-R M.1371-5 Annex 1, Table 1 (Class A) and Table 2 (Class B "CS",
the carrier-sense transponder small craft carry), by speed over ground:

=======================================  ===========  ==========================
Class A                                  interval     changing course
=======================================  ===========  ==========================
at anchor or moored, not above 3 kn      3 min        (moving faster: 10 s)
0-14 kn                                  10 s         3 1/3 s
14-23 kn                                 6 s          2 s
above 23 kn                              2 s          2 s
Class B (CS): under 2 kn                 3 min
Class B (CS): 2 kn and above             30 s
=======================================  ===========  ==========================

"Changing course" is not given a number by the Recommendation; here it is a rate of turn
above ``TURNING_DEG_S`` (5 deg in 30 s), which a ship's steady helm never reaches and any
deliberate alteration does. The 3 min of a Class A ship is for one whose navigational
status says she is at anchor or moored, not for one that is merely slow: every vessel the
simulator moves is under way (one that has stopped lies drifting, still reporting every
10 s), so ``moored`` is False unless a caller says otherwise. A Class B "CS" transponder
has no such status and reports every 3 min below 2 kn, whatever she is doing: a slow
Class B boat is seldom heard, as at sea.

A report is the transmitting vessel's true state at its fix, with Gaussian noise on the
position (each axis), COG and SOG, and Class A's rate of turn; it keeps the fix's own time
stamp and reaches each receiver after a latency drawn uniformly between the spec's least and
most, unless lost (each receiver loses its own). Every interval is multiplied by the spec's
``ais_time_factor`` (1 at sea; a Froude model's sensors report as much faster as its time
runs), and is chosen for the vessel a model stands for: her speed x ``ais_speed_factor`` and
her rate of turn x ``ais_time_factor`` (both 1 at sea). Without them a model boat's speeds,
all under 2 kn, put every Class B target on the 3-minute interval: at model scale (a time
factor of 0.19, a speed factor of 1.94) she heard a Class B ship every 35 s -- 180 s of the
usv world's time, against its 30 s -- and dead-reckoned one for 36 s before it turned 89 deg
into her (model random-1-0764 at sea, a collision at 0.12 m).
"""

from __future__ import annotations

import dataclasses
import heapq
import math

import numpy as np

from usv_guidance.sea.spec import SeaSpec
from usv_guidance.tracking import Report
from usv_guidance.units import KNOT_MPS

TURNING_DEG_S = 5.0 / 30.0


def class_a_interval_s(sog_mps: float, turning: bool, moored: bool = False) -> float:
    """ITU-R M.1371-5 Table 1 (see the module's table); ``moored``: her navigational status
    is at anchor or moored."""
    kn = sog_mps / KNOT_MPS
    if moored:
        return 180.0 if kn <= 3.0 else 10.0
    if kn <= 14.0:
        return 10.0 / 3.0 if turning else 10.0
    if kn <= 23.0:
        return 2.0 if turning else 6.0
    return 2.0


def class_b_interval_s(sog_mps: float) -> float:
    """ITU-R M.1371-5 Table 2, Class B "CS": 30 s at 2 kn and above, 3 min under."""
    return 30.0 if sog_mps / KNOT_MPS >= 2.0 else 180.0


class AisChannel:
    """Every transmitter's schedule and every receiver's queue of reports on their way.

    ``transmit(t_s, truths)`` sends the reports due at ``t_s`` of the vessels' true states
    (``tracking.Report`` as a perfect receiver would have it, ``rot_deg_s`` given; each
    transmitter's next is then set by its interval at its present speed and turn); ``deliver(receiver, t_s)`` hands over
    the reports that have reached ``receiver`` by ``t_s``, oldest arrival first. The first
    report of each vessel was made before the run began, at a random phase of its interval
    (a picture already built, not one that starts empty), and is delivered at the start."""

    def __init__(self, spec: SeaSpec, rng: np.random.Generator, transmitters: list[str], receivers: list[str]) -> None:
        self.spec = spec
        self.rng = rng
        self.class_b = {name: bool(rng.random() < spec.ais_class_b_fraction) for name in transmitters}
        self._next_s: dict[str, float] = {}
        self._queues: dict[str, list] = {name: [] for name in receivers}
        self._order = 0
        self.sent = 0
        self.lost = 0

    def interval_s(self, name: str, sog_mps: float, rot_deg_s: float) -> float:
        """The interval to ``name``'s next report at this speed and rate of turn, in the
        channel's time (the module says how a model's are chosen)."""
        spec = self.spec
        turning = abs(rot_deg_s) * spec.ais_time_factor > TURNING_DEG_S
        sog = sog_mps * spec.ais_speed_factor
        base = class_b_interval_s(sog) if self.class_b[name] else class_a_interval_s(sog, turning)
        return base * spec.ais_time_factor

    def transmit(self, t_s: float, truths: list[Report]) -> None:
        for truth in truths:
            name = truth.target_id
            interval = self.interval_s(name, truth.sog_mps, truth.rot_deg_s)
            due = self._next_s.get(name)
            if due is None:            # the report made before the start, at a random phase
                age = float(self.rng.uniform(0.0, interval))
                rad = math.radians(truth.cog_deg)
                back = dataclasses.replace(truth, east_m=truth.east_m - truth.sog_mps * age * math.sin(rad),
                                           north_m=truth.north_m - truth.sog_mps * age * math.cos(rad))
                self._send(t_s - age, back, arrive_s=t_s)
                self._next_s[name] = t_s - age + interval
                due = self._next_s[name]
            if due <= t_s:
                self._send(t_s, truth)
                self._next_s[name] = t_s + interval

    def _send(self, fix_s: float, truth: Report, arrive_s: float | None = None) -> None:
        s = self.spec
        for receiver, queue in self._queues.items():
            if receiver == truth.target_id:
                continue
            self.sent += 1            # one copy per receiver, each lost or delivered on its own
            if self.rng.random() < s.ais_loss_fraction:
                self.lost += 1
                continue
            e = truth.east_m + float(self.rng.normal(0.0, s.ais_position_sigma_m))
            n = truth.north_m + float(self.rng.normal(0.0, s.ais_position_sigma_m))
            cog = (truth.cog_deg + float(self.rng.normal(0.0, s.ais_cog_sigma_deg))) % 360.0
            sog = max(0.0, truth.sog_mps + float(self.rng.normal(0.0, s.ais_sog_sigma_mps)))
            rot = None if self.class_b[truth.target_id] else truth.rot_deg_s
            report = dataclasses.replace(truth, t_s=fix_s, east_m=e, north_m=n, cog_deg=cog, sog_mps=sog, rot_deg_s=rot)
            at = arrive_s if arrive_s is not None else fix_s + float(
                self.rng.uniform(s.ais_latency_min_s, s.ais_latency_max_s))
            self._order += 1
            heapq.heappush(queue, (at, self._order, report))

    def deliver(self, receiver: str, t_s: float) -> list[Report]:
        queue = self._queues[receiver]
        out = []
        while queue and queue[0][0] <= t_s:
            out.append(heapq.heappop(queue)[2])
        return out
