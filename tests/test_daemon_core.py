"""The daemon's logic fed with pymavlink-encoded messages: no sockets, a hand-driven clock."""

import math
import re

import pytest
from mavhelpers import AP, FRAME, GCS, ORIGIN, ais, heartbeat, position, texts, wire

from usv_guidance.daemon.core import DaemonConfig, GuidanceDaemon, MissionSpec
from usv_guidance.link.mav import MODE_GUIDED, MODE_HOLD, mavlink
from usv_guidance.geometry import wrap_deg_180


def mission(*route_m, speed=3.0):
    return MissionSpec(ORIGIN, tuple(FRAME.enu2geodetic(e, n) for e, n in route_m), speed)


def setpoints(out):
    return [(link, m) for link, m in out if m.get_type() == "SET_POSITION_TARGET_GLOBAL_INT"]


def heading_speed(msg):
    return math.degrees(math.atan2(msg.vy, msg.vx)) % 360.0, math.hypot(msg.vx, msg.vy)


class Driver:
    """Feeds a daemon at 1 s of autopilot time per wall second; positions at 5 Hz."""

    def __init__(self, daemon, pos=(0.0, 0.0), heading=0.0, speed=3.0):
        self.d = daemon
        self.t = 0.0
        self.pos, self.heading, self.speed = list(pos), heading, speed
        self.out = []

    def run(self, seconds, *, positions=True, beats=True, targets=(), link=0):
        steps = int(round(seconds / 0.2))
        for _ in range(steps):
            self.t += 0.2
            if beats and abs(self.t - round(self.t)) < 1e-6:
                self.d.on_message(heartbeat(), link, self.t)
            if positions:
                self.d.on_message(position(self.t, *self.pos, self.heading, self.speed), link, self.t)
            for tgt in targets:
                self.d.on_message(tgt(self.t), link, self.t)
            self.out.extend(self.d.tick(self.t))
        return self.out


def test_finds_the_autopilot_and_addresses_setpoints_to_it():
    d = GuidanceDaemon(DaemonConfig(rate_hz=2.0), mission=mission((0, 500)))
    out = Driver(d).run(4.0)
    sps = setpoints(out)
    assert d.autopilot.system == 1 and d.autopilot.component == 1
    assert len(sps) >= 5
    for _, m in sps:
        assert (m.target_system, m.target_component) == (1, 1)
        assert m.type_mask == 0x09E7
        sent = wire(m, d.mav)  # as it goes on the wire: from the vehicle's system, onboard-computer component
        assert sent.get_srcSystem() == 1 and sent.get_srcComponent() == mavlink.MAV_COMP_ID_ONBOARD_COMPUTER
    heading, speed = heading_speed(sps[-1][1])
    assert abs(wrap_deg_180(heading - 0.0)) < 2.0 and speed == pytest.approx(3.0, abs=0.1)
    assert sps[-1][1].yaw == pytest.approx(0.0, abs=0.05)
    hb = [m for _, m in out if m.get_type() == "HEARTBEAT"]
    assert hb and hb[0].type == mavlink.MAV_TYPE_ONBOARD_CONTROLLER


def test_waits_for_guided_unless_asked_to_arm():
    d = GuidanceDaemon(DaemonConfig(), mission=mission((0, 500)))
    drv = Driver(d)
    for _ in range(10):
        drv.t += 0.2
        d.on_message(heartbeat(armed=False, mode=MODE_HOLD), 0, drv.t)
        d.on_message(position(drv.t, 0, 0, 0, 0), 0, drv.t)
        drv.out.extend(d.tick(drv.t))
    assert not setpoints(drv.out)
    assert not [m for _, m in drv.out if m.get_type() == "COMMAND_LONG"]
    d2 = GuidanceDaemon(DaemonConfig(arm=True, open_water=True), mission=mission((0, 500)))
    out = []
    for k in range(10):
        t = 0.2 * (k + 1)
        d2.on_message(heartbeat(armed=False, mode=MODE_HOLD), 0, t)
        d2.on_message(position(t, 0, 0, 0, 0), 0, t)
        out.extend(d2.tick(t))
    cmds = [m for _, m in out if m.get_type() == "COMMAND_LONG"]
    assert {c.command for c in cmds} == {mavlink.MAV_CMD_COMPONENT_ARM_DISARM, mavlink.MAV_CMD_DO_SET_MODE}
    assert any(c.param2 == MODE_GUIDED for c in cmds if c.command == mavlink.MAV_CMD_DO_SET_MODE)


def test_head_on_ship_from_ais_makes_it_alter_to_starboard_and_say_so():
    d = GuidanceDaemon(DaemonConfig.of(safe_distance_m=50.0, lookahead_s=60.0), mission=mission((0, 2000)))
    drv = Driver(d)
    ship = {"n": 700.0}

    def ferry(t):  # reciprocal course, 4 m/s, reporting every 2 s
        ship["n"] = 700.0 - 4.0 * t
        return ais(257000001, 5.0, ship["n"], 180.0, 4.0) if abs(t % 2.0) < 1e-6 else None

    out = []
    for _ in range(int(40 / 0.2)):
        drv.t += 0.2
        if abs(drv.t - round(drv.t)) < 1e-6:
            d.on_message(heartbeat(), 0, drv.t)
        d.on_message(position(drv.t, *drv.pos, drv.heading, 3.0), 0, drv.t)
        msg = ferry(round(drv.t, 6))
        if msg is not None:
            d.on_message(msg, 0, drv.t)
        new = d.tick(drv.t)
        out.extend(new)
        for _, m in setpoints(new):  # the boat follows its setpoints (a perfect autopilot)
            drv.heading, _ = heading_speed(m)
        drv.pos[0] += 3.0 * 0.2 * math.sin(math.radians(drv.heading))
        drv.pos[1] += 3.0 * 0.2 * math.cos(math.radians(drv.heading))
    said = texts(out)
    # the meeting, the rule's action and the decision: "...; starboard 30 deg, CPA 91 m"
    start = next(t for t in said if t.startswith("head-on with 257000001: alter to starboard; "))
    found = re.search(r"; starboard (\d+) deg.*, CPA (\d+) m$", start)
    assert found and int(found.group(1)) >= 30 and int(found.group(2)) >= 50, start
    headings = [heading_speed(m)[0] for _, m in setpoints(out)]
    assert max(wrap_deg_180(h) for h in headings) >= 30.0    # a clear alteration to starboard
    assert min(wrap_deg_180(h) for h in headings) > -5.0     # never to port
    assert d.counters["AIS_VESSEL:updated"] > 5


