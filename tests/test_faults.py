"""Fault injection (issue 12): the SITL and the daemon as separate processes, the link between
them through a proxy of our own (tests/faults.py) that drops, duplicates, reorders, delays
and cuts, and injects frames from the autopilot's own address. Each case gets the assertion
it deserves: arrived, no grounding, separation >= the safe distance, no traceback."""

import json
import math
import random
import re
import threading
import time
from pathlib import Path

import pytest
from e2e import ALONE, DAEMON_READY_S, SHORT_RUN, Gcs, daemon, free_port, sitl
from faults import FaultProxy, Faults
from test_e2e import fuzz_datagrams

from usv_guidance.demo import demo_scenario_path, summarize
from usv_guidance.scenario import load_scenario

pytestmark = pytest.mark.slow

# the real-time factor of the runs that assert no failsafe stop under a flood or a lossy link:
# the daemon's 3 s failsafe is 3 s of the autopilot's time, 150 ms of wall time at 20x -- with
# both cores busy the SITL, the proxy and the daemon, all runnable, missed that by scheduling
# alone (the flood 2 of 3 runs, the lossy link once in a full suite); at 10x (300 ms) each
# passed 3 of 3 there, but the 1 MB flood failed once in CI beside two busy loops (a position
# 300 ms late, issue 31); at 5x the margin is 600 ms, as the lossy link's. The flood stays
# 2,000 reports a second of wall time: four times as dense in simulated time as at 20x. They
# sail a shorter passage than SHORT_RUN's (500 m, the ferry met 86 s in), so that the slower
# clock costs no wall time.
FAILSAFE_SPEEDUP = 5.0
SHORT_PASSAGE = (SHORT_RUN.replace("start_m = [0.0, -450.0]", "start_m = [0.0, -250.0]")
                 .replace("goal_m = [0.0, 450.0]", "goal_m = [0.0, 250.0]")
                 .replace("start_m = [10.0, 500.0]", "start_m = [10.0, 350.0]"))
# the lossy link at 10x failed once in a whole suite run beside two busy loops (load 4-6: a
# 300 ms stall of the SITL or the proxy -- 3 s simulated -- with 30 % of the fixes lost anyway,
# issue 31); at 5x its wall margin is 600 ms
LOSSY_SPEEDUP = 5.0


def _counted(out: str) -> dict:
    """The daemon's report at stop: what it ignored or counted."""
    import ast

    return ast.literal_eval(out[out.index("ignored or counted: "):].splitlines()[0].split(": ", 1)[1])


class Rig:
    """SITL -> proxy -> daemon, and a ground station on the SITL's own stream."""

    def __init__(self, tmp_path, scenario_text: str | None = None, faults: Faults | None = None, seed: int = 1, *,
                 scenario: Path | None = None, mission: Path | None = None, speedup: float = 10.0,
                 daemon_args: tuple[str, ...] = (), sitl_args: tuple[str, ...] = (), before_sitl=None) -> None:
        self.tmp = tmp_path
        tmp_path.mkdir(parents=True, exist_ok=True)
        if scenario is None:
            scenario = tmp_path / "scenario.toml"
            scenario.write_text(scenario_text)
        self.scenario, self.speedup, self.sitl_args = scenario, speedup, sitl_args
        self.p_daemon, self.p_proxy, self.p_gcs = free_port(), free_port(), free_port()
        self.record = tmp_path / "record.json"
        self.proxy = FaultProxy(self.p_proxy, self.p_daemon, faults, seed)
        self.proxy.start()
        self.gcs = Gcs(self.p_gcs)
        self.mission, self.daemon_args = mission or self.scenario, daemon_args
        self.daemon = self.start_daemon()
        if before_sitl is not None:    # e.g. a stranger heard before the autopilot (the daemon listens)
            before_sitl(self)
        self.sitl = self.start_sitl()

    def start_daemon(self):
        return daemon(self.tmp, [self.p_daemon], self.mission, *self.daemon_args)

    def start_sitl(self):
        return sitl(self.tmp, self.scenario, [self.p_proxy, self.p_gcs], speedup=self.speedup, record=self.record,
                    extra=self.sitl_args)

    def daemon_said(self, words: str) -> bool:
        """The daemon said ``words`` (its own log: on the lossy link its STATUSTEXT may be lost)."""
        return words in self.daemon.output()

    def wait_daemon_said(self, words: str, timeout_s: float) -> bool:
        return self.gcs.wait_for(lambda: self.daemon_said(words), timeout_s)

    def finish(self) -> dict:
        time.sleep(2 * (self.proxy.faults.delay_s + self.proxy.faults.jitter_s) + 0.3)   # what is still on the wire
        self.sitl.stop()
        return summarize(json.loads(self.record.read_text()))

    def close(self) -> None:
        self.sitl.stop()
        self.daemon.stop()
        self.gcs.close()
        self.proxy.stop()


def test_a_lossy_duplicating_reordering_delaying_link_still_brings_her_in_clear_of_the_ferry(tmp_path):
    """30 % loss, 30 % duplicates, 30 % reordering and 150-250 ms (simulated) of delay with
    jitter, both ways: she arrives, clear of the head-on ferry, with no failsafe stop. The
    delay is set in simulated time; the real-time factor is ``LOSSY_SPEEDUP``."""
    speedup = LOSSY_SPEEDUP
    rig = Rig(tmp_path, SHORT_RUN, Faults(drop=0.3, duplicate=0.3, reorder=0.3, delay_s=0.15 / speedup,
                                          jitter_s=0.1 / speedup), speedup=speedup)
    try:
        # a passage of some 330 s simulated: about 70 s at 5x, more on a busy machine (an event waited on)
        assert rig.wait_daemon_said("mission complete", 240), rig.daemon.output()[-3000:]
        s = rig.finish()
        # at the goal by the SITL's true track (its "mission complete" STATUSTEXT may be lost on this link)
        assert s["distance_to_goal_m"] <= 25.0 and not s["grounded"], s
        assert s["min_separation_m"] >= s["safe_distance_m"], s["ships"]
        assert not rig.daemon_said("failsafe"), rig.daemon.output()[-3000:]
        assert rig.proxy.counts["dropped"] > 100 and rig.proxy.counts["reordered"] > 100
        assert rig.daemon.alive()
    finally:
        rig.close()
    assert "Traceback" not in rig.daemon.output()


