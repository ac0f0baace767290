"""The daemon's small pure parts: the watchers (failsafe, stopped, back-out, link delay), the
own fix, the pacing and the mission's progress -- and a daemon made of them."""

from collections import Counter

from usv_guidance.daemon.core import GuidanceDaemon
from usv_guidance.daemon.inbound import OwnFix as Fix
from usv_guidance.daemon.own_fix import OwnFix
from usv_guidance.daemon.progress import Pace, Progress
from usv_guidance.daemon.watchers import BackOut, Delay, Failsafe, Stopped


def test_the_failsafe_stops_her_says_it_once_and_says_when_it_is_over():
    f = Failsafe(3.0)
    assert f.observe(1.0, 0.5) == (False, [])
    stop, texts = f.observe(3.5, 0.5)
    assert stop and texts == [("failsafe: no position for 3 s: stopping", "critical")]
    assert f.observe(4.5, 0.5) == (True, [])                    # said once
    assert f.observe(0.2, 0.2) == (False, [("position back: resuming", "info")])
    stop, texts = f.observe(0.2, 9.0)
    assert stop and texts[0][0] == "failsafe: no message from the autopilot for 3 s: stopping"


def test_a_stop_is_said_after_the_warning_time_and_a_hold_is_no_stop():
    counters = Counter()
    s = Stopped(60.0, counters)
    assert s.observe(0.0, 0.0, "blocked", "no free move") == []
    assert s.observe(59.0, 0.0, "blocked", "no free move") == []
    assert s.observe(61.0, 0.0, "blocked", "no free move") == [("planner: stopped for 61 s (blocked: no free move)",
                                                               "warning")]
    assert s.observe(90.0, 0.0, "blocked", "no free move") == [] and counters["planner-stopped"] == 1
    assert s.observe(95.0, 1.0, "global", "") == [("planner: under way again after 95 s stopped", "info")]
    assert Stopped(1.0, counters).observe(5.0, 0.0, "hold", "holding") == []


def test_backing_out_is_said_when_it_begins_and_when_she_is_out():
    counters = Counter()
    b = BackOut(counters)
    assert b.observe(True, "inside the rocks' margin: backing out ...") == [
        ("inside the rocks' margin: backing out ...", "warning")]
    assert b.observe(True, "inside the rocks' margin: backing out ...") == []
    assert b.observe(False, "") == [("out of the rocks' margin: sailing on", "info")]
    assert counters["inside-margin"] == 1


def test_the_link_delay_slows_her_then_holds_her_and_each_change_is_said_once():
    d = Delay(2.5)
    assert d.factor(1.0) == (1.0, [])
    factor, texts = d.factor(5.0)
    assert 0.0 < factor < 1.0 and texts[0][0].startswith("link delay 5.0 s over 2.5 s: slowing to")
    assert d.factor(5.0)[1] == []
    assert d.factor(6.0) == (0.0, [("link delay 6.0 s, over twice 2.5 s: holding", "critical")])
    assert d.factor(0.5) == (1.0, [("link delay back to 0.5 s: full speed", "info")])


def fix(ms, lat=38.9, lon=-76.4, heading=None, cog=90.0):
    return Fix(ms, lat, lon, heading, 1.0, cog)


def test_the_own_fix_refuses_an_old_fix_and_a_jump_and_takes_the_heading():
    own = OwnFix(2.0)
    assert own.on_fix(fix(1000), 1.0) == "ok" and own.heading_deg == 90.0 and own.fresh
    assert own.on_fix(fix(1000), 1.0) == "duplicate"
    assert own.on_fix(fix(2000, lat=39.9), 2.0) == "jump" and own.fix.time_boot_ms == 1000   # 111 km in 1 s
    assert own.on_fix(fix(3000, heading=45.0), 3.0) == "ok" and own.heading_deg == 45.0
    own.reset()
    assert own.fix is None


def test_the_pace_beats_every_second_and_steers_once_a_period_or_on_a_fresh_fix():
    p = Pace(2.0)
    assert p.heartbeat_due(0.0) and not p.heartbeat_due(0.5) and p.heartbeat_due(1.0)
    assert p.control_due(10.0, False) and not p.control_due(10.05, True)
    assert p.control_due(10.11, True) and not p.control_due(10.3, False) and p.control_due(10.62, False)


def test_progress_tells_the_autopilot_the_item_she_sails_for():
    pr = Progress()
    pr.started(0)
    assert pr.item_to_tell(0, 3, [1, 2, 3]) is None
    assert pr.item_to_tell(1, 3, [1, 2, 3]) == 2
    assert pr.item_to_tell(1, 3, None) is None
    pr.retell = True
    assert pr.item_to_tell(1, 3, [1, 2, 3]) == 2 and not pr.retell
    assert pr.latency_changed(0.5) and not pr.latency_changed(0.52) and pr.latency_changed(0.6)


def test_the_daemon_is_made_of_at_most_15_parts_and_a_handler_per_message_type():
    d = GuidanceDaemon()
    assert len(vars(d)) <= 15, sorted(vars(d))
    assert set(GuidanceDaemon._HANDLERS) >= {"GLOBAL_POSITION_INT", "AIS_VESSEL", "MISSION_COUNT", "MISSION_ITEM_INT",
                                              "MISSION_ACK", "PARAM_VALUE", "TIMESYNC", "MISSION_CURRENT"}
    assert all(callable(h) for h in GuidanceDaemon._HANDLERS.values())