def test_failsafe_stops_within_3_s_and_resumes():
    d = GuidanceDaemon(DaemonConfig(rate_hz=2.0, failsafe_s=3.0), mission=mission((0, 2000)))
    drv = Driver(d)
    drv.run(3.0)
    n_before = len(drv.out)
    drv.run(4.0, positions=False)  # heartbeats go on, positions stop
    silent = drv.out[n_before:]
    stop_t = None
    for k, (_, m) in enumerate(silent):
        if m.get_type() == "SET_POSITION_TARGET_GLOBAL_INT" and heading_speed(m)[1] == 0.0:
            stop_t = m.time_boot_ms / 1000.0
            break
    assert stop_t is not None and stop_t - 3.0 <= 3.0 + 0.5 + 1e-6
    assert any(t.startswith("failsafe: no position") for t in texts(silent))
    n_mid = len(drv.out)
    drv.run(2.0)
    back = drv.out[n_mid:]
    assert "position back: resuming" in texts(back)
    assert heading_speed(setpoints(back)[-1][1])[1] > 1.0


@pytest.mark.parametrize("bad", ["nan-speed", "lat-95", "no-fix", "ais-lat-91", "ais-bad-mmsi", "ais-nan-velocity"])
def test_bad_values_are_counted_never_crash(bad):
    d = GuidanceDaemon(DaemonConfig(), mission=mission((0, 2000)))
    drv = Driver(d)
    drv.run(2.0)
    if bad == "nan-speed":
        m = position(2.2, 0, 0, 0, 3.0)
        m.vx = float("nan")
    elif bad == "lat-95":
        m = position(2.2, 0, 0, 0, 3.0)
        m.lat = 950000000
    elif bad == "no-fix":
        m = position(2.2, 0, 0, 0, 3.0)
        m.lat = m.lon = 0
    elif bad == "ais-lat-91":
        m = ais(257000009, 0, 100, 0, 1, lat7=910000000)
    elif bad == "ais-bad-mmsi":
        m = ais(0, 0, 100, 0, 1)
    else:
        m = ais(257000009, 0, 100, 0, 1)
        m.velocity = float("nan")
    before = sum(d.counters.values())
    d.on_message(m, 0, 2.2)
    assert sum(d.counters.values()) == before + 1
    drv.run(2.0)  # and it keeps steering
    assert heading_speed(setpoints(drv.out)[-1][1])[1] > 1.0


def test_ignores_messages_from_other_systems():
    d = GuidanceDaemon(DaemonConfig(), mission=mission((0, 2000)))
    drv = Driver(d)
    drv.run(2.0)                         # the autopilot's second heartbeat pins it
    before = d.counters["not-from-autopilot"]
    d.on_message(position(1.1, 900, 900, 90, 9.0, mav=GCS), 0, 1.1)  # a position from a ground station
    assert d.counters["not-from-autopilot"] == before + 1
    assert d.fix.lat_deg == pytest.approx(FRAME.enu2geodetic(0, 0)[0], abs=1e-6)


def test_failover_to_backup_and_back_never_both():
    d = GuidanceDaemon(DaemonConfig(rate_hz=2.0, failover_s=2.0), n_links=2, mission=mission((0, 2000)))
    t = 0.0
    log = []
    for k in range(int(12 / 0.2)):
        t += 0.2
        primary_alive = not (4.0 <= t < 8.0)
        whole = abs(t - round(t)) < 1e-6
        for link in ([0, 1] if primary_alive else [1]):
            if whole:
                d.on_message(heartbeat(), link, t)
            d.on_message(position(t, 0, 0, 0, 3.0), link, t)
        for link, m in d.tick(t):
            if m.get_type() == "SET_POSITION_TARGET_GLOBAL_INT":
                log.append((round(t, 1), link, m.time_boot_ms))
    by_time = {}
    for tt, link, stamp in log:
        by_time.setdefault(stamp, set()).add(link)
    assert all(len(links) == 1 for links in by_time.values())  # never the same setpoint on both
    assert {link for tt, link, _ in log if tt < 4.0} == {0}
    switched = min(tt for tt, link, _ in log if link == 1)
    assert 4.0 < switched <= 4.0 + 2.0 + 1.0    # within 3 s of the primary going silent
    assert all(link == 1 for tt, link, _ in log if switched <= tt < 8.0)
    assert all(link == 0 for tt, link, _ in log if tt >= 9.0)   # back on the primary


def test_mission_downloaded_from_the_autopilot():
    from sitl_bridge.autopilot import Autopilot
    from usv_guidance.kinematics import VesselLimits

    ap = Autopilot(FRAME, (0.0, 0.0), 0.0, 2.5, VesselLimits(), AP, route_m=[(0, 200), (200, 200), (200, 400)])
    d = GuidanceDaemon(DaemonConfig())
    t = 0.0
    for _ in range(40):
        t += 0.2
        d.on_message(heartbeat(), 0, t)
        d.on_message(position(t, 0, 0, 0, 0), 0, t)
        for _, m in d.tick(t):
            if m.get_type().startswith("MISSION_"):
                for _, reply in ap.handle(wire(m, d.mav), 0, t):
                    d.on_message(wire(reply), 0, t)
    assert d.mission is not None and len(d.mission.waypoints_deg) == 3
    assert d.mission.speed_mps == pytest.approx(2.5)
    e, n = FRAME.geodetic2enu(*d.mission.waypoints_deg[-1])
    assert (e, n) == pytest.approx((200.0, 400.0), abs=0.05)


@pytest.mark.parametrize("changed", [False, True])
def test_after_an_autopilot_restart_its_mission_is_downloaded_again_and_a_new_one_taken(changed):
    """Issue 12: re-check the mission after an autopilot reboot. The daemon sails on with the
    mission it has while it downloads the autopilot's again; a changed one is taken (from the
    nearest leg), an unchanged one kept, and the autopilot is told the item sailed for."""
    from sitl_bridge.autopilot import Autopilot
    from usv_guidance.kinematics import VesselLimits

    route = [(0, 200), (200, 200), (200, 400)]
    d = GuidanceDaemon(DaemonConfig())
    out = []

    def sail(ap, t, seconds, boot):
        for _ in range(int(round(seconds / 0.2))):
            t += 0.2
            d.on_message(heartbeat(), 0, t)
            d.on_message(position(t - boot, 0, 50, 0, 2.0), 0, t)
            for _, m in d.tick(t):
                out.append((0, m))
                if m.get_type().startswith("MISSION_"):
                    for _, reply in ap.handle(wire(m, d.mav), 0, t - boot):
                        d.on_message(wire(reply), 0, t)
        return t

    t = sail(Autopilot(FRAME, (0.0, 0.0), 0.0, 2.5, VesselLimits(), AP, route_m=route), 0.0, 10.0, 0.0)
    assert d.guidance is not None and len(d.mission.waypoints_deg) == 3
    before = d.guidance
    new_route = [(0, 300), (-200, 300)] if changed else route
    rebooted = Autopilot(FRAME, (0.0, 0.0), 0.0, 2.5, VesselLimits(), AP, route_m=new_route)
    out.clear()
    sail(rebooted, t, 10.0, t)                      # its clock starts again at 0
    said = texts(out)
    assert d.counters["autopilot-reboot"] == 1
    if changed:
        assert "the autopilot's mission changed across its restart: 2 waypoints, picked up at the nearest leg" in said
        assert d.guidance is not before and len(d.guidance.waypoints_m) == 2
        assert d.guidance.waypoints_m[-1] == pytest.approx((-200.0, 300.0), abs=0.1)
    else:
        assert "mission unchanged across its restart" in said
        assert d.guidance is before
    told = [m for _, m in out if m.get_type() == "MISSION_SET_CURRENT"]
    assert told and told[-1].seq == d.mission.seqs[d.guidance.index]