def test_frames_fuzzed_from_the_autopilots_own_address_reach_the_parser_and_she_keeps_steering(tmp_path):
    """The proxy's address is the one the daemon knows as its autopilot's: garbage, truncated
    and bit-flipped frames, and positions with random times and places, reach the parser."""
    rig = Rig(tmp_path, ALONE, speedup=20.0)
    rng = random.Random(99)
    try:
        assert rig.gcs.wait_for(lambda: rig.gcs.speed_mps > 2.5, 30), rig.daemon.output()[-3000:]
        end_t = rig.gcs.t_s + 30.0
        sent = 0
        for datagram in fuzz_datagrams(rng):
            rig.proxy.inject(datagram)
            sent += 1
            if sent % 20 == 0:
                rig.gcs.pump(0.01)
                if rig.gcs.t_s >= end_t:
                    break
        assert sent > 1000
        rig.gcs.pump(1.0)
        assert rig.daemon.alive()
        assert not rig.daemon_said("failsafe"), rig.daemon.output()[-3000:]
        assert rig.gcs.speed_mps > 2.5
        assert rig.wait_daemon_said("mission complete", 60)
        s = rig.finish()
        assert s["arrived"] and not s["grounded"], s
    finally:
        rig.close()
    out = rig.daemon.output()
    assert "Traceback" not in out
    counted = _counted(out)
    # the parser and the gates saw it
    assert any("bad-data" in k for k in counted) and any("implausible-jump" in k for k in counted), counted


def test_an_autopilot_restart_mid_mission_is_followed_and_she_goes_on_when_the_operator_says(tmp_path):
    """Issue 12: after the SITL was killed and restarted (time_boot_ms back to 0) the SITL kept
    saying "guided: no setpoint for 3 s: stopping" and "setpoints back" every 5 s for about
    100 s. Now the daemon follows the reboot. Issue 31: it does not arm or select GUIDED again
    on its own (``--arm`` arms once, at start): it waits, and when the operator arms and selects
    GUIDED it sails on to the goal."""
    from usv_guidance.link.mav import MODE_GUIDED

    rig = Rig(tmp_path, ALONE, speedup=20.0)
    try:
        assert rig.gcs.wait_for(lambda: rig.gcs.speed_mps > 2.5, 30), rig.daemon.output()[-3000:]
        rig.sitl.stop()
        time.sleep(0.3)
        t_wall = time.monotonic()
        rig.gcs.t_s = 0.0                       # the ground station's view of the clock starts again too
        rig.sitl = rig.start_sitl()
        assert rig.wait_daemon_said("autopilot restarted: waiting for the operator to arm and select GUIDED", 20), \
            rig.daemon.output()[-3000:]
        t_up = rig.gcs.t_s
        assert rig.gcs.wait_for(lambda: rig.gcs.t_s > t_up + 20.0, 20)          # 20 s of its time: left alone
        assert not rig.gcs.armed and rig.gcs.mode != MODE_GUIDED, (rig.gcs.armed, rig.gcs.mode)
        rig.gcs.take(MODE_GUIDED)                                                 # the operator
        assert rig.gcs.wait_for(lambda: rig.gcs.speed_mps > 2.5, 30), rig.gcs.texts[-10:]
        assert time.monotonic() - t_wall < 60
        assert rig.wait_daemon_said("mission complete", 60), rig.gcs.texts[-10:]
        s = rig.finish()
        assert s["arrived"] and not s["grounded"], s
    finally:
        rig.close()
    out = rig.daemon.output()
    assert "Traceback" not in out and "armed in GUIDED: guidance steering" in out


def _inject_ahead(rig, ahead_s: float, until, burst: int = 1, limit: int = 400) -> int:
    """A spoofer on the autopilot's own address: once a second of the SITL's time, ``burst``
    GLOBAL_POSITION_INT at the boat's true position stamped ``ahead_s`` ahead of its time."""
    from usv_guidance.link.mav import encoder

    mav, sent, last_t = encoder(1, 1), 0, -1.0
    while not until() and sent < limit:
        rig.gcs.pump(0.02)
        if rig.gcs.t_s - last_t < 1.0 or not rig.gcs.lat_e7:
            continue
        last_t = rig.gcs.t_s
        for j in range(burst):
            t_ms = int((rig.gcs.t_s + ahead_s) * 1000) + 10 * j
            rig.proxy.inject(mav.global_position_int_encode(t_ms, rig.gcs.lat_e7, rig.gcs.lon_e7, 0, 0, 0, 0, 0,
                                                            0).pack(mav))
            sent += 1
    return sent


@pytest.mark.parametrize("burst", [1, 3])
def test_fixes_stamped_5_s_ahead_in_hold_never_take_the_boat_from_her_operator(tmp_path, burst):
    """Issue 31: the boat in HOLD (the operator's) got fixes at her true position stamped 5 s
    ahead; the daemon (--arm) took 18 "reboots" and sent DO_SET_MODE GUIDED 4 times, and she
    sailed off. Now she stays in HOLD, stopped, through 30 s of them (one a second, or bursts
    of three that agree), nothing is taken for a reboot, and when the operator selects GUIDED
    again the daemon resumes and steers her."""
    from usv_guidance.link.mav import MODE_GUIDED, MODE_HOLD

    rig = Rig(tmp_path, ALONE, speedup=10.0)
    try:
        assert rig.gcs.wait_for(lambda: rig.gcs.speed_mps > 2.5, 30), rig.daemon.output()[-3000:]
        rig.gcs.take(MODE_HOLD, arm=False)
        assert rig.wait_daemon_said("operator has the boat (HOLD)", 20), rig.daemon.output()[-3000:]
        t0 = rig.gcs.t_s
        sent = _inject_ahead(rig, 5.0, lambda: rig.gcs.t_s > t0 + 30.0, burst)
        assert sent >= 25 * burst
        rig.gcs.pump(1.0)
        assert rig.gcs.mode == MODE_HOLD and rig.gcs.speed_mps < 0.1, (rig.gcs.mode, rig.gcs.speed_mps)
        assert not rig.daemon_said("autopilot restarted")
        rig.gcs.take(MODE_GUIDED, arm=False)
        assert rig.wait_daemon_said("GUIDED again: resuming the mission", 20), rig.daemon.output()[-3000:]
        assert rig.gcs.wait_for(lambda: rig.gcs.speed_mps > 2.5, 30), rig.gcs.texts[-10:]
        rig.daemon.stop()           # its report at stop
    finally:
        rig.close()
    out = rig.daemon.output()
    assert "Traceback" not in out
    counted = _counted(out)
    assert "autopilot-reboot" not in counted, counted
    assert counted.get("time_boot_ms:implausible-jump", 0) + counted.get("time_boot_ms:pulled-ahead", 0) >= 25, counted


