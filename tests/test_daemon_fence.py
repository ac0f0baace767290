"""The autopilot's fence and rally points: downloaded with the mission (MAVLink mission types
1 and 2), the fence's zones rocks on the grid as a plan's are, and downloaded again when the
autopilot says its plan changed (a new item count in MISSION_CURRENT, an upload it acked)."""

from __future__ import annotations

import math

from mavhelpers import AP, FRAME, GCS, heartbeat, position, texts, wire

from sitl_bridge.autopilot import Autopilot
from usv_guidance.daemon.core import DaemonConfig, GuidanceDaemon
from usv_guidance.kinematics import VesselLimits
from usv_guidance.link.mav import MODE_HOLD, mavlink as A

ROUTE = [(0, 400), (300, 400), (300, 800)]
ISLET = (0.0, 200.0, 40.0)   # an exclusion circle on the first leg: east, north, radius


def item(seq, mtype, cmd, e, n, p1=0.0, frame=A.MAV_FRAME_GLOBAL):
    lat, lon = FRAME.enu2geodetic(e, n)
    return GCS.mission_item_int_encode(1, 1, seq, frame, cmd, 0, 1, p1, 0, 0, 0, int(round(lat * 1e7)),
                                       int(round(lon * 1e7)), 0.0, mtype)


def upload(ap, mtype, items, t=0.0):
    """A ground station's upload; the autopilot's MISSION_ACKs (the last ends it)."""
    out = [m for _, m in ap.handle(wire(GCS.mission_count_encode(1, 1, len(items), mtype), GCS), 0, t)]
    for it in items:
        out = [m for _, m in ap.handle(wire(it, GCS), 0, t)]
    return [m for m in out if m.get_type() == "MISSION_ACK"]


class World:
    def __init__(self, daemon, ap):
        self.d, self.ap, self.t, self.out = daemon, ap, 0.0, []

    def run(self, seconds, relay=()):
        """Fixes at the start, heartbeats, the daemon's mission messages answered by the autopilot;
        ``relay``: autopilot messages a router forwards to the daemon too (a MISSION_ACK)."""
        for m in relay:
            self.d.on_message(wire(m, AP), 0, self.t)
        for _ in range(int(round(seconds / 0.2))):
            self.t += 0.2
            if abs(self.t - round(self.t)) < 1e-6:
                self.d.on_message(heartbeat(armed=False, mode=MODE_HOLD), 0, self.t)
                self.d.on_message(wire(self.ap._mission_current(), AP), 0, self.t)
            self.d.on_message(position(self.t, 0, 0, 0, 0), 0, self.t)
            for _, m in self.d.tick(self.t):
                self.out.append((0, m))
                if m.get_type().startswith("MISSION_"):
                    for _, reply in self.ap.handle(wire(m, self.d.mav), 0, self.t):
                        self.d.on_message(wire(reply), 0, self.t)
        return self


def autopilot_with_fence():
    ap = Autopilot(FRAME, (0.0, 0.0), 0.0, 2.0, VesselLimits(), AP, route_m=ROUTE)
    fence = [item(0, A.MAV_MISSION_TYPE_FENCE, A.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, ISLET[0], ISLET[1], ISLET[2])]
    rally = [item(0, A.MAV_MISSION_TYPE_RALLY, A.MAV_CMD_NAV_RALLY_POINT, -50.0, 0.0,
                  frame=A.MAV_FRAME_GLOBAL_RELATIVE_ALT)]
    assert upload(ap, A.MAV_MISSION_TYPE_FENCE, fence)[-1].type == A.MAV_MISSION_ACCEPTED
    assert upload(ap, A.MAV_MISSION_TYPE_RALLY, rally)[-1].type == A.MAV_MISSION_ACCEPTED
    return ap


def test_the_fence_and_rally_points_come_with_the_mission_and_the_fence_is_rock():
    w = World(GuidanceDaemon(DaemonConfig.of(arm=True, safe_distance_m=20.0)), autopilot_with_fence()).run(10.0)
    d = w.d
    assert d.mission is not None and d.mission.fenced and len(d.mission.rally_deg) == 1
    said = texts(w.out)
    assert "mission: 3 waypoints from the autopilot, fence: 0 inclusion and 1 exclusion zone, 1 rally point" in said
    grid = d.guidance.planner.grid
    e, n, r = ISLET
    assert grid.is_occupied(e, n) and grid.is_occupied(e + r + 10.0, n)      # the circle and its 20 m margin
    assert not grid.is_occupied(e + r + 40.0, n)
    # the fence is the static world: --arm engages, nothing says "no chart and no fence"
    assert not any(s.startswith("no chart and no fence") for s in said)
    assert [m for _, m in w.out if m.get_type() == "COMMAND_LONG" and m.command == A.MAV_CMD_COMPONENT_ARM_DISARM]


def test_an_autopilot_with_no_fence_store_still_gives_its_mission():
    ap = Autopilot(FRAME, (0.0, 0.0), 0.0, 2.0, VesselLimits(), AP, route_m=ROUTE)
    ap.MISSION_TYPES = {A.MAV_MISSION_TYPE_MISSION: "Mission"}     # refuses types 1 and 2 (MISSION_ACK UNSUPPORTED)
    w = World(GuidanceDaemon(DaemonConfig(open_water=True, arm=True)), ap).run(10.0)
    assert w.d.mission is not None and not w.d.mission.fenced and w.d.guidance is not None
    assert "mission: 3 waypoints from the autopilot" in texts(w.out)


def test_a_new_mission_or_fence_on_the_autopilot_is_downloaded_again():
    w = World(GuidanceDaemon(DaemonConfig.of(safe_distance_m=20.0)), autopilot_with_fence()).run(10.0)
    first = w.d.guidance
    # a ground station uploads a five-waypoint mission: MISSION_CURRENT's total changes (4 items -> 5)
    home = item(0, A.MAV_MISSION_TYPE_MISSION, A.MAV_CMD_NAV_WAYPOINT, 0.0, 0.0)
    wps = [item(k, A.MAV_MISSION_TYPE_MISSION, A.MAV_CMD_NAV_WAYPOINT, 0.0, 400.0 * k, frame=A.MAV_FRAME_GLOBAL_RELATIVE_ALT)
           for k in range(1, 6)]
    assert upload(w.ap, A.MAV_MISSION_TYPE_MISSION, [home] + wps)[-1].type == A.MAV_MISSION_ACCEPTED
    w.run(10.0)
    assert len(w.d.mission.waypoints_deg) == 5 and w.d.guidance is not first
    assert any(s.startswith("the autopilot's mission changed across a new mission on the autopilot: 5 waypoints, "
                            "fence: 0 inclusion and 1 exclusion zone") for s in texts(w.out))
    # then only the fence: a bigger islet; the autopilot's MISSION_ACK to the ground station, as a router
    # forwards it, makes the daemon look again
    bigger = [item(0, A.MAV_MISSION_TYPE_FENCE, A.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, 0.0, 1000.0, 60.0)]
    ack = upload(w.ap, A.MAV_MISSION_TYPE_FENCE, bigger)[-1]
    assert ack.type == A.MAV_MISSION_ACCEPTED and ack.target_system == 255
    w.run(10.0, relay=[ack])
    grid = w.d.guidance.planner.grid
    assert grid.is_occupied(0.0, 1000.0) and not grid.is_occupied(*ISLET[:2])
    assert any("changed across an upload from a ground station" in s for s in texts(w.out))
    assert math.isfinite(w.t)
