"""The demo's reading of a SITL record (demo.summarize)."""

from usv_guidance.demo import summarize


def _record(track):
    return {"vessels": [{"route_m": [[0.0, 1000.0]], "start_m": [0.0, 0.0], "track": track}],
            "received_texts": [[100.0, 191, "mission complete: holding"]], "safe_distance_m": 50.0,
            "t_end_s": track[-1][0], "guided_setpoints": 10}


def test_arrived_is_judged_where_she_was_when_the_mission_completed_not_where_her_way_carried_her():
    """A ship stops her engine at the last waypoint and carries her way 60 m past it: she arrived
    (the end of her track is said apart); a boat that was 40 m off when it was said did not."""
    ship = _record([[90.0, 0.0, 940.0], [100.0, 0.0, 990.0], [130.0, 0.0, 1060.0]])
    s = summarize(ship, arrive_m=25.0)
    assert s["arrived"] and s["distance_to_goal_m"] == 60.0
    short = _record([[90.0, 0.0, 900.0], [100.0, 0.0, 960.0], [130.0, 0.0, 1000.0]])
    assert not summarize(short, arrive_m=25.0)["arrived"]
    assert summarize(short, arrive_m=50.0)["arrived"]        # a ship-scale grid's acceptance