def test_in_hold_every_attack_at_once_never_takes_the_boat_from_her_operator(tmp_path):
    """Issue 31: "the README's claim 'never takes the boat from its operator' is a tested
    property, held under every attack". The operator holds the boat (HOLD, armed) while,
    all at once: the tlog is on a full disk, the AIS input floods with 1 MB lines, a second
    boat (system 2) and a stranger with the autopilot's own ids heartbeat "armed, GUIDED"
    from their own addresses, the autopilot freezes for 4 s (SIGSTOP), fixes at her place
    stamped 5 s ahead arrive, and one MMSI is reported 200 m and 5 km away by turns. For
    30 s of her time after it: no mode but the operator's HOLD (the SITL's record of its
    modes), stopped, nothing sent to either stranger, no reboot believed. Then the operator
    selects GUIDED, and the daemon steers her on."""
    import os
    import signal

    from usv_guidance.geo import LocalFrame
    from usv_guidance.link.mav import MODE_GUIDED, MODE_HOLD, encoder, mavlink

    flood = NmeaFlood()
    rogue, twin = encoder(2, 1), encoder(1, 1)
    second_boat = Impostor(lambda: [rogue.heartbeat_encode(11, 3, 0x81, 15, 4).pack(rogue)])   # armed, GUIDED
    same_ids = Impostor(lambda: [twin.heartbeat_encode(11, 3, 0x81, 15, 4).pack(twin)])
    frame, mav = LocalFrame(59.9, 10.7), encoder(1, 1)

    def ais(east_m, north_m):
        lat, lon = frame.enu2geodetic(east_m, north_m)
        return mav.ais_vessel_encode(257000009, int(lat * 1e7), int(lon * 1e7), 18000, 18000, 400, 0,
                                     mavlink.AIS_NAV_STATUS_UNDER_WAY, mavlink.AIS_TYPE_PASSENGER, 60, 20, 8, 8, b"",
                                     b"GHOST", 0, mavlink.AIS_FLAGS_VALID_COG | mavlink.AIS_FLAGS_VALID_VELOCITY
                                     | mavlink.AIS_FLAGS_VALID_DIMENSIONS).pack(mav)

    rig = Rig(tmp_path, ALONE, speedup=10.0, daemon_args=("--tlog", "/dev/full", "--ais", flood.url))
    try:
        assert rig.gcs.wait_for(lambda: rig.gcs.speed_mps > 2.5, 60), rig.daemon.output()[-3000:]
        rig.gcs.take(MODE_HOLD, arm=False)
        assert rig.wait_daemon_said("operator has the boat (HOLD)", 20), rig.daemon.output()[-3000:]
        second_boat.start(rig.p_daemon)
        same_ids.start(rig.p_daemon)
        os.kill(rig.sitl.p.pid, signal.SIGSTOP)
        try:
            time.sleep(4.0)
        finally:
            os.kill(rig.sitl.p.pid, signal.SIGCONT)
        rig.gcs.pump(0.5)              # the SITL's clock, paced by the wall, has jumped the freeze
        t0, k = rig.gcs.t_s, [0]

        def until():
            k[0] += 1
            if k[0] % 25 == 0:
                rig.proxy.inject(ais(0.0, 200.0) if k[0] % 50 else ais(5000.0, 0.0))
            return rig.gcs.t_s > t0 + 30.0

        assert _inject_ahead(rig, 5.0, until) >= 25
        rig.gcs.pump(1.0)
        assert rig.gcs.mode == MODE_HOLD and rig.gcs.speed_mps < 0.1, (rig.gcs.mode, rig.gcs.speed_mps)
        t_guided = rig.gcs.t_s
        rig.gcs.take(MODE_GUIDED, arm=False)
        assert rig.wait_daemon_said("GUIDED again: resuming the mission", 20), rig.daemon.output()[-3000:]
        assert rig.gcs.wait_for(lambda: rig.gcs.speed_mps > 2.5, 30), rig.gcs.texts[-10:]
        rig.daemon.stop()           # its report at stop
        rig.finish()
    finally:
        second_boat.stop()
        same_ids.stop()
        flood.stop()
        rig.close()
    out = rig.daemon.output()
    assert "Traceback" not in out and "autopilot restarted" not in out, out[-3000:]
    modes = json.loads(rig.record.read_text())["modes"]
    t_hold = next(t for t, m in modes if m == "HOLD")
    t_next, m_next = next((t, m) for t, m in modes if t > t_hold)
    assert m_next == "GUIDED" and t_next >= t_guided - 0.5, (modes, t_guided)     # the operator's, nobody's before
    for stranger in (second_boat, same_ids):
        assert not {"SET_POSITION_TARGET_GLOBAL_INT", "COMMAND_LONG", "STATUSTEXT"} & set(stranger.heard)
    counted = _counted(out)
    assert counted["tlog-write-error"] == 1 and counted["nmea:line-too-long"] > 0, counted


def test_fixes_stamped_5_s_ahead_while_sailing_neither_restart_nor_stop_her(tmp_path):
    """Issue 31: positions stamped 5 s ahead while she sails made 283 "autopilot restarted" and
    92 failsafe flips. Now: refused and counted, no reboot, no failsafe, and she completes the
    mission."""
    rig = Rig(tmp_path, ALONE, speedup=10.0)
    try:
        assert rig.gcs.wait_for(lambda: rig.gcs.speed_mps > 2.5, 30), rig.daemon.output()[-3000:]
        sent = _inject_ahead(rig, 5.0, lambda: rig.daemon_said("mission complete"), burst=2)
        assert sent >= 60
        assert rig.wait_daemon_said("mission complete", 60), rig.daemon.output()[-3000:]
        s = rig.finish()
        assert s["arrived"] and not s["grounded"], s
    finally:
        rig.close()
    out = rig.daemon.output()
    assert "Traceback" not in out and "failsafe" not in out and "restarted" not in out, out[-3000:]
    assert _counted(out).get("time_boot_ms:implausible-jump", 0) >= sent - 2


