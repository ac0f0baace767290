import math

import pytest

from usv_guidance.errors import ScenarioError
from usv_guidance.scenario import KNOT_MPS, load_scenario

GOOD = """
name = "ok"
[grid]
width = 20
height = 20
obstacles = [[11, 12]]
[[vessel]]
name = "USV1"
start_m = [0.5, 0.5]
goal_m = [19.5, 19.5]
speed_kn = 2.0
"""


def write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_good_file_and_defaults(tmp_path):
    s = load_scenario(write(tmp_path, GOOD))
    assert (s.dt_s, s.max_time_s, s.safe_distance_m, s.collision_distance_m) == (1.0, 600.0, 3.0, 0.5)
    v = s.vessels[0]
    assert v.speed_mps == pytest.approx(2 * KNOT_MPS)
    assert v.heading_deg == pytest.approx(45.0)          # toward the goal
    assert v.guidance == "lsda-apf"
    assert s.grid.build().occupied[11, 12]


BAD = [
    (("speed_kn = 2.0", "speed_kn = 2.0\nspeed_knots = 3"), "vessel[0].speed_knots", "unknown key"),
    (("name = \"ok\"", "name = \"ok\"\nmax_tme_s = 3"), "max_tme_s", "unknown key"),
    (("obstacles = [[11, 12]]", "obstacles = [[0, 0]]"), "vessel[0].start_m", "inside an obstacle"),
    (("goal_m = [19.5, 19.5]", "goal_m = [25.0, 19.5]"), "vessel[0].goal_m", "outside the grid"),
    (("obstacles = [[11, 12]]", "obstacles = [[11, 12], [19, 19]]"), "vessel[0].goal_m", "inside an obstacle"),
    (("obstacles = [[11, 12]]", "obstacles = [[20, 1]]"), "grid.obstacles[0]", "outside the 20 x 20 grid"),
    (("width = 20", "width = 0"), "grid.width", "at least 1"),
    (("speed_kn = 2.0", "speed_kn = -1"), "vessel[0].speed_kn", "positive"),
    (("speed_kn = 2.0", "speed_kn = 2.0\nspeed_mps = 1.0"), "vessel[0].speed_kn", "not both"),
    (("speed_kn = 2.0", "speed_kn = nan"), "vessel[0].speed_kn", "finite"),
    (("speed_kn = 2.0", "speed_kn = 2.0\nguidance = \"rrt\""), "vessel[0].guidance", "must be one of"),
    (("goal_m = [19.5, 19.5]\n", ""), "vessel[0].goal_m", "required"),
    (("start_m = [0.5, 0.5]", "start_m = [0.5]"), "vessel[0].start_m", "pair of numbers"),
    (("name = \"ok\"", "name = \"ok\"\nsafe_distance_m = 0.4"), "collision_distance_m", "smaller than"),
    (("speed_kn = 2.0", "speed_kn = 2.0\nmmsi = 1234567890"), "vessel[0].mmsi", "9 digits"),
]


@pytest.mark.parametrize("edit, field, words", BAD, ids=[f"{f}:{w}" for _, f, w in BAD])
def test_bad_files_name_the_field(tmp_path, edit, field, words):
    old, new = edit
    assert old in GOOD
    p = write(tmp_path, GOOD.replace(old, new, 1))
    with pytest.raises(ScenarioError) as err:
        load_scenario(p)
    msg = str(err.value)
    assert msg.startswith(f"{p}: {field}: "), msg
    assert words in msg
    assert "\n" not in msg


def test_bad_toml_and_missing_file(tmp_path):
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(write(tmp_path, "name = [unclosed"))
    with pytest.raises(ScenarioError, match="file not found"):
        load_scenario(tmp_path / "nope.toml")
    with pytest.raises(ScenarioError, match="vessel: at least one"):
        load_scenario(write(tmp_path, "[grid]\nwidth = 3\nheight = 3\n"))


def test_straight_vessel_may_start_off_grid_without_goal(tmp_path):
    text = GOOD + '\n[[vessel]]\nname = "ship"\nstart_m = [-50.0, 10.0]\nheading_deg = 90.0\nspeed_mps = 2.0\n' \
                  'guidance = "straight"\n'
    s = load_scenario(write(tmp_path, text))
    assert s.vessels[1].goal_m is None and math.isclose(s.vessels[1].heading_deg, 90.0)


def test_shipped_scenarios_all_load(scenarios_dir):
    files = sorted(scenarios_dir.glob("*.toml"))
    assert len(files) >= 5
    for f in files:
        assert load_scenario(f).vessels


NO_GOAL = """
name = "mission-by-mavlink"
[grid]
cell_size_m = 10.0
width = 100
height = 100
origin_m = [-500.0, -500.0]
geo_origin = [59.9, 10.7]
[[vessel]]
name = "USV"
start_m = [0.0, 0.0]
speed_mps = 2.0
guidance = "mavlink"
"""


def test_a_mavlink_boat_needs_no_goal_its_mission_comes_over_mavlink(tmp_path):
    from sitl_bridge.cli import Sitl
    from usv_guidance.daemon.config import ConfigError, mission_from_scenario
    from usv_guidance.sim.world import simulate

    path = tmp_path / "no_goal.toml"
    path.write_text(NO_GOAL)
    sitl = Sitl(path)                                  # the SITL waits for a mission upload
    assert len(sitl.autopilot.mission) == 1            # home only
    with pytest.raises(ScenarioError, match="has no goal_m: its mission comes over MAVLink"):
        simulate(load_scenario(path))
    with pytest.raises(ConfigError, match="no mission to sail"):
        mission_from_scenario(path)


def test_the_sitl_boat_and_the_daemon_share_one_hull_by_default(tmp_path):
    """The daemon plans with ``SMALL_BOAT`` and a SITL boat with no limits of its own sails
    with it; the simulator's vessels keep the paper's ``MODEL_BOAT``. The SITL's parameter
    table then tells a ground station the turn rate the daemon assumes."""
    from sitl_bridge.cli import Sitl
    from usv_guidance.daemon.core import DaemonConfig
    from usv_guidance.kinematics import MODEL_BOAT, SMALL_BOAT

    assert SMALL_BOAT != MODEL_BOAT
    assert DaemonConfig().planner.limits == SMALL_BOAT
    path = write(tmp_path, NO_GOAL)
    boat = load_scenario(path).vessels[0]
    assert (boat.max_turn_rate_deg_s, boat.max_accel_mps2) == (SMALL_BOAT.max_turn_rate_deg_s, SMALL_BOAT.max_accel_mps2)
    assert Sitl(path).autopilot.params["ATC_STR_RAT_MAX"] == SMALL_BOAT.max_turn_rate_deg_s
    sim = load_scenario(write(tmp_path, GOOD, "g.toml")).vessels[0]
    assert (sim.max_turn_rate_deg_s, sim.max_accel_mps2) == (MODEL_BOAT.max_turn_rate_deg_s, MODEL_BOAT.max_accel_mps2)