def test_nmea_and_ais_vessel_reports_of_one_mmsi_make_one_track_sized_by_its_static_report():
    from pyais import encode_dict

    d = GuidanceDaemon(DaemonConfig(), mission=mission((0, 2000)))
    drv = Driver(d)
    drv.run(2.0)
    d.on_message(ais(257000001, 100.0, 800.0, 180.0, 4.0), 0, drv.t)
    lat, lon = FRAME.enu2geodetic(100.0, 795.0)
    line = encode_dict({"type": 1, "mmsi": 257000001, "lat": lat, "lon": lon, "speed": 4.0 / 0.514444,
                        "course": 180.0, "heading": 180}, talker_id="AI", sentence_type="VDM")[0]
    for part in encode_dict({"type": 5, "mmsi": 257000001, "shipname": "FERRY", "to_bow": 60, "to_stern": 20,
                             "to_port": 8, "to_starboard": 8}, talker_id="AI", sentence_type="VDM", seq_id=1):
        d.on_ais_line(part, drv.t + 0.5)
    d.on_ais_line(line, drv.t + 1.0)
    targets = d.tracker.targets(drv.t + 1.0)
    assert [t.target_id for t in targets] == ["257000001"]
    assert d.counters["NMEA:updated"] == 1 and d.counters["AIS_VESSEL:created"] == 1
    # half of the 80 m length widens the safe distance, and two sigma of where she may be
    track = d.tracker.tracks["257000001"]
    unknown = d.tracker.unknown_m(track, drv.t + 1.0 - track.t_s)
    assert 0.0 < unknown < 20.0 and targets[0].radius_m == pytest.approx(40.0 + unknown)
    d.on_ais_line("!AIVDO,1,1,,,B>qc:003wk?8mP=18D3Q3wgTiT;T,0*13", drv.t + 1.2)
    assert d.ais.dropped["own-ship"] == 1 and len(d.tracker.tracks) == 1


def test_an_ais_hull_longer_than_ais_can_say_is_counted_and_not_used():
    """Issue 31: an AIS_VESSEL with 16-bit distances made a 131 km hull, neither refused nor
    counted. AIS says at most 511 + 511 m by 63 + 63 m: more is counted and the size not taken
    (her track keeps the room a target of unknown size gets); a real 400 m ship is taken."""
    from usv_guidance.link.mav import mavlink

    def vessel(mmsi, bow, stern, port, stbd):
        lat, lon = FRAME.enu2geodetic(100.0, 800.0)
        return wire(AP.ais_vessel_encode(mmsi, int(round(lat * 1e7)), int(round(lon * 1e7)), 18000, 18000, 400, 0, 0,
                                         70, bow, stern, port, stbd, b"", b"SHIP", 0,
                                         mavlink.AIS_FLAGS_VALID_COG | mavlink.AIS_FLAGS_VALID_VELOCITY
                                         | mavlink.AIS_FLAGS_VALID_DIMENSIONS), AP)

    d = GuidanceDaemon(DaemonConfig(), mission=mission((0, 2000)))
    drv = Driver(d)
    drv.run(2.0)
    d.on_message(vessel(257000001, 65535, 65535, 255, 255), 0, drv.t)
    d.on_message(vessel(257000002, 350, 50, 30, 30), 0, drv.t)
    assert d.counters["AIS_VESSEL:implausible-dimensions"] == 1
    tracks = d.tracker.tracks
    assert tracks["257000001"].length_m is None and tracks["257000002"].length_m == pytest.approx(400.0)


def test_a_large_ship_is_given_more_room():
    from usv_guidance.encounters import EncounterBook, EncounterParams
    from usv_guidance.messages import OwnShip, Target

    own = OwnShip(0, 0, 0, 3.0)
    small = Target("S", 70.0, 400.0, 180.0, 4.0)             # passes 70 m abeam: clear of m = 50
    big = Target("B", 70.0, 400.0, 180.0, 4.0, radius_m=45.0)  # a 90 m ship on the same track: not clear
    from usv_guidance.timing import derive_timing

    book = EncounterBook(EncounterParams(50.0))
    timing = derive_timing(50.0, 3.0, 20.0, ring_m=7.5, horizon_s=60.0)
    assert book.update(own, [small], timing) == ([], [])
    active, events = book.update(own, [big], timing)
    assert active and events[0].type == "head-on"


def test_speaks_as_its_system_from_the_first_packet_and_serves_only_that_autopilot():
    d = GuidanceDaemon(DaemonConfig(system_id=7), mission=mission((0, 500)))
    out = d.tick(0.0)                                    # before any autopilot is heard
    hb = [m for _, m in out if m.get_type() == "HEARTBEAT"]
    assert hb and wire(hb[0], d.mav).get_srcSystem() == 7
    other = Driver(d).run(3.0)                           # system 1's autopilot: not ours
    assert d.autopilot is None and not setpoints(other) and d.counters["heartbeat-other-system"] >= 3
    with pytest.raises(ValueError, match="system_id"):
        DaemonConfig(system_id=0)