def _arrived_and_stops_cleanly(rig) -> dict:
    """The run's summary, once she is at her goal, not aground, with the daemon still up and
    stopping with exit 0 when told (the full-disk tests: logging never stops the boat)."""
    s = rig.finish()
    assert s["arrived"] and not s["grounded"], s
    assert rig.daemon.alive()
    assert rig.daemon.stop() == 0
    return s


def test_a_tlog_on_a_full_disk_stops_the_record_not_the_boat(tmp_path):
    """Issue 31: with --tlog on a full filesystem (/dev/full) the daemon exited with code 2
    after 11 setpoints ("usv-guidance: error: : No space left on device"). Now the tlog is
    closed with one STATUSTEXT naming it, counted, and she sails her mission; the daemon
    stops cleanly when told."""
    import os

    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full on this system")
    rig = Rig(tmp_path, ALONE, speedup=20.0, daemon_args=("--tlog", "/dev/full"))
    try:
        assert rig.wait_daemon_said("mission complete", 60), rig.daemon.output()[-3000:]
        _arrived_and_stops_cleanly(rig)
    finally:
        rig.close()
    out = rig.daemon.output()
    assert "Traceback" not in out and "error:" not in out, out[-3000:]
    assert out.count("tlog: /dev/full: No space left on device: recording stopped") == 1, out[-3000:]
    assert any(text.startswith("tlog: /dev/full: No space left") for _, _, text in rig.gcs.texts), rig.gcs.texts[-10:]
    counted = _counted(out)
    assert counted["tlog-write-error"] == 1 and counted["tlog-frames-dropped"] > 100, counted


def test_a_daemon_log_on_a_full_disk_stops_neither_the_daemon_nor_the_boat(tmp_path):
    """Issue 31 deliver 4, the log beside the tlog: the daemon's log is its stderr (a service
    manager's journal, or a file it is sent to). Sent to a full disk (/dev/full, -v: every
    line fails), she still sails her mission: the daemon's own "mission complete" reaches the
    ground station, the SITL's true track arrives, and the daemon exits 0 when stopped."""
    import os

    from e2e import Proc

    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full on this system")

    class Unread(Proc):
        def output(self) -> str:          # /dev/full reads as endless zeros: nothing to read
            return ""

    class FullLog(Rig):
        def start_daemon(self):
            return Unread(["-m", "usv_guidance.cli", "-v", "run", "--arm", "--connect",
                           f"udpin:127.0.0.1:{self.p_daemon}", "--mission", str(self.mission)], Path("/dev/full"))

    rig = FullLog(tmp_path, ALONE, speedup=20.0)
    try:
        # an event waited on: the first start may compile the kernels; a daemon that died ends the wait
        rig.gcs.wait_for(lambda: rig.gcs.said("mission complete") is not None or not rig.daemon.alive(), DAEMON_READY_S)
        assert rig.gcs.said("mission complete") is not None, (rig.daemon.alive(), rig.gcs.texts[-10:])
        _arrived_and_stops_cleanly(rig)
    finally:
        rig.close()


@pytest.mark.parametrize("one_way_s", [1.0, 2.0])
def test_a_link_delay_of_seconds_each_way_in_the_harbour_no_grounding_and_clear_of_the_ships(tmp_path, one_way_s):
    """Issue 12: with a one-way delay of 1 s (the paper's satellite link) the boat ran aground in
    the demo harbour at 186 s. The delay is measured (TIMESYNC), the own ship and the traffic
    are predicted to when the setpoint acts, and the rocks' margin grows by the distance
    sailed meanwhile. At 2 s each way a late stop still carried her a few metres into the
    margin about one run in two, where the planner stopped her for good; now she backs out
    (``LsdaApf._back_out``) and says so. The demo harbour (rocks, a ferry, a cargo ship) at
    x20; the delay is in simulated seconds."""
    scenario = demo_scenario_path()
    scn = load_scenario(scenario)
    speedup = 20.0
    rig = Rig(tmp_path / "rig", scenario=scenario, mission=scenario.with_suffix(".plan"), speedup=speedup,
              faults=Faults(delay_s=one_way_s / speedup),
              daemon_args=("--safe-distance-m", str(scn.safe_distance_m), "--fence-margin-m", "20"))
    try:
        assert rig.wait_daemon_said("mission complete", 120), rig.daemon.output()[-3000:]
        s = rig.finish()
        assert s["arrived"] and not s["grounded"], s
        assert s["min_separation_m"] >= s["safe_distance_m"], s["ships"]
        assert rig.daemon.alive()
    finally:
        rig.close()
    out = rig.daemon.output()
    assert "Traceback" not in out and "could not" not in out
    assert out.count("inside the rocks' margin") == out.count("out of the rocks' margin"), out[-3000:]


def test_with_signing_spoofed_positions_unsigned_or_signed_with_a_wrong_key_never_reach_the_daemon(tmp_path):
    """Issue 12: spoofed frames signed with a wrong key ran the boat aground, because no
    signing was checked at all. The SITL and the daemon share a passphrase; a spoofer on the
    autopilot's own address sends positions unsigned and signed with another key: all are
    counted and dropped before any handler, and she sails on to her goal."""
    from usv_guidance.link import signing
    from usv_guidance.link.mav import encoder

    key_file = tmp_path / "boat.key"
    key_file.write_text("harbour launch 2026\n")
    rig = Rig(tmp_path, ALONE, speedup=20.0, daemon_args=("--signing-key", str(key_file)),
              sitl_args=("--signing-key", str(key_file)))
    unsigned, forged = encoder(1, 1), encoder(1, 1)
    signing.enable(forged, b"\x07" * 32, sign_outgoing=True)
    rng = random.Random(5)
    try:
        assert rig.gcs.wait_for(lambda: rig.gcs.speed_mps > 2.5, 30), rig.daemon.output()[-3000:]
        for k in range(600):
            mav = unsigned if k % 2 else forged
            rig.proxy.inject(mav.global_position_int_encode(int(rig.gcs.t_s * 1000) + 100, 599_000_000 + rng.randrange(10**6),
                                                            107_000_000, 0, 0, 300, 0, 0, 9000).pack(mav))
            rig.proxy.inject(mav.heartbeat_encode(11, 3, 0, 4, 4).pack(mav))     # and a HOLD, disarmed "autopilot"
            if k % 20 == 0:
                rig.gcs.pump(0.05)
        assert rig.wait_daemon_said("mission complete", 60), rig.daemon.output()[-3000:]
        s = rig.finish()
        assert s["arrived"] and not s["grounded"], s
        assert s["guided_setpoints"] > 100            # the SITL took the daemon's signed setpoints
    finally:
        rig.close()
    out = rig.daemon.output()
    counted = _counted(out)
    assert counted["unsigned-or-bad-signature"] == 1200, counted
    assert not any("implausible-jump" in k for k in counted) and "operator" not in out, counted


