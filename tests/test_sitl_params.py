"""The SITL's parameter protocol and table (sitl_bridge.params), as a ground station uses it."""

import pytest
from mavhelpers import FRAME, GCS, wire

from sitl_bridge.autopilot import Autopilot
from sitl_bridge.params import ParamTable, rover_table
from usv_guidance.link.mav import MODE_AUTO, MODE_GUIDED, encoder, mavlink
from usv_guidance.errors import ScenarioError
from usv_guidance.kinematics import VesselLimits

A = mavlink


@pytest.fixture
def ap():
    return Autopilot(FRAME, (0.0, 0.0), 0.0, 2.0, VesselLimits(30.0, 0.5), encoder(1, 1), route_m=[(0.0, 200.0)])


def send(ap, msg, t=0.0):
    return [m for _, m in ap.handle(wire(msg, GCS), 0, t)]


def name(m):
    return m.param_id if isinstance(m.param_id, str) else m.param_id.decode()


def test_request_list_gives_the_whole_table_with_indices_and_count(ap):
    out = send(ap, GCS.param_request_list_encode(1, 1))
    assert [m.get_type() for m in out] == ["PARAM_VALUE"] * len(out)
    got = {name(m): m.param_value for m in out}
    assert {"WP_SPEED", "WP_RADIUS", "CRUISE_SPEED", "GUID_TIMEOUT", "FENCE_ENABLE", "ARMING_CHECK",
            "SYSID_THISMAV", "ATC_STR_RAT_MAX", "ATC_ACCEL_MAX"} <= set(got)
    assert sorted(m.param_index for m in out) == list(range(len(out))) and {m.param_count for m in out} == {len(out)}
    assert got["CRUISE_SPEED"] == 2.0 and got["ATC_STR_RAT_MAX"] == 30.0 and got["ATC_ACCEL_MAX"] == 0.5


def test_read_by_name_and_index_set_echoes_and_refuses_bad_values(ap):
    (m,) = send(ap, GCS.param_request_read_encode(1, 1, b"WP_RADIUS", -1))
    assert name(m) == "WP_RADIUS" and m.param_value == 2.0
    (by_index,) = send(ap, GCS.param_request_read_encode(1, 1, b"", m.param_index))
    assert name(by_index) == "WP_RADIUS"
    (echo,) = send(ap, GCS.param_set_encode(1, 1, b"WP_SPEED", 3.0, A.MAV_PARAM_TYPE_REAL32))
    assert name(echo) == "WP_SPEED" and echo.param_value == 3.0 and ap.params["WP_SPEED"] == 3.0
    (kept,) = send(ap, GCS.param_set_encode(1, 1, b"WP_SPEED", -5.0, A.MAV_PARAM_TYPE_REAL32))
    assert kept.param_value == 3.0                                  # out of range: the old value echoed
    assert send(ap, GCS.param_set_encode(1, 1, b"NO_SUCH_PARAM", 1.0, A.MAV_PARAM_TYPE_REAL32)) == []
    assert send(ap, GCS.param_request_read_encode(1, 1, b"", 999)) == []


def run(ap, seconds, dt=0.1, t=0.0):
    for _ in range(int(round(seconds / dt))):
        ap.step(t, dt)
        t += dt
    return t


def test_the_boat_uses_its_parameters(ap):
    ap.mission = ap.mission[:1] + ap.mission[2:]                    # no DO_CHANGE_SPEED in this mission
    ap.current_seq = 1
    send(ap, GCS.param_set_encode(1, 1, b"WP_SPEED", 3.0, A.MAV_PARAM_TYPE_REAL32))
    send(ap, GCS.param_set_encode(1, 1, b"ATC_ACCEL_MAX", 5.0, A.MAV_PARAM_TYPE_REAL32))
    ap.armed = True
    ap.set_mode(MODE_AUTO)
    run(ap, 10.0)
    assert ap.state.speed_mps == pytest.approx(3.0, abs=0.01)      # WP_SPEED, not the 2 m/s cruise speed
    # GUID_TIMEOUT: with 1 s, the boat stops 1 s after its last setpoint
    send(ap, GCS.param_set_encode(1, 1, b"GUID_TIMEOUT", 1.0, A.MAV_PARAM_TYPE_REAL32))
    ap.set_mode(MODE_GUIDED)
    ap._guided(90.0, 2.0, 10.0)
    run(ap, 0.8, t=10.0)
    assert ap.guided_timed_out is False
    run(ap, 0.5, t=10.8)
    assert ap.guided_timed_out is True


def test_values_persist_to_a_parm_file_and_bad_files_are_refused_by_line(tmp_path):
    path = tmp_path / "boat.parm"
    table = ParamTable(rover_table(2.0, 30.0, 0.5), path)
    assert table.set("WP_SPEED", 2.5) and table.set("FENCE_ENABLE", 1)
    again = ParamTable(rover_table(2.0, 30.0, 0.5), path)             # the next run starts with them
    assert again["WP_SPEED"] == 2.5 and again["FENCE_ENABLE"] == 1.0
    assert "WP_SPEED 2.5\n" in path.read_text()
    path.write_text("# saved by MAVProxy\nWP_SPEED 1.5\nSOMETHING_ELSE 7\nWP_RADIUS abc\n")
    with pytest.raises(ScenarioError, match=r"boat\.parm.*line 4: WP_RADIUS has no number"):
        ParamTable(rover_table(2.0, 30.0, 0.5), path)
    path.write_text("WP_SPEED 1000\n")
    with pytest.raises(ScenarioError, match="line 1: WP_SPEED = 1000 is outside"):
        ParamTable(rover_table(2.0, 30.0, 0.5), path)


def test_a_set_is_announced_on_every_link_and_a_read_answered_on_its_own(ap):
    """As ArduPilot's GCS::send_parameter_value: a companion on another link hears a ground
    station's ``param set`` (the daemon follows WP_RADIUS that way)."""
    out = ap.handle(wire(GCS.param_set_encode(1, 1, b"WP_RADIUS", 6.0, A.MAV_PARAM_TYPE_REAL32), GCS), 1, 0.0)
    assert [(link, name(m), m.param_value) for link, m in out] == [(None, "WP_RADIUS", 6.0)]
    out = ap.handle(wire(GCS.param_request_read_encode(1, 1, b"WP_RADIUS", -1), GCS), 1, 0.0)
    assert [(link, name(m)) for link, m in out] == [(1, "WP_RADIUS")]