def test_without_a_system_id_the_first_surface_boat_is_pinned_and_the_daemon_speaks_as_its_system():
    """Issue 12: by default the autopilot pinned is the first heartbeat of a surface boat;
    the daemon then speaks as that system. Another autopilot, or one that is not a boat (a
    rover on the bench), is never followed and said once, with the flag that would serve it."""
    from usv_guidance.link.mav import encoder

    d = GuidanceDaemon(DaemonConfig(), mission=mission((0, 500)))
    rover, boat5, boat1 = encoder(3, 1), encoder(5, 1), encoder(1, 1)
    rover_beat = wire(rover.heartbeat_encode(mavlink.MAV_TYPE_GROUND_ROVER, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 4,
                                             mavlink.MAV_STATE_ACTIVE), rover)
    out, speaking_as = [], []
    for k in range(30):
        t = 0.2 * (k + 1)
        d.on_message(rover_beat, 0, t)
        if k >= 10:
            d.on_message(heartbeat(mav=boat5), 0, t)
            d.on_message(position(t, 0.0, 0.0, 0.0, 0.0, mav=boat5), 0, t)
        if k >= 20:
            d.on_message(heartbeat(mav=boat1), 0, t)
        new = d.tick(t)
        out.extend(new)
        # packed as the runner packs them, when sent
        speaking_as += [(k, wire(m, d.mav).get_srcSystem()) for _, m in new if m.get_type() == "HEARTBEAT"]
    assert (d.autopilot.system, d.autopilot.component) == (5, 1)
    said = texts(out)
    assert ("autopilot heard: system 3 component 1 (MAV_TYPE 10) on link 0: not a surface boat: ignored; give "
            "--system-id 3 to serve it") in said
    assert any(t.startswith("second autopilot heard: system 1 component 1") for t in said), said
    assert len([t for t in said if "autopilot heard" in t]) == 2          # each said once
    assert {sysid for k, sysid in speaking_as if k < 10} == {1}      # before any boat: system 1
    assert {sysid for k, sysid in speaking_as if k > 10} == {5}      # then as the boat's system


def test_answers_a_ping_to_its_sender():
    d = GuidanceDaemon(DaemonConfig(), mission=mission((0, 500)))
    Driver(d).run(1.0)
    ping = wire(GCS.ping_encode(123456789, 42, 0, 0), GCS)       # a request: target 0/0
    d.on_message(ping, 0, 1.1)
    pongs = [m for _, m in d.tick(1.1) if m.get_type() == "PING"]
    assert len(pongs) == 1
    p = wire(pongs[0], d.mav)
    assert (p.time_usec, p.seq, p.target_system, p.target_component) == (123456789, 42, 255, 190)
    assert (p.get_srcSystem(), p.get_srcComponent()) == (1, mavlink.MAV_COMP_ID_ONBOARD_COMPUTER)
    d.on_message(wire(GCS.ping_encode(1, 1, 9, 9), GCS), 0, 1.2)  # an answer meant for someone else
    assert not [m for _, m in d.tick(1.2) if m.get_type() == "PING"]


def test_reads_wp_radius_from_the_autopilot_and_counts_waypoints_reached_within_it():
    """As Rover's AUTO: a waypoint without its own radius is reached within WP_RADIUS. The
    daemon asks for it (again, while unanswered) and takes it when it comes."""
    d = GuidanceDaemon(DaemonConfig(rate_hz=2.0), mission=mission((0, 8), (100, 8)))
    drv = Driver(d, speed=0.0)
    out = drv.run(6.0)
    asks = [m for _, m in out if m.get_type() == "PARAM_REQUEST_READ"]
    assert len(asks) >= 2 and all(m.param_id == "WP_RADIUS" and (m.target_system, m.target_component) == (1, 1)
                                  for m in asks)
    assert d.guidance.index == 0                      # 8 m short of the first waypoint
    d.on_message(wire(AP.param_value_encode(b"WP_RADIUS", 10.0, mavlink.MAV_PARAM_TYPE_REAL32, 11, 9)), 0, drv.t)
    before = len(drv.out)
    new = drv.run(4.0)[before:]
    assert d.guidance.default_acceptance_m == 10.0 and d.guidance.index == 1   # within 10 m: on to the next
    assert not [m for _, m in new if m.get_type() == "PARAM_REQUEST_READ"]     # answered: not asked again


def test_the_autopilot_clocks_rate_is_known_from_its_first_half_second():
    """A SITL at x20: the clock used to start from a guess of x1 and halve its error every half
    second, so a link cut in the first second lasted a minute of simulated time before the
    failsafe's 3 s had passed (found by the cut-link fault test)."""
    from usv_guidance.daemon.links import AutopilotClock

    clock = AutopilotClock()
    wall = 100.0
    for k in range(40):                 # 0.6 s of wall time, 12 s of the autopilot's
        clock.observe(int(k * 300), wall)
        wall += 0.015
    assert clock.rate == pytest.approx(20.0, rel=0.05)
    assert clock.now_s(wall + 0.15) == pytest.approx(11.7 + 0.165 * 20.0, abs=0.5)   # 3 s of silence is 0.15 s


def test_autopilot_clock_follows_a_reboot_without_a_step_and_refuses_a_wild_jump():
    from usv_guidance.daemon.links import AutopilotClock

    c = AutopilotClock()
    for k in range(1, 101):                       # 20 s at 5 Hz
        assert c.observe(k * 200, k * 0.2) == "ok"
    assert c.now_s(20.0) == pytest.approx(20.0)
    assert c.observe(18_500, 20.1) == "old"       # one late frame, 1.5 s back: not a reboot
    assert c.observe(1_000, 20.2) == "old"        # the first frame of a new boot: not yet believed
    assert c.observe(1_200, 20.4) == "reboot"     # the second: the autopilot restarted
    assert c.now_s(20.4) == pytest.approx(20.4, abs=0.05)   # the daemon's time runs on, no step
    assert c.local_s(1_200) == pytest.approx(20.4, abs=0.05)
    assert c.autopilot_ms(c.now_s(20.4)) == pytest.approx(1_200, abs=50)
    assert c.observe(2**32 - 1, 20.6) == "jump"   # 49 days ahead in 0.2 s: refused
    assert c.now_s(20.6) == pytest.approx(20.6, abs=0.05)
    assert c.observe(1_600, 20.8) == "ok"
    # a move the autopilot's time really made is believed after JUMP_CONFIRM frames that agree
    got = [c.observe(500_000 + 200 * k, 21.0 + 0.2 * k) for k in range(AutopilotClock.JUMP_CONFIRM)]
    assert got == ["jump"] * (AutopilotClock.JUMP_CONFIRM - 1) + ["ok"]


def test_autopilot_clock_refuses_a_frame_stamped_ahead_and_is_not_fooled_into_a_reboot():
    """Issue 31: one frame 5 s ahead is refused; a run of them that agree is believed, and the
    genuine frames after it take the clock back ("back") -- an autopilot heard 0.2 s ago cannot
    have rebooted into an uptime of 20 s. A real reboot after a silence is still one."""
    from usv_guidance.daemon.links import AutopilotClock

    c = AutopilotClock()
    for k in range(1, 101):                       # 20 s at 5 Hz
        assert c.observe(k * 200, k * 0.2) == "ok"
    assert c.observe(25_100, 20.1) == "jump"      # one frame 5 s ahead: refused
    assert c.observe(20_200, 20.2) == "ok"        # and the next genuine one is no "going back"
    ahead = [c.observe(25_300 + 100 * k, 20.3 + 0.1 * k) for k in range(AutopilotClock.JUMP_CONFIRM)]
    assert ahead == ["jump"] * (AutopilotClock.JUMP_CONFIRM - 1) + ["ok"]     # believed
    before = c.now_s(20.5)
    assert c.observe(20_600, 20.6) == "old"
    assert c.observe(20_800, 20.8) == "back"      # not a reboot: the clock is the autopilot's again
    assert c.now_s(20.8) == pytest.approx(20.8, abs=0.05) and before > 25.0
    assert c.local_s(20_800) == pytest.approx(20.8, abs=0.05)      # no offset taken on
    # silent 5 s, then up 3 s into a new boot: a reboot
    assert c.observe(3_000, 25.8) == "old" and c.observe(3_200, 26.0) == "reboot"