def test_an_ais_flood_on_the_link_leaves_the_ferry_tracked_and_avoided(tmp_path):
    """Issue 12: 10,000 distinct MMSIs in a few seconds brought the boat within 0.12 m of the
    head-on ferry. The same flood, as AIS_VESSEL from the autopilot's own address (2,000 a
    second for 5 s, 5-40 km away, all bearings), while the ferry comes: she arrives clear."""
    from usv_guidance.geo import LocalFrame
    from usv_guidance.link.mav import encoder, mavlink

    mav, frame, rng = encoder(1, 1), LocalFrame(59.9, 10.7), random.Random(7)
    # the flood is made before the run, so that encoding it does not take the test process's
    # time from its own proxy thread while the ferry comes
    flood = []
    for k in range(10_000):
        a, r = rng.uniform(0, 2 * math.pi), rng.uniform(5_000, 40_000)
        lat, lon = frame.enu2geodetic(r * math.sin(a), r * math.cos(a))
        flood.append(mav.ais_vessel_encode(
            300_000_000 + k, int(lat * 1e7), int(lon * 1e7), rng.randrange(36000), rng.randrange(36000), 500, 0,
            mavlink.AIS_NAV_STATUS_UNDER_WAY, mavlink.AIS_TYPE_CARGO, 10, 10, 3, 3, b"", b"FLOOD", 0,
            mavlink.AIS_FLAGS_VALID_COG | mavlink.AIS_FLAGS_VALID_VELOCITY).pack(mav))
    rig = Rig(tmp_path, SHORT_PASSAGE, speedup=FAILSAFE_SPEEDUP)
    try:
        assert rig.gcs.wait_for(lambda: rig.gcs.speed_mps > 2.5, 30), rig.daemon.output()[-3000:]
        t0 = time.monotonic()
        for k, frame_bytes in enumerate(flood):
            rig.proxy.inject(frame_bytes)
            if k % 200 == 199:          # 2,000 a second
                rig.gcs.pump(max(0.0, t0 + (k + 1) / 2000.0 - time.monotonic()))
        assert rig.wait_daemon_said("mission complete", 90), rig.daemon.output()[-3000:]
        s = rig.finish()
        assert s["arrived"] and not s["grounded"], s
        assert s["min_separation_m"] >= s["safe_distance_m"], s["ships"]
        assert not rig.daemon_said("failsafe")
    finally:
        rig.close()
    out = rig.daemon.output()
    assert "Traceback" not in out
    counted = _counted(out)
    # the flood reached the tracker, which kept at most 2,000 tracks, the farthest given up first
    assert counted["AIS_VESSEL:created"] > 9000 and counted["tracks-evicted"] > 5000, counted


class NmeaFlood:
    """An AIS receiver gone mad on TCP (``url`` for --ais): 1 MB "lines" as fast as they are taken."""

    def __init__(self) -> None:
        import socket

        self.server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.server.bind(("127.0.0.1", 0))
        self.server.listen(1)
        self.url = f"tcp://127.0.0.1:{self.server.getsockname()[1]}"
        self.stop_event, self.sent = threading.Event(), 0
        threading.Thread(target=self._flood, daemon=True).start()

    def _flood(self) -> None:
        blob = b"!AIVDM," + b"x" * 1_000_000 + b"\r\n"
        self.server.settimeout(1.0)
        while not self.stop_event.is_set():
            try:
                conn, _ = self.server.accept()
            except OSError:
                continue
            try:
                while not self.stop_event.is_set():
                    conn.sendall(blob)
                    self.sent += len(blob)
            except OSError:
                pass
            finally:
                conn.close()

    def stop(self) -> None:
        self.stop_event.set()
        self.server.close()


def test_a_flood_of_1_mb_nmea_lines_over_tcp_keeps_the_setpoint_rate(tmp_path):
    """Issue 31: 1 MB lines over the AIS TCP input (3.1 GB in 40 s) took the daemon's CPU to
    98 % and its setpoints from about 1,850 to 187; the longest gap was 2.9 s, just under the
    autopilot's 3 s GUIDED timeout. Now the source is read at most 64 kB a pass and 256 kB a
    second, and lines longer than a sentence are dropped whole: all through the passage,
    with the ferry coming head-on, the setpoints keep their rate (no gap of 3 s, two a second
    on average, no failsafe -- a fix 0.3 s late once made one, in a full suite, when the flood
    was read as fast as it came and starved the SITL beside it), she arrives clear of the
    ferry, and the flood is counted.

    "A flood never delays a setpoint by more than one control period": the work the flood
    puts into one control step, the AIS input's longest pass in the daemon's CPU time, is
    under one control period as this run's autopilot clock ticks (0.5 s at 10x: 50 ms of wall
    time; 2.3 ms measured idle). CPU time, because a busy machine's scheduler stretches the
    wall-time gaps between setpoints whether the input floods or not."""
    from usv_guidance.link import tlog
    from usv_guidance.link.mav import encoder

    flood = NmeaFlood()
    record = tmp_path / "daemon.tlog"
    rig = Rig(tmp_path, SHORT_PASSAGE, speedup=FAILSAFE_SPEEDUP,
              daemon_args=("--ais", flood.url, "--tlog", str(record)))
    try:
        assert rig.wait_daemon_said("mission complete", 120), rig.daemon.output()[-3000:]
        s = rig.finish()
        assert s["arrived"] and not s["grounded"], s
        assert s["min_separation_m"] >= s["safe_distance_m"], s["ships"]
        rig.daemon.stop()
    finally:
        flood.stop()
        rig.close()
    sent = [flood.sent]
    out = rig.daemon.output()
    assert "Traceback" not in out and "failsafe" not in out, out[-3000:]
    assert not rig.gcs.said("guided: no setpoint"), rig.gcs.texts[-10:]
    counted = _counted(out)
    # offered far faster than an AIS feed (TCP held the rest back), read at the budget's rate
    assert sent[0] > 5_000_000 and counted["nmea:line-too-long"] > 5 and counted["nmea:input-over-budget"] > 5, \
        (sent, counted)
    # the setpoints the daemon sent, in the autopilot's time
    parser, times_s = encoder(0, 0), []
    for _, frame in tlog.read(record):
        for m in parser.parse_buffer(frame) or []:
            if m.get_type() == "SET_POSITION_TARGET_GLOBAL_INT":
                times_s.append(m.time_boot_ms / 1000.0)
    times_s = [t for t in times_s if t <= s["mission_complete_t_s"]]
    gaps = [b - a for a, b in zip(times_s, times_s[1:])]
    assert max(gaps) < 3.0, sorted(gaps)[-5:]
    assert len(times_s) >= 0.8 * 2.0 * (times_s[-1] - times_s[0]), (len(times_s), times_s[0], times_s[-1])
    pass_ms = float(re.search(r"AIS input: the longest pass took ([0-9.]+) ms of CPU", out).group(1))
    assert pass_ms < 500.0 / FAILSAFE_SPEEDUP, pass_ms


