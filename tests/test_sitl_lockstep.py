"""``usv-sitl --lockstep`` (issue 12): runs that do not hang on process scheduling. The traffic
waits until a companion steers; then each position waits for the companion's setpoint."""

import time

import pytest
from e2e import SHORT_RUN, free_port, sitl
from mavhelpers import GCS, wire

from usv_guidance.link.mav import MODE_GUIDED, mavlink, mavutil


def _engage(ap, t_s):
    """Arm, GUIDED and one setpoint, as a companion does (through the autopilot's handler)."""
    ap.handle(wire(GCS.command_long_encode(1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0), GCS),
              0, t_s)
    ap.handle(wire(GCS.set_mode_encode(1, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, MODE_GUIDED), GCS), 0, t_s)
    ap.handle(wire(GCS.set_position_target_global_int_encode(int(t_s * 1000), 1, 1, 6, 0x09E7, 0, 0, 0, 3.0, 0.0, 0,
                                                            0, 0, 0, 0.0, 0.0), GCS), 0, t_s)


def test_the_traffic_waits_at_its_start_until_a_companion_steers(tmp_path):
    from sitl_bridge.cli import Sitl

    path = tmp_path / "lockstep.toml"
    path.write_text(SHORT_RUN)
    free = Sitl(path)                                  # without lockstep: the SITL's own time
    for _ in range(300):
        free.advance()
    assert free.run_time_s == free.t_s == pytest.approx(30.0)
    world = Sitl(path)
    world.traffic_waits = True
    ferry = world.traffic.ships[0]
    before = []
    for _ in range(300):                               # 30 s, nobody steering
        before += [m for _, m in world.advance()]
    assert world.run_time_s == pytest.approx(30.0)     # waiting, the SITL's own time runs
    assert (ferry.state.east_m, ferry.state.north_m) == (10.0, 500.0)
    assert not any(m.get_type() == "AIS_VESSEL" for m in before)
    _engage(world.autopilot, world.t_s)
    after = []
    for _ in range(150):                               # 15 s steered: the ferry sails and reports
        after += [m for _, m in world.advance()]
    assert ferry.state.north_m == pytest.approx(500.0 - 4.0 * 15.0, abs=0.5)
    assert any(m.get_type() == "AIS_VESSEL" for m in after)
    # --max-time-s counts the scenario's time, which began when she was steered: the 30 s the
    # companion took to engage (196 s on a busy machine, 108 s idle, in the NMEA e2e test, whose
    # 900 s run then ended 168 m short) are not taken from it
    assert world.t_s == pytest.approx(45.0) and world.run_time_s == pytest.approx(15.0)


@pytest.mark.slow
def test_lockstep_time_waits_for_each_setpoint_and_goes_on_without_them_after_the_timeout(tmp_path):
    path = tmp_path / "lockstep.toml"
    path.write_text(SHORT_RUN)
    port = free_port()
    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=1, source_component=191)
    proc = sitl(tmp_path, path, [port], speedup=50.0, extra=("--lockstep", "--lockstep-timeout-s", "1.0"))
    t_sim = [0.0]

    def pump(seconds, answer):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            m = conn.recv_match(blocking=True, timeout=0.02)
            if m is None or m.get_srcSystem() != 1 or m.get_srcComponent() != 1:
                continue
            if m.get_type() == "GLOBAL_POSITION_INT":
                t_sim[0] = m.time_boot_ms / 1000.0
                if answer:
                    conn.mav.set_position_target_global_int_send(m.time_boot_ms, 1, 1, 6, 0x09E7, 0, 0, 0, 3.0, 0.0,
                                                                 0, 0, 0, 0, 0.0, 0.0)

    try:
        deadline = time.monotonic() + 30.0               # the SITL up (its imports take a while)
        while t_sim[0] == 0.0 and time.monotonic() < deadline:
            pump(0.1, False)
        t_up = t_sim[0]
        pump(1.0, False)
        assert t_sim[0] - t_up > 10.0, (t_up, t_sim)     # nobody steers yet: time runs at x50
        conn.mav.command_long_send(1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
        conn.mav.set_mode_send(1, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, MODE_GUIDED)
        pump(2.0, True)                                  # a companion steering, answering every position
        t0 = t_sim[0]
        pump(4.0, True)
        steered = t_sim[0] - t0
        assert steered > 8.0, steered                    # answered at once, time goes on briskly
        t1 = t_sim[0]
        pump(4.0, False)                                 # the companion has gone quiet
        quiet = t_sim[0] - t1
        # one position per 1 s timeout, each 0.2 s of simulated time: 4 s of wall -> about 0.8 s
        assert 0.2 <= quiet <= 1.5, quiet
    finally:
        proc.stop()
        conn.close()
    assert "lockstep: a companion steers" in proc.output()