def test_daemon_steers_on_through_an_autopilot_reboot_and_a_frame_from_the_far_future():
    """Issue 12: after the SITL was restarted (time_boot_ms back to 0) the daemon kept the old
    time and dropped 188 positions as duplicates; a single time_boot_ms of 2^32-1 threw its
    clock ahead so that the boat never arrived. Now neither stops the setpoints."""
    d = GuidanceDaemon(DaemonConfig(rate_hz=2.0), mission=mission((0, 2000)))
    drv = Driver(d)
    drv.run(20.0)
    assert setpoints(drv.out)
    boot = drv.t - 1.0          # the autopilot comes back up 1 s into its new life
    wall = drv.t
    out = []
    for k in range(1, 101):     # 20 s more, time_boot_ms from 1 s
        wall += 0.2
        ap = wall - boot
        if k % 5 == 0:
            d.on_message(heartbeat(), 0, wall)
        d.on_message(position(ap, 0.0, 60.0 + 3.0 * (wall - 20.0), 0.0, 3.0), 0, wall)
        if k == 50:
            d.on_message(position((2**32 - 1) / 1000.0, 0.0, 9000.0, 90.0, 3.0), 0, wall)
        out.extend(d.tick(wall))
    assert d.counters["autopilot-reboot"] == 1
    assert d.counters["time_boot_ms:implausible-jump"] == 1
    assert d.counters["GLOBAL_POSITION_INT:duplicate"] <= 1      # the first frame of the new boot
    sps = setpoints(out)
    assert len(sps) >= 38          # 2 Hz for 20 s: no pause while the clock was sorted out
    assert not [t for t in texts(out) if "failsafe" in t]
    speeds = [heading_speed(m)[1] for _, m in sps[5:]]
    assert min(speeds) == pytest.approx(3.0, abs=0.2)            # sailing on, not stopping
    assert all(m.time_boot_ms < 30_000 for _, m in sps)           # in the autopilot's new time


def test_lost_heartbeats_alone_do_not_stop_the_boat_but_a_silent_autopilot_does():
    """Issue 12: at 30 % loss the 1 Hz heartbeat alone fell silent for 3 s often enough to
    cause 27 false stops. Liveness counts every message of the autopilot; silence of all of
    them still stops the boat within ``failsafe_s``."""
    import random

    rng = random.Random(3)
    d = GuidanceDaemon(DaemonConfig(rate_hz=2.0), mission=mission((0, 5000)))
    drv = Driver(d)
    drv.run(3.0)
    out = []
    for _ in range(int(60 / 0.2)):      # a minute: 60 % of heartbeats and 30 % of positions lost
        drv.t += 0.2
        if abs(drv.t - round(drv.t)) < 1e-6 and rng.random() > 0.6:
            d.on_message(heartbeat(), 0, drv.t)
        if rng.random() > 0.3:
            d.on_message(position(drv.t, 0.0, 3.0 * drv.t, 0.0, 3.0), 0, drv.t)
        out.extend(d.tick(drv.t))
    assert not [t for t in texts(out) if "failsafe" in t]
    assert min(heading_speed(m)[1] for _, m in setpoints(out)) == pytest.approx(3.0, abs=0.2)
    silent = []
    t0 = drv.t
    while drv.t < t0 + 5.0:             # then nothing at all
        drv.t += 0.2
        silent.extend((drv.t, m) for m in d.tick(drv.t))
    stop = [t for t, (_, m) in silent if m.get_type() == "SET_POSITION_TARGET_GLOBAL_INT"
            and heading_speed(m)[1] < 0.01]
    assert stop and stop[0] - t0 <= 3.0 + 0.5 + 1e-6


def test_a_planner_that_keeps_the_boat_stopped_says_so_once_and_again_when_under_way():
    """Issue 12: "local minimum with no free candidate" at 0 m/s lasted 1,200 s without a word.
    A planner stopped (no hold asked) for ``stopped_warn_s`` raises one STATUSTEXT and a
    counter; getting under way again is said too."""
    from usv_guidance.guidance import Setpoint

    d = GuidanceDaemon(DaemonConfig(rate_hz=2.0, stopped_warn_s=20.0), mission=mission((0, 5000)))
    drv = Driver(d)
    drv.run(3.0)
    real_step = d.guidance.step
    d.guidance.step = lambda snap: Setpoint(snap.own.heading_deg, 0.0, "stuck", "local minimum: no free candidate",
                                            snap.own.east_m, snap.own.north_m, 0)
    drv.out.clear()
    drv.run(19.0)
    assert not [t for t in texts(drv.out) if t.startswith("planner")]
    drv.run(30.0)
    said = [t for t in texts(drv.out) if t.startswith("planner")]
    assert said == ["planner: stopped for 20 s (stuck: local minimum: no free candidate)"]
    assert d.counters["planner-stopped"] == 1
    d.guidance.step = real_step
    drv.out.clear()
    drv.run(2.0)
    assert [t for t in texts(drv.out) if t.startswith("planner")] == ["planner: under way again after 49 s stopped"]