def test_ais_reports_for_the_ferrys_mmsi_from_5_km_away_do_not_hide_her(tmp_path):
    """Issue 31: AIS_VESSEL for the head-on ferry's own MMSI, 5 km east (110 of them, on the
    autopilot's address: a spoofer on the radio that the autopilot forwards), replaced her
    track with the far one; no head-on was declared and she passed the boat at 10.0 m. Now
    the far reports are a second place for her, both are avoided, the conflict is said, and
    the boat passes the real ferry beyond the safe distance and arrives."""
    from usv_guidance.geo import LocalFrame
    from usv_guidance.link.mav import encoder, mavlink

    mav, frame = encoder(1, 1), LocalFrame(59.9, 10.7)
    lat, lon = frame.enu2geodetic(5000.0, 0.0)
    spoof = mav.ais_vessel_encode(257000001, int(lat * 1e7), int(lon * 1e7), 18000, 18000, 400, 0,
                                  mavlink.AIS_NAV_STATUS_UNDER_WAY, mavlink.AIS_TYPE_PASSENGER, 60, 20, 8, 8, b"",
                                  b"FERRY", 0, mavlink.AIS_FLAGS_VALID_COG | mavlink.AIS_FLAGS_VALID_VELOCITY
                                  | mavlink.AIS_FLAGS_VALID_DIMENSIONS).pack(mav)
    rig = Rig(tmp_path, SHORT_PASSAGE, speedup=FAILSAFE_SPEEDUP)
    sent = 0
    try:
        assert rig.gcs.wait_for(lambda: rig.gcs.speed_mps > 2.5, 30), rig.daemon.output()[-3000:]
        last_t = -1.0
        while not rig.daemon_said("mission complete") and sent < 400:
            rig.gcs.pump(0.02)
            if rig.gcs.t_s - last_t >= 1.0:       # one a second of the SITL's time, in threes
                last_t = rig.gcs.t_s
                for _ in range(3):
                    rig.proxy.inject(spoof)
                    sent += 1
        assert rig.wait_daemon_said("mission complete", 90), rig.daemon.output()[-3000:]
        s = rig.finish()
        assert s["arrived"] and not s["grounded"], s
        assert s["min_separation_m"] >= s["safe_distance_m"], s["ships"]
    finally:
        rig.close()
    out = rig.daemon.output()
    assert "Traceback" not in out and sent >= 110
    assert "head-on with 257000001" in out, out[-3000:]
    assert "AIS: MMSI 257000001 reported" in out and "both places kept and avoided" in out, out[-3000:]
    counted = _counted(out)
    # opened once and followed there: the far reports (a fixed place claiming 4 m/s) restart only
    # the far hypothesis, never the ferry's
    assert counted["AIS_VESSEL:conflict"] == 1, counted


def test_a_second_autopilot_heard_first_is_never_followed(tmp_path):
    """Issue 12: a second autopilot with another system id, heard first, was followed and
    the real boat got no setpoints. Another vehicle's HOLD heartbeats and positions, from the
    autopilot's own address before and all through the run. With the autopilot pinned
    (``--autopilot-sysid 1``; unpinned, the first boat heard is served) the daemon serves
    system 1, says so once, and she sails her mission."""
    from usv_guidance.link.mav import encoder

    rogue = encoder(2, 1)
    stop = threading.Event()

    def talk(rig):
        while not stop.is_set():
            rig.proxy.inject(rogue.heartbeat_encode(11, 3, 0, 4, 4).pack(rogue))        # a boat, HOLD, disarmed
            rig.proxy.inject(rogue.global_position_int_encode(int(time.monotonic() * 1000) % 2**31, 599_100_000,
                                                              107_100_000, 0, 0, 0, 0, 0, 0).pack(rogue))
            time.sleep(0.05)

    def first(rig):
        threading.Thread(target=talk, args=(rig,), daemon=True).start()
        assert rig.wait_daemon_said("second autopilot heard: system 2", 10), rig.daemon.output()

    rig = Rig(tmp_path, ALONE, speedup=20.0, before_sitl=first, daemon_args=("--autopilot-sysid", "1"))
    try:
        assert rig.wait_daemon_said("mission complete", 60), rig.daemon.output()[-3000:]
        s = rig.finish()
        assert s["arrived"] and not s["grounded"], s
        assert s["guided_setpoints"] > 100
    finally:
        stop.set()
        rig.close()
    out = rig.daemon.output()
    assert "Traceback" not in out and out.count("second autopilot heard") == 1, out[-3000:]
    assert "autopilot found: system 1 component 1" in out


