"""Fault injection (issue 12): the SITL and the daemon as separate processes, the link between
them through a proxy of our own (tests/faults.py) that drops, duplicates, reorders, delays
and cuts, and injects frames from the autopilot's own address. Each case gets the assertion
it deserves: arrived, no grounding, separation >= the safe distance, no traceback."""

import json
import random
import time
from pathlib import Path

import pytest
from e2e import Gcs, daemon, free_port, sitl
from faults import FaultProxy, Faults
from test_e2e import fuzz_datagrams

from usv_guidance.demo import demo_scenario_path, summarize
from usv_guidance.scenario import load_scenario

pytestmark = pytest.mark.slow

SHORT_RUN = """
name = "short-run"
safe_distance_m = 50.0
collision_distance_m = 10.0
[grid]
cell_size_m = 10.0
width = 120
height = 120
origin_m = [-600.0, -600.0]
geo_origin = [59.9, 10.7]
[[vessel]]
name = "USV"
start_m = [0.0, -450.0]
goal_m = [0.0, 450.0]
speed_mps = 3.0
guidance = "mavlink"
max_turn_rate_deg_s = 20.0
max_accel_mps2 = 0.5
[[vessel]]
name = "ferry"
start_m = [10.0, 500.0]
heading_deg = 180.0
speed_mps = 4.0
guidance = "straight"
mmsi = 257000001
"""
ALONE = SHORT_RUN.split('[[vessel]]\nname = "ferry"')[0]   # the boat on her own


class Rig:
    """SITL -> proxy -> daemon, and a ground station on the SITL's own stream."""

    def __init__(self, tmp_path, scenario_text: str | None = None, faults: Faults | None = None, seed: int = 1, *,
                 scenario: Path | None = None, mission: Path | None = None, speedup: float = 10.0,
                 daemon_args: tuple[str, ...] = (), sitl_args: tuple[str, ...] = ()) -> None:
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
        self.daemon = daemon(tmp_path, [self.p_daemon], mission or self.scenario, *daemon_args)
        self.sitl = self.start_sitl()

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
    """30 % loss, 30 % duplicates, 30 % reordering and 200 ms (simulated) of delay with jitter,
    both ways: she arrives, clear of the head-on ferry, with no failsafe stop."""
    rig = Rig(tmp_path, SHORT_RUN, Faults(drop=0.3, duplicate=0.3, reorder=0.3, delay_s=0.015, jitter_s=0.01))
    try:
        assert rig.wait_daemon_said("mission complete", 90), rig.daemon.output()[-3000:]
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
    counted = out[out.index("ignored or counted: "):].splitlines()[0]
    assert "bad-data" in counted and "implausible-jump" in counted, counted   # the parser and the gates saw it


def test_an_autopilot_restart_mid_mission_is_followed_and_she_goes_on(tmp_path):
    """Issue 12: after the SITL was killed and restarted (time_boot_ms back to 0) the SITL kept
    saying "guided: no setpoint for 3 s: stopping" and "setpoints back" every 5 s for about
    100 s. Now the daemon follows the reboot, engages again (it was started with --arm) and
    sails on to the goal."""
    rig = Rig(tmp_path, ALONE, speedup=20.0)
    try:
        assert rig.gcs.wait_for(lambda: rig.gcs.speed_mps > 2.5, 30), rig.daemon.output()[-3000:]
        rig.sitl.stop()
        time.sleep(0.3)
        t_wall = time.monotonic()
        rig.gcs.t_s = 0.0                       # the ground station's view of the clock starts again too
        rig.sitl = rig.start_sitl()
        assert rig.wait_daemon_said("autopilot restarted", 20), \
            rig.daemon.output()[-3000:]
        assert rig.gcs.wait_for(lambda: rig.gcs.speed_mps > 2.5, 30), rig.gcs.texts[-10:]
        assert time.monotonic() - t_wall < 30
        assert rig.wait_daemon_said("mission complete", 60), rig.gcs.texts[-10:]
        stutter = [text for _, comp, text in rig.gcs.texts if comp == 1 and text.startswith("guided: no setpoint")]
        assert len(stutter) <= 1, stutter        # at most the one stop while it was coming up
        s = rig.finish()
        assert s["arrived"] and not s["grounded"], s
    finally:
        rig.close()
    assert "Traceback" not in rig.daemon.output()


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
    counted = out[out.index("ignored or counted: "):].splitlines()[0]
    assert "'unsigned-or-bad-signature': 1200" in counted, counted
    assert "implausible-jump" not in counted and "operator" not in out, counted