def test_an_ais_flood_of_10000_mmsis_keeps_the_near_ship_and_the_setpoints():
    """Issue 12: 10,000 distinct MMSIs in a few seconds brought the boat within 0.12 m of the
    ferry. The tracker keeps at most 2,000 tracks, gives up the farthest first, and the
    head-on ferry is still avoided to starboard, with a setpoint every control period."""
    import random
    import time

    rng = random.Random(7)
    d = GuidanceDaemon(DaemonConfig.of(safe_distance_m=50.0, lookahead_s=60.0), mission=mission((0, 2000)))
    drv = Driver(d)
    flood = []
    for k in range(10_000):     # 5 to 40 km away, all bearings
        a, r = rng.uniform(0, 2 * math.pi), rng.uniform(5_000, 40_000)
        flood.append(ais(300_000_000 + k, r * math.sin(a), r * math.cos(a), rng.uniform(0, 360), 5.0))
    out, ticks_ms = [], []
    for step in range(int(40 / 0.2)):
        drv.t += 0.2
        if abs(drv.t - round(drv.t)) < 1e-6:
            d.on_message(heartbeat(), 0, drv.t)
        d.on_message(position(drv.t, *drv.pos, drv.heading, 3.0), 0, drv.t)
        if abs(drv.t % 2.0) < 1e-6 or abs(drv.t % 2.0 - 2.0) < 1e-6:
            d.on_message(ais(257000001, 5.0, 700.0 - 4.0 * drv.t, 180.0, 4.0), 0, drv.t)
        for msg in flood[step * 400:(step + 1) * 400]:   # the flood: 2,000 a second for 5 s
            d.on_message(msg, 0, drv.t)
        t0 = time.perf_counter()
        new = d.tick(drv.t)
        ticks_ms.append((time.perf_counter() - t0) * 1000.0)
        out.extend(new)
        for _, m in setpoints(new):
            drv.heading, _ = heading_speed(m)
        drv.pos[0] += 3.0 * 0.2 * math.sin(math.radians(drv.heading))
        drv.pos[1] += 3.0 * 0.2 * math.cos(math.radians(drv.heading))
        assert len(d.traffic.tracker.tracks) <= 2000
    tracker = d.traffic.tracker
    assert tracker.stats.created > 6000 and "257000001" in tracker.tracks
    assert tracker.stats.evicted >= tracker.stats.created - 2000
    assert d.counters["AIS_VESSEL:dropped-far"] > 0
    headings = [heading_speed(m)[0] for _, m in setpoints(out)]
    assert len(headings) >= 40 * 2 - 2                        # 2 Hz all the way through
    assert max(wrap_deg_180(h) for h in headings) >= 30.0    # the ferry is still met to starboard
    assert min(wrap_deg_180(h) for h in headings) > -5.0
    print(f"tick median {sorted(ticks_ms)[len(ticks_ms) // 2]:.1f} ms, max {max(ticks_ms):.1f} ms")


def test_a_second_autopilot_is_never_followed_and_is_said_loudly_once():
    """Issue 12: a second autopilot (another system id, or a second component of ours) heard
    on the link. The daemon keeps steering the one it serves, and says once per stranger."""
    from usv_guidance.link.mav import encoder

    d = GuidanceDaemon(DaemonConfig(rate_hz=2.0), mission=mission((0, 2000)))
    drv = Driver(d)
    drv.run(3.0)
    strangers = [encoder(2, 1), encoder(1, 2)]     # another vehicle; a second "autopilot" of ours
    for k in range(50):
        drv.t += 0.2
        for mav in strangers:
            d.on_message(heartbeat(mode=MODE_HOLD, armed=False, mav=mav), 0, drv.t)
            d.on_message(position(drv.t, 900.0, 900.0, 90.0, 0.0, mav=mav), 0, drv.t)
        d.on_message(heartbeat(), 0, drv.t)
        d.on_message(position(drv.t, 0.0, 3.0 * drv.t, 0.0, 3.0), 0, drv.t)
        drv.out.extend(d.tick(drv.t))
    assert (d.autopilot.system, d.autopilot.component) == (1, 1)
    said = [t for t in texts(drv.out) if t.startswith("second autopilot")]
    assert said == ["second autopilot heard: system 2 component 1 (MAV_TYPE 11) on link 0: ignored, this daemon "
                    "serves system 1 component 1",
                    "second autopilot heard: system 1 component 2 (MAV_TYPE 11) on link 0: ignored, this daemon "
                    "serves system 1 component 1"]
    sps = setpoints(drv.out)
    assert all((m.target_system, m.target_component) == (1, 1) for _, m in sps)
    assert heading_speed(sps[-1][1])[1] == pytest.approx(3.0, abs=0.2)
    assert d.counters["not-from-autopilot"] >= 100          # the strangers' positions are not ours


@pytest.mark.parametrize("pinned", [None, 1])
def test_two_boats_heard_in_the_first_seconds_the_daemon_does_not_guess(pinned):
    """Issue 31: an impostor boat heard first was served. Two surface-boat autopilots heard
    before either is pinned: unpinned, the daemon serves neither, says so once and sends no
    setpoint; with --autopilot-sysid 1 it serves system 1 and says the other once."""
    from usv_guidance.link.mav import encoder

    d = GuidanceDaemon(DaemonConfig(rate_hz=2.0, system_id=pinned), mission=mission((0, 2000)))
    impostor, out, t = encoder(2, 1), [], 0.0
    for k in range(50):
        t += 0.2
        if k % 5 == 0:
            d.on_message(heartbeat(mav=impostor), 0, t)                 # heard first
            d.on_message(heartbeat(), 0, t + 0.01)
        d.on_message(position(t, 0.0, 0.0, 0.0, 3.0, mav=impostor), 0, t)
        d.on_message(position(t, 0.0, 0.0, 0.0, 3.0), 0, t)
        out.extend(d.tick(t))
    said = texts(out)
    if pinned is None:
        assert d.autopilot is None and not setpoints(out)
        assert [x for x in said if "not guessing" in x] == [
            "2 surface-boat autopilots heard (systems 1, 2): not guessing which to serve; give --autopilot-sysid"]
        assert d.counters["heartbeat-undecided"] >= 18
    else:
        assert (d.autopilot.system, d.autopilot.component) == (1, 1)
        assert setpoints(out) and all((m.target_system, m.target_component) == (1, 1) for _, m in setpoints(out))
        assert [x for x in said if x.startswith("second autopilot heard: system 2")] and not [x for x in said if "guess" in x]