class Impostor:
    """A stranger on its own UDP address: sends ``frames()`` (packed MAVLink) to the daemon's port
    over and over, from ``start`` until ``stop``, and keeps the type of everything sent back to
    it (``heard``)."""

    def __init__(self, frames, recv_timeout_s: float = 0.05) -> None:
        import socket

        self.frames, self.stop_event, self.heard = frames, threading.Event(), []
        self.sent = threading.Event()         # set once 50 rounds of frames have gone out
        self._rounds = 0
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(recv_timeout_s)

    def start(self, port: int) -> None:
        threading.Thread(target=self._talk, args=(port,), daemon=True).start()

    def _talk(self, port: int) -> None:
        from usv_guidance.link.mav import encoder

        parser = encoder(0, 0)
        while not self.stop_event.is_set():
            try:
                for frame in self.frames():
                    self.sock.sendto(frame, ("127.0.0.1", port))
                self._rounds += 1
                if self._rounds >= 50:
                    self.sent.set()
                self.heard.extend(m.get_type() for m in (parser.parse_buffer(self.sock.recv(65535)) or []))
            except OSError:          # socket.timeout is one; a closed socket at stop another
                pass

    def stop(self) -> None:
        self.stop_event.set()
        self.sock.close()


@pytest.mark.parametrize("guard", ["pinned", "signed"])
def test_an_impostor_boat_heard_first_from_another_address_gets_nothing(tmp_path, guard):
    """Issue 31: a fake surface-boat autopilot (system 2) heartbeating from its own address
    before the real SITL started took the daemon's UDP link even with --autopilot-sysid 1:
    the real SITL's frames were dropped as foreign (30,186) and the boat got no setpoint.
    Now the link's peer comes from system 1's heartbeats only: she sails her mission, and
    the impostor, heard all through the run, receives no setpoint and no command. The same
    with no pin and both ends signed, as the demo and usv-sitl are by default: the
    impostor's unsigned frames are dropped before anything reads them. (Unpinned and
    unsigned, the first boat heard is the autopilot: nothing on the wire tells them apart;
    the daemon says the link is unauthenticated, docs/daemon.md.)"""
    from usv_guidance.link.mav import encoder

    rogue = encoder(2, 1)
    impostor = Impostor(lambda: [rogue.heartbeat_encode(11, 3, 0, 4, 4).pack(rogue),
                                 rogue.global_position_int_encode(int(time.monotonic() * 1000) % 2**31, 599_100_000,
                                                                  107_100_000, 0, 0, 0, 0, 0, 0).pack(rogue)])
    if guard == "pinned":
        daemon_args, sitl_args, said = ("--autopilot-sysid", "1"), (), "second autopilot heard: system 2"
    else:
        key_file = tmp_path / "boat.key"
        key_file.write_text("harbour launch 2026\n")
        daemon_args = sitl_args = ("--signing-key", str(key_file))
        said = None

    def first(rig):
        impostor.start(rig.p_daemon)
        if said:
            assert rig.wait_daemon_said(said, 10), rig.daemon.output()
        else:      # nothing to hear from a daemon that drops it all: the impostor's frames are ahead in its socket
            assert impostor.sent.wait(10)

    rig = Rig(tmp_path, ALONE, speedup=20.0, before_sitl=first, daemon_args=daemon_args, sitl_args=sitl_args)
    try:
        assert rig.wait_daemon_said("mission complete", 60), rig.daemon.output()[-3000:]
        s = rig.finish()
        assert s["arrived"] and not s["grounded"], s
        assert s["guided_setpoints"] > 100
    finally:
        impostor.stop()
        rig.close()
    out = rig.daemon.output()
    assert "Traceback" not in out and "autopilot found: system 1 component 1" in out
    assert "autopilot found: system 2" not in out
    heard = impostor.heard
    assert not {"SET_POSITION_TARGET_GLOBAL_INT", "COMMAND_LONG", "STATUSTEXT"} & set(heard), sorted(set(heard))
    counted = _counted(out)
    assert counted["udp:foreign-sender" if guard == "pinned" else "unsigned-or-bad-signature"] > 100, counted


def test_a_same_id_heartbeat_from_a_new_address_while_the_autopilot_is_frozen_does_not_take_the_link(tmp_path):
    """Issue 31: the SITL frozen 4 s (SIGSTOP), a heartbeat with its own system and component from
    another address took the UDP link (the peer timeout is 3 s): 835 setpoints went to the
    impostor and the real boat had none for 228 s. Now, unsigned, the new address is refused,
    counted and said; the real boat is steered again when it wakes, and the impostor gets
    nothing at all."""
    import signal

    from usv_guidance.link.mav import encoder

    fake = encoder(1, 1)
    impostor = Impostor(lambda: [fake.heartbeat_encode(11, 3, 0x81, 15, 4).pack(fake)], 0.02)   # armed, GUIDED

    rig = Rig(tmp_path, ALONE, speedup=20.0)
    try:
        assert rig.gcs.wait_for(lambda: rig.gcs.speed_mps > 2.5, 30), rig.daemon.output()[-3000:]
        os_kill = __import__("os").kill
        os_kill(rig.sitl.p.pid, signal.SIGSTOP)
        try:
            impostor.start(rig.p_daemon)
            assert rig.wait_daemon_said("heard from a new address after a silence", 10), rig.daemon.output()[-3000:]
            time.sleep(1.0)                                 # 4 s and more of silence in all
        finally:
            os_kill(rig.sitl.p.pid, signal.SIGCONT)
        assert rig.wait_daemon_said("mission complete", 90), rig.daemon.output()[-3000:]
        s = rig.finish()
        assert s["arrived"] and not s["grounded"], s
    finally:
        impostor.stop()
        rig.close()
    out = rig.daemon.output()
    assert "Traceback" not in out
    assert impostor.heard == [], sorted(set(impostor.heard))
    assert _counted(out)["udp:autopilot-new-address-unsigned"] > 10


