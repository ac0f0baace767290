"""Decisions at sea (issue 29's regression tests): what she does when she knows a target only
through its AIS reports and her tracker."""

import math

import pytest

from usv_guidance.eval.scales import SCALES
from usv_guidance.scenario import parse_scenario
from usv_guidance.sim.world import simulate


def _turning_towards_her(scale: str, offset_m: float, turn_range_m: float, seed: int, loss: float = 0.0):
    """The own ship sails 20 m north at her speed v; a Class B ship (a report every 30 s, in the
    channel's time) comes the other way at v, ``offset_m`` to starboard -- a passing clear of m --
    and, at ``turn_range_m``, turns towards her to meet her on her track: a turn of 25-70 deg
    that a constant-velocity picture would not see until it is too late."""
    sc = SCALES[scale]
    m, v = 0.5 * sc.nm_m, sc.own_speed_mps
    half = 10.0 * m
    # where the target turns: on her reciprocal course, at turn_range_m from the own ship
    along = math.sqrt(turn_range_m ** 2 - offset_m ** 2)      # the north-south gap at the turn
    t_turn = (2 * half - along) / (2 * v)                      # both start 10 m out
    own_n, turn_n = -half + v * t_turn, -half + v * t_turn + along
    # the meeting point (0, p) on her track, reached by both at the same time
    p = (offset_m ** 2 + turn_n ** 2 - own_n ** 2) / (2 * (turn_n - own_n))
    beyond = (offset_m - 4 * offset_m, turn_n + 4 * (p - turn_n))
    return parse_scenario({
        "name": "class-b-turns-towards-her", "dt_s": sc.dt_s, "max_time_s": 6 * half / v,
        "safe_distance_m": m, "collision_distance_m": 0.2 * m,
        "grid": {"cell_size_m": sc.cell_size_m, "width": int(3 * half / sc.cell_size_m),
                 "height": int(3 * half / sc.cell_size_m), "origin_m": [-1.5 * half, -1.5 * half]},
        "sea": {"seed": seed, "ais_class_b_fraction": 1.0, "ais_loss_fraction": loss},
        "vessel": [
            {"name": "OWN", "start_m": [0.0, -half], "goal_m": [0.0, half], "speed_mps": v, "heading_deg": 0.0,
             "max_turn_rate_deg_s": sc.max_turn_rate_deg_s, "max_accel_mps2": sc.max_accel_mps2},
            {"name": "T", "start_m": [offset_m, half], "heading_deg": 180.0, "speed_mps": v, "guidance": "straight",
             "waypoints_m": [[offset_m, turn_n]], "goal_m": list(beyond), "mmsi": 257000001},
        ]})


@pytest.mark.parametrize("scale", ["usv", "ship"])
@pytest.mark.parametrize("offset_m_per_m", [2.0, 3.3, 5.0])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_class_b_ship_turning_towards_her_is_followed_and_passed_clear(scale, offset_m_per_m, seed):
    """Issue 29: a Class B ship, passing clear, turns towards her at 8.7 m (her turn seen at
    most one 30 s interval and the channel's latency later): the tracker follows the turn from
    its next report and she keeps out of the way -- never under m, and she arrives.

    A tracker that does not follow the turn (no manoeuvre test, the reported course ignored)
    fails this at usv scale: 0.15 m on 5 of these 9 runs.

    Closer in, AIS alone cannot do it, and this test does not pretend otherwise: a turn at
    5.2 m with its next report 30 s away leaves about 18 s (at usv scale 2 of 15 such runs came
    under m, worst 11 m), and one lost report (the channel's 5 %) makes it 60 s blind, the
    turn unseen until after the meeting (4 of 15 under m, one at 5.8 m against the collision
    distance of 6 m). Seeing such a ship in time needs radar (issue 30)."""
    m = 0.5 * SCALES[scale].nm_m
    scn = _turning_towards_her(scale, offset_m_per_m * m, 8.7 * m, seed)
    result = simulate(scn)
    own = result.vessel("OWN")
    assert own.arrived and not own.collided
    assert result.min_separation_m >= m, (result.min_separation_m, m)
    target = result.vessel("T")
    turned = abs(target.track[-1][3] - 180.0)
    assert 20.0 <= turned <= 90.0, turned            # the target really turned towards her
    assert any(e["other"] == "T" and e["event"] == "start" for e in own.encounters)