def test_spoofed_positions_that_jump_are_refused_and_a_stream_of_nonsense_stops_the_boat():
    """Issue 12: spoofed GLOBAL_POSITION_INT on the autopilot's own address kept the mission
    from ever completing. A fix further than the boat can have sailed is refused and counted;
    when only such fixes come, the position goes stale and the failsafe stops the boat."""
    import random

    d = GuidanceDaemon(DaemonConfig(rate_hz=2.0), mission=mission((0, 5000)))
    drv = Driver(d)
    drv.run(3.0)
    rng = random.Random(11)
    for _ in range(100):      # 20 s: the real fixes and, between them, a spoofer's 1-3 km away
        drv.t += 0.2
        if abs(drv.t - round(drv.t)) < 1e-6:
            d.on_message(heartbeat(), 0, drv.t)
        d.on_message(position(drv.t, 0.0, 3.0 * drv.t, 0.0, 3.0), 0, drv.t)
        d.on_message(position(drv.t + 0.1, rng.uniform(1000, 3000), rng.uniform(1000, 3000), 90.0, 3.0), 0, drv.t)
        drv.out.extend(d.tick(drv.t))
    assert d.counters["GLOBAL_POSITION_INT:implausible-jump"] >= 90
    assert d.fix is not None and FRAME.geodetic2enu(d.fix.lat_deg, d.fix.lon_deg)[0] == pytest.approx(0.0, abs=1.0)
    assert not [t for t in texts(drv.out) if "failsafe" in t]
    assert [t for t in texts(drv.out) if t.startswith("position refused")][0].startswith("position refused: a jump of")
    assert heading_speed(setpoints(drv.out)[-1][1]) == pytest.approx((0.0, 3.0), abs=0.5)
    drv.out.clear()
    for _ in range(25):       # 5 s of nothing but fixes scattered over kilometres
        drv.t += 0.2
        if abs(drv.t - round(drv.t)) < 1e-6:
            d.on_message(heartbeat(), 0, drv.t)
        d.on_message(position(drv.t, rng.uniform(-3000, 3000), rng.uniform(-3000, 3000), 90.0, 3.0), 0, drv.t)
        drv.out.extend(d.tick(drv.t))
    stop = [t for t in texts(drv.out) if t.startswith("failsafe: no position")]
    assert stop, texts(drv.out)
    assert heading_speed(setpoints(drv.out)[-1][1])[1] < 0.01


def test_a_real_jump_is_believed_once_the_fixes_after_it_agree():
    from usv_guidance.daemon.plausibility import CONFIRM, PositionGate

    lat, lon = FRAME.enu2geodetic(0.0, 0.0)
    far = FRAME.enu2geodetic(0.0, 2000.0)
    g = PositionGate(cruise_speed_mps=3.0)
    assert g.check(0.0, lat, lon, 3.0) == "ok"
    assert g.check(1.0, *FRAME.enu2geodetic(0.0, 3.0), 3.0) == "ok"
    got = [g.check(2.0 + 0.2 * k, *FRAME.enu2geodetic(0.0, 2000.0 + 0.6 * k), 3.0) for k in range(CONFIRM)]
    assert got == ["jump"] * (CONFIRM - 1) + ["confirmed"]
    assert g.check(3.2, *FRAME.enu2geodetic(0.0, 2003.0), 3.0) == "ok"
    assert g.check(3.4, *far, 3.0) == "ok"


def test_resume_index_takes_the_autopilots_item_or_the_nearest_leg_never_a_passed_waypoint():
    from usv_guidance.daemon.guidance_setup import resume_index

    route = [(0.0, 500.0), (500.0, 500.0), (500.0, 0.0), (0.0, 0.0)]    # a loop from home (0, 0) back home
    assert resume_index(route, (0.0, -20.0), margin_m=50) == (0, "the nearest leg")   # at home: a fresh start
    assert resume_index(route, (30.0, 5.0), margin_m=50)[0] == 0           # nearer the last leg, but not clearly
    assert resume_index(route, (250.0, 480.0), margin_m=50)[0] == 1        # on the second leg
    assert resume_index(route, (510.0, 300.0), margin_m=50)[0] == 2
    assert resume_index(route, (250.0, 10.0), margin_m=50)[0] == 3         # on the way home
    assert resume_index(route, (0.0, 10.0), seqs=(1, 2, 3, 4), current_seq=2) == (1, "the autopilot's current item 2")
    assert resume_index(route, (0.0, 10.0), seqs=(1, 3, 5, 7), current_seq=4)[0] == 2    # first at or after it


def test_a_restarted_daemon_picks_the_mission_up_where_the_boat_is_and_reports_progress():
    """Issue 12: a daemon restarted mid-mission sailed the mission again from waypoint 1, and
    the boat turned back to a waypoint it had passed."""
    route = ((0, 300), (300, 300), (300, 0))
    d = GuidanceDaemon(DaemonConfig(rate_hz=2.0), mission=mission(*route))
    drv = Driver(d, pos=(300.0, 250.0), heading=180.0)        # on the last leg already
    drv.run(3.0)
    assert d.guidance.index == 2
    assert "picking the mission up at waypoint 3 of 3, not at the first" in texts(drv.out)
    heading, _ = heading_speed(setpoints(drv.out)[-1][1])
    assert abs(wrap_deg_180(heading - 180.0)) < 10.0             # on to (300, 0), not back to (0, 300)

    # a mission downloaded from the autopilot: its MISSION_CURRENT decides, and progress is told back
    spec = MissionSpec(ORIGIN, tuple(FRAME.enu2geodetic(e, n) for e, n in route), 3.0, seqs=(1, 2, 3))
    d = GuidanceDaemon(DaemonConfig(rate_hz=2.0), mission=spec)
    d.on_message(heartbeat(), 0, 0.05)
    d.on_message(heartbeat(), 0, 0.1)                             # pinned (AutopilotLink.CHOOSE_BEATS)
    d.on_message(wire(AP.mission_current_encode(2), AP), 0, 0.1)
    drv = Driver(d, pos=(0.0, 0.0), heading=0.0)
    drv.run(2.0)
    assert d.guidance.index == 1                                 # item 2 is waypoint 2, though (0, 0) is nearer leg 1
    drv.pos = [300.0, 300.0]                                     # reach waypoint 2
    drv.run(2.0)
    told = [m for _, m in drv.out if m.get_type() == "MISSION_SET_CURRENT"]
    assert [(m.seq, m.target_system, m.target_component) for m in told] == [(3, 1, 1)]


def test_a_scenario_missions_first_leg_starts_at_the_boats_start_not_at_the_grid_origin(tmp_path):
    """Found by the fault test of a daemon restart: a scenario mission's home was taken as the
    grid's origin (0, 0). A boat at (0, -68) on the way from her start (0, -450) through
    (0, -150) to (0, 150) then lay on the "first leg" (0, 0) -> (0, -150), and the restarted
    daemon turned her back to the waypoint she had passed."""
    from usv_guidance.daemon.config import mission_from_scenario
    from usv_guidance.daemon.guidance_setup import build_guidance

    path = tmp_path / "route.toml"
    path.write_text('name = "route"\n[grid]\ncell_size_m = 10.0\nwidth = 120\nheight = 120\n'
                    'origin_m = [-600.0, -600.0]\ngeo_origin = [59.9, 10.7]\n[[vessel]]\nname = "USV"\n'
                    'start_m = [0.0, -450.0]\nwaypoints_m = [[0.0, -150.0], [0.0, 150.0]]\ngoal_m = [0.0, 450.0]\n'
                    'speed_mps = 3.0\nguidance = "mavlink"\n')
    spec = mission_from_scenario(path)
    for (e, n), index in (((0.0, -440.0), 0), ((0.0, -68.0), 1), ((0.0, 300.0), 2)):
        _, g = build_guidance(DaemonConfig(), spec, *FRAME.enu2geodetic(e, n))
        assert g.index == index, (e, n, g.index)