def test_spoofed_positions_on_the_autopilots_address_are_refused_and_she_completes_the_mission(tmp_path):
    """Issue 12: spoofed GLOBAL_POSITION_INT on the autopilot's own address (no signing) kept
    the mission from ever completing. Between the real fixes, a spoofer's from 1-3 km away
    and one frame with time_boot_ms 2^32-1 (which once froze the daemon's clock): each is
    refused and counted, and she sails on to her goal with no failsafe stop."""
    from usv_guidance.geo import LocalFrame
    from usv_guidance.link.mav import encoder

    rig = Rig(tmp_path, ALONE, speedup=20.0)
    mav, frame, rng = encoder(1, 1), LocalFrame(59.9, 10.7), random.Random(3)
    try:
        assert rig.gcs.wait_for(lambda: rig.gcs.speed_mps > 2.5, 30), rig.daemon.output()[-3000:]
        rig.proxy.inject(mav.global_position_int_encode(2**32 - 1, 599_000_000, 107_000_000, 0, 0, 0, 300, 0,
                                                        0).pack(mav))
        sent = 0
        while not rig.daemon_said("mission complete") and sent < 3000:
            lat, lon = frame.enu2geodetic(rng.uniform(1000, 3000), rng.uniform(1000, 3000))
            t_ms = int(rig.gcs.t_s * 1000) + rng.randrange(0, 200)       # plausible times, impossible places
            rig.proxy.inject(mav.global_position_int_encode(t_ms, int(lat * 1e7), int(lon * 1e7), 0, 0, 300, 0, 0,
                                                            9000).pack(mav))
            sent += 1
            rig.gcs.pump(0.02)
        assert rig.wait_daemon_said("mission complete", 60), rig.daemon.output()[-3000:]
        s = rig.finish()
        assert s["arrived"] and not s["grounded"], s
        assert sent > 300
    finally:
        rig.close()
    out = rig.daemon.output()
    assert "Traceback" not in out and "failsafe" not in out, out[-3000:]
    counted = _counted(out)
    assert counted["time_boot_ms:implausible-jump"] == 1, counted
    # each spoofed fix refused: too far from the last, or not newer than it
    refused = counted["GLOBAL_POSITION_INT:implausible-jump"] + counted.get("GLOBAL_POSITION_INT:duplicate", 0)
    assert refused >= 0.95 * sent, (sent, counted)


MISSION_RUN = ALONE.replace('goal_m = [0.0, 450.0]', 'waypoints_m = [[0.0, -150.0], [0.0, 150.0]]\ngoal_m = [0.0, 450.0]')


def test_a_daemon_restarted_mid_mission_picks_it_up_ahead_and_never_turns_back(tmp_path):
    """Issue 12: a daemon restarted mid-mission sailed it again from waypoint 1 and turned
    back to a waypoint already passed. Killed (SIGKILL) on the second leg, about 90 m past the
    first waypoint, and started again: it picks the mission up at waypoint 2, and she never heads
    south. (This test found that a scenario mission's first leg started at the grid's origin.)"""
    assert MISSION_RUN != ALONE
    rig = Rig(tmp_path, MISSION_RUN, speedup=20.0)
    try:
        # 30 s past the first waypoint (-150 m), some 90 m on at 3 m/s: kill it and start another.
        # (It was "140 s after the SITL started", which left her only 45-65 m past it, depending
        # on how fast the two processes came up at x20, and the nearest-leg rule rightly keeps
        # the first leg within the safe distance, 50 m, of it.)
        assert rig.wait_daemon_said("waypoint 1 of 3 reached", 60), rig.daemon.output()[-3000:]
        t_wp1 = rig.gcs.t_s
        assert rig.gcs.wait_for(lambda: rig.gcs.t_s > t_wp1 + 30.0, 60)
        rig.daemon.p.kill()
        rig.daemon.p.wait()
        first_log = rig.daemon.output()
        rig.daemon.stop()
        rig.daemon = rig.start_daemon()
        assert rig.wait_daemon_said("picking the mission up at waypoint 2 of 3", 30), rig.daemon.output()
        assert rig.wait_daemon_said("mission complete", 60), rig.daemon.output()[-3000:]
        s = rig.finish()
        assert s["arrived"] and not s["grounded"], s
        track = json.loads(rig.record.read_text())["vessels"][0]["track"]
    finally:
        rig.close()
    assert "waypoint 1 of 3 reached: on to waypoint 2" in first_log, first_log[-2000:]
    out = rig.daemon.output()
    assert "Traceback" not in out
    # under way, she never sails south: no turn back to the waypoint she had passed
    headings = [row[3] for row in track if row[0] > 20.0 and row[4] > 1.0]
    assert headings and all(abs(((h + 180.0) % 360.0) - 180.0) < 90.0 for h in headings), \
        sorted(headings, key=lambda h: -abs(((h + 180.0) % 360.0) - 180.0))[:5]


def test_a_cut_link_stops_the_boat_within_3_s_and_she_goes_on_when_it_is_back(tmp_path):
    """The link cut both ways for 15 s (simulated) mid-passage: nothing from the daemon reaches
    the boat, so the autopilot's guided timeout stops her within 3 s, and the daemon, hearing
    nothing, goes into its failsafe; when the link is back she is steered on to her goal."""
    rig = Rig(tmp_path, ALONE, speedup=20.0)
    try:
        # a minute in: the daemon has learnt how fast the SITL's clock runs (x20; an autopilot
        # runs at x1), so its 3 s are simulated seconds
        assert rig.gcs.wait_for(lambda: rig.gcs.t_s > 60.0 and rig.gcs.speed_mps > 2.5, 30), rig.daemon.output()[-3000:]
        t_cut = rig.gcs.t_s
        rig.proxy.faults.cut = True
        assert rig.gcs.wait_for(lambda: rig.gcs.t_s > t_cut + 15.0, 10)
        stopped = rig.gcs.said("guided: no setpoint", t_cut)
        assert stopped is not None and stopped - t_cut <= 3.0 + 0.5, (t_cut, rig.gcs.texts[-5:])
        assert rig.gcs.speed_mps < 0.1
        assert rig.daemon_said("failsafe: no message from the autopilot for 3 s") or \
            rig.daemon_said("failsafe: no position for 3 s"), rig.daemon.output()[-2000:]
        rig.proxy.faults.cut = False
        t_back = rig.gcs.t_s
        assert rig.gcs.wait_for(lambda: rig.gcs.said("guided: setpoints back", t_back) is not None, 10)
        assert rig.wait_daemon_said("mission complete", 60), rig.daemon.output()[-3000:]
        s = rig.finish()
        assert s["arrived"] and not s["grounded"], s
    finally:
        rig.close()
    assert "Traceback" not in rig.daemon.output()