def test_the_link_delay_is_measured_with_timesync_and_slows_then_holds_the_boat():
    """Issue 12 (latency): the round trip of the daemon's TIMESYNC requests, answered here
    after ``delay`` seconds each way, is the link delay. Over ``max_link_delay_s`` one way
    she slows in proportion, over twice it she holds, and full speed returns with the link."""
    d = GuidanceDaemon(DaemonConfig(rate_hz=2.0, max_link_delay_s=2.5), mission=mission((0, 20000)))
    drv = Driver(d)
    pending = []

    def run(seconds, delay):
        for _ in range(int(round(seconds / 0.2))):
            drv.t += 0.2
            if abs(drv.t - round(drv.t)) < 1e-6:
                d.on_message(heartbeat(), 0, drv.t)
            d.on_message(position(drv.t, 0.0, 3.0 * drv.t, 0.0, 3.0), 0, drv.t)
            while pending and pending[0][0] <= drv.t + 1e-9:
                d.on_message(pending.pop(0)[1], 0, drv.t)
            new = d.tick(drv.t)
            drv.out.extend(new)
            for _, m in new:
                if m.get_type() == "TIMESYNC" and m.tc1 == 0:    # the autopilot answers it
                    pending.append((drv.t + 2 * delay, wire(AP.timesync_encode(int(drv.t * 1e9), m.ts1), AP)))
                    pending.sort(key=lambda p: p[0])

    run(10.0, 0.1)
    assert d.delay.rtt_s(d.clock.rate) == pytest.approx(0.2, abs=0.21)
    assert heading_speed(setpoints(drv.out)[-1][1])[1] == pytest.approx(3.0, abs=0.1)
    assert d.guidance.planner.config.latency_s == pytest.approx(0.5 + d.delay.rtt_s(d.clock.rate), abs=0.06)
    drv.out.clear()
    run(20.0, 3.0)                                      # 3 s each way: over the 2.5 s bound
    assert d.delay.rtt_s(d.clock.rate) == pytest.approx(6.0, abs=0.21)
    assert heading_speed(setpoints(drv.out)[-1][1])[1] == pytest.approx(3.0 * 2.5 / 3.0, abs=0.15)
    assert any(t.startswith("link delay 3.0 s over 2.5 s: slowing to 83%") for t in texts(drv.out)), texts(drv.out)
    drv.out.clear()
    run(40.0, 6.0)                                      # over twice the bound: she holds
    assert heading_speed(setpoints(drv.out)[-1][1])[1] < 0.01
    assert any(t.startswith("link delay 6.0 s, over twice 2.5 s: holding") for t in texts(drv.out))
    drv.out.clear()
    run(40.0, 0.1)
    assert heading_speed(setpoints(drv.out)[-1][1])[1] == pytest.approx(3.0, abs=0.1)
    assert any(t.startswith("link delay back to") for t in texts(drv.out))


def test_timesync_answers_that_come_in_a_burst_after_a_freeze_are_one_sample_not_a_slow_link():
    """Issue 31: after the autopilot was frozen 4 s, the answers to the requests sent meanwhile
    came together and counted as round trips of 1-4 s: "link delay 52.4 s ... holding". Answers
    arriving together are one sample, the newest request's; one overtaken by a newer request's
    answer is none; a link really slow is measured all the same."""
    from usv_guidance.daemon.latency import WINDOW, LinkDelay
    from usv_guidance.link.mav import encoder

    link, mav = LinkDelay(), encoder(1, 191)
    answer = encoder(1, 1)

    def reply(req, wall_s):
        return link.on_timesync(answer.timesync_encode(int(wall_s * 1e9), req.ts1), wall_s)

    wall = 0.0
    for _ in range(10):                        # a healthy link: 0.1 s round trips
        req = link.request(mav, wall)
        assert reply(req, wall + 0.1)
        wall += 1.0
    frozen = [link.request(mav, wall + k) for k in range(4)]     # frozen 4 s: no answer
    wall += 4.0
    assert all(reply(req, wall + 0.001 * k) for k, req in enumerate(frozen))   # then all at once
    assert link.rtt_s(10.0) == pytest.approx(1.0, abs=0.05)      # 0.1 s at x10, not tens of seconds
    assert link.held_up == 3
    # a link that is really slow, 3 s each way: the answers come one a second, each its own sample
    in_flight = []
    for step in range(400):                    # 40 s in steps of 0.1 s
        now = wall + 0.1 * step
        req = link.request(mav, now)
        if req is not None:
            in_flight.append((now + 6.0, req))
        while in_flight and in_flight[0][0] <= now + 1e-9:
            assert reply(in_flight.pop(0)[1], now)
    assert link.rtt_s(1.0) == pytest.approx(6.0, abs=0.15)
    assert link.held_up == 3
    # reordered: the answer to a request comes 2 s after the next one's (0.1 s): late, not a sample
    wall += 100.0
    for _ in range(WINDOW):
        req = link.request(mav, wall)
        assert reply(req, wall + 0.1)
        wall += 1.0
    older, newer = link.request(mav, wall), link.request(mav, wall + 1.0)
    assert reply(newer, wall + 1.1) and reply(older, wall + 3.1)
    assert link.rtt_s(1.0) == pytest.approx(0.1, abs=0.01) and link.held_up == 4


@pytest.mark.parametrize("signed", [False, True])
def test_an_unsigned_link_is_said_to_be_unauthenticated_when_the_autopilot_is_found(tmp_path, signed):
    """Issue 31: every spoof was stopped by --signing-key and none by the defaults. Without a
    key the daemon's first STATUSTEXT to the autopilot says the link is unauthenticated."""
    key = None
    if signed:
        key = tmp_path / "k.key"
        key.write_text("ab" * 32)
    d = GuidanceDaemon(DaemonConfig(signing_key_file=key), mission=mission((0, 2000)))
    drv = Driver(d)
    if signed:             # frames signed with the key, as a signing autopilot sends them
        from usv_guidance.link import signing
        from usv_guidance.link.mav import encoder
        signed_ap = encoder(1, 1)
        signing.enable(signed_ap, signing.load_key(key), sign_outgoing=True)
        for k in range(10):
            d.on_message(heartbeat(mav=signed_ap), 0, 0.5 * k)
            drv.out.extend(d.tick(0.5 * k))
    else:
        drv.run(3.0)
    said = texts(drv.out)
    warned = [x for x in said if x.startswith("link unauthenticated")]
    assert d.autopilot is not None
    assert warned == ([] if signed else ["link unauthenticated (no --signing-key): anyone on it is heard; sign it, "
                                         "see docs/daemon.md"]), said
