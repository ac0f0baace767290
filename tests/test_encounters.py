import math

import pytest

from usv_guidance.colregs import Action, EncounterType
from usv_guidance.encounters import EncounterBook, EncounterParams
from usv_guidance.kinematics import VesselLimits
from usv_guidance.messages import OwnShip, Target
from usv_guidance.timing import derive_timing


def book(m=3.0):
    return EncounterBook(EncounterParams(safe_distance_m=m))


def timing(t=3.0, may=2.5, must=1.5):
    # a 1 m/s boat, 90 deg/s: horizon and Rule 17 times given explicitly
    return derive_timing(3.0, 1.0, 90.0, ring_m=1.5, horizon_s=t, rule17_may_s=may, rule17_must_s=must)


def test_eq14_trigger_range_and_risk():
    b = book()
    own = OwnShip(0, 0, 0, 1.0)
    # on a collision course but beyond m + v*t (3 + 2*3 = 9 m with closing 2 m/s): global
    active, events = b.update(own, [Target("T", 0, 12, 180, 1.0)], timing())
    assert active == [] and events == []
    active, events = b.update(own, [Target("T", 0, 8.5, 180, 1.0)], timing())
    assert [e.type for e in events] == ["head-on"] and active[0][0].action is Action.STARBOARD
    # no risk (passes 6 m abeam): never an encounter, however close
    b2 = book()
    assert b2.update(own, [Target("T", 6, 4, 180, 1.0)], timing()) == ([], [])


def test_release_only_after_past_and_clear_has_held_for_clear_s():
    b = book()
    tm = timing()
    b.update(OwnShip(0, 0, 0, 1.0), [Target("T", 0, 8, 180, 1.0)], tm)
    # passed port to port, 4 m apart and opening, resuming north is clear: not yet for clear_s
    active, events = b.update(OwnShip(2, 5, 0, 1.0, 3.0), [Target("T", -2, 3, 180, 1.0)], tm, 0.0, 1.0)
    assert active and events == []
    t_end = 3.0 + tm.clear_s
    active, events = b.update(OwnShip(2, 6, 0, 1.0, t_end), [Target("T", -2, 2, 180, 1.0)], tm, 0.0, 1.0)
    assert active == [] and [e.kind for e in events] == ["end"]


def test_not_released_while_resuming_would_cut_the_targets_track():
    b = book()
    b.update(OwnShip(0, 0, 0, 2.0), [Target("T", 0, 6, 0, 0.5)], timing())  # overtaking
    # now 4 m to starboard of the target and level with it, opening slowly; the goal lies
    # across the target's bow: resuming toward it would bring the target under m
    active, events = b.update(OwnShip(4, 6, 30, 2.0, 2.0), [Target("T", 0, 7, 0, 0.5)], timing(), 300.0, 2.0)
    assert active and active[0][0].type is EncounterType.OVERTAKING


def test_reopened_meeting_keeps_its_class_rule_13d():
    """An overtaking vessel that turns back toward her goal does not become a crossing vessel."""
    b = book()
    tm = timing()
    b.update(OwnShip(0, 0, 0, 2.0), [Target("T", 0, 6, 0, 0.5)], tm)
    assert b.open["T"].type is EncounterType.OVERTAKING
    # past and clear: ahead and to starboard, opening; held for clear_s
    for t in (5.0, 5.0 + tm.clear_s):
        b.update(OwnShip(6, 14, 0, 2.0, t), [Target("T", 0, 8.5, 0, 0.5)], tm, 0.0, 2.0)
    assert "T" not in b.open
    # her goal now lies across the target's bow: the way back brings her under m, same meeting
    active, events = b.update(OwnShip(6, 14, 250, 2.0, 8.0), [Target("T", 0, 9, 0, 0.5)], tm, 250.0, 2.0,
                              limits=VesselLimits(90.0, 1.0))
    assert [e.kind for e in events] == ["reopen"]
    assert active[0][0].type is EncounterType.OVERTAKING and b.reopenings == 1


def test_a_bow_sweeping_across_her_during_the_turn_back_does_not_reopen():
    """Mid-turn, the straight line of the present heading passes under m; the turn itself clears.
    A closed meeting re-opens for the way back to the waypoint, not for the sweep of the bow."""
    from usv_guidance.encounters import Encounter, target_geometry

    lim = VesselLimits(30.0, 1.0)
    own, tgt = OwnShip(5, 6, 270, 1.0, 20.0), Target("T", 0, 0, 0, 1.0)
    geo = target_geometry(own, tgt)
    assert geo.cpa_m < 3.0 and geo.tcpa_s > 0          # straight on at 270 she would be under m
    for resume_deg, reopens in ((45.0, False), (250.0, True)):
        b = book()
        b.closed["T"] = (Encounter("T", EncounterType.CROSSING_GIVE_WAY, Action.STARBOARD, 0.0, 0.0, 1.0,
                                   target_ref_cog_deg=0.0, target_ref_sog_mps=1.0), 15.0)
        active, events = b.update(own, [tgt], timing(t=20.0), resume_deg, 1.0, limits=lim)
        assert ([e.kind for e in events] == ["reopen"]) is reopens, (resume_deg, events)
        assert b.reopenings == int(reopens)


def test_rule17_stages_may_when_not_acting_then_must():
    b = book()
    tm = timing(t=20.0, may=8.0, must=4.0)
    own = OwnShip(0, 0, 0, 1.0)
    active, _ = b.update(own, [Target("T", -10, 10, 90, 1.0)], tm)   # from port, collision at (0, 10): stand on
    assert active[0][0].action is Action.KEEP
    # 3 s later she holds course and speed and the collision is 7 s away: (a)(ii)
    active, events = b.update(OwnShip(0, 3, 0, 1.0, 3.0), [Target("T", -7, 10, 90, 1.0)], tm)
    assert active[0][0].action is Action.RULE17_MAY and events[-1].kind == "rule17"
    # 5.7 m apart, 4 s to go: (b), whatever she does
    active, events = b.update(OwnShip(0, 6, 0, 1.0, 6.0), [Target("T", -4, 10, 90, 1.0)], tm)
    assert active[0][0].action is Action.RULE17_MUST


def test_rule17_may_waits_while_the_give_way_vessel_acts():
    from usv_guidance.encounters import target_geometry

    b = book()
    tm = timing(t=20.0, may=8.0, must=4.0)
    b.update(OwnShip(0, 0, 0, 1.0), [Target("T", -10, 10, 90, 1.0)], tm)
    # she has turned 10 deg to starboard (acting); the CPA is still under m, 7 s to go
    own, turned = OwnShip(0, 3, 0, 1.0, 3.0), Target("T", -7, 10, 100, 1.0)
    geo = target_geometry(own, turned)
    assert geo.cpa_m < 3.0 and geo.tcpa_s < 8.0
    active, events = b.update(own, [turned], tm)
    assert active[0][0].action is Action.KEEP and events == []


def test_no_flicker_at_the_safe_distance():
    """A target whose predicted CPA hovers about m opens one encounter, not one per crossing of m."""
    b = book()
    tm = timing(t=20.0)
    starts = 0
    for k in range(40):
        cpa_side = 3.0 + (0.2 if k % 2 else -0.2)     # just over and just under m, alternately
        own = OwnShip(0, 0.5 * k, 0, 1.0, float(k))
        active, events = b.update(own, [Target("T", cpa_side, 30.0 - 0.5 * k, 180, 1.0)], tm)
        starts += sum(e.kind in ("start", "reopen") for e in events)
    assert starts == 1


def test_lost_target_ends_the_encounter():
    b = book()
    b.update(OwnShip(0, 0, 0, 1.0), [Target("T", 0, 8, 180, 1.0)], timing())
    active, events = b.update(OwnShip(0, 1, 0, 1.0, 1.0), [], timing())
    assert active == [] and events[0].action == "target lost"


def test_goal_under_a_targets_track_is_a_risk():
    """The own ship stops at her waypoint: a ship that will pass over it is an encounter."""
    b = book()
    own = OwnShip(0, 0, 0, 1.0)
    crossing_goal = Target("T", -12, 4, 90, 1.0)  # crosses (0, 4) in 12 s; we stop there in 4 s
    active, events = b.update(own, [crossing_goal], timing(t=20.0), goal_m=(0.0, 4.0))
    assert active and events[0].kind == "start"
    assert book().update(own, [crossing_goal], timing(t=20.0)) == ([], [])  # sailing on, she passes astern


def test_params_validated():
    with pytest.raises(ValueError):
        EncounterParams(safe_distance_m=0)


def test_head_on_is_not_past_while_she_is_still_forward_of_the_beam():
    """Rules 14 and 15 hold off the port turn until the other vessel is past: abaft the beam."""
    b = book()
    tm = timing()
    b.update(OwnShip(0, 0, 0, 1.0), [Target("T", 0, 8, 180, 1.0)], tm)
    # altered hard to starboard (heading 90); she is on the starboard bow, 4.1 m off and the
    # range opening -- but she is forward of the beam: turning back north is no pass yet
    for t in (3.0, 3.0 + tm.clear_s, 3.0 + 2 * tm.clear_s):
        active, events = b.update(OwnShip(4, 3, 90, 1.0, t), [Target("T", 5, -1, 180, 1.0)], tm, 0.0, 1.0)
        assert active and events == []
    # once she bears abaft the beam (and resuming is clear) the meeting ends after clear_s
    for t in (10.0, 10.0 + tm.clear_s):
        active, events = b.update(OwnShip(8, 3, 90, 1.0, t), [Target("T", 5, -3, 180, 1.0)], tm, 0.0, 1.0)
    assert active == [] and [e.kind for e in events] == ["end"]


def test_rule17b_at_the_last_moment_of_the_own_hull_not_before_and_never_for_a_boat_that_could_not():
    limits = VesselLimits(90.0, 1.0)
    tm = derive_timing(3.0, 1.0, 90.0, ring_m=1.5)
    # a ship 6.5 m astern closing at 0.55 m/s: the time thresholds are far off (tcpa ~ 12 s)
    b = book()
    own = OwnShip(0, 0, 0, 1.0)
    b.update(own, [Target("T", 0.1, -6.5, 0, 1.55)], tm, limits=limits)
    assert b.open["T"].action is Action.KEEP
    # 5.6 m astern: the best full alteration opens only ~3.7 m (< 1.25 m): she must act now
    b.update(OwnShip(0, 1, 0, 1.0, 1.0), [Target("T", 0.1, -4.6, 0, 1.55)], tm, limits=limits)
    assert b.open["T"].action is Action.RULE17_MUST
    # a boat too slow to ever open m by her own turn keeps course: the overtaker must act
    slow = book()
    slow.update(OwnShip(0, 0, 0, 0.3), [Target("T", 0.1, -5.0, 0, 1.55)], tm, limits=limits)
    slow.update(OwnShip(0, 0.3, 0, 0.3, 1.0), [Target("T", 0.1, -3.45, 0, 1.55)], tm, limits=limits)
    assert slow.open["T"].action is Action.KEEP


def test_a_meeting_met_on_the_way_back_is_kept_on_that_course():
    """Risk only on the course back to the waypoint (north): the meeting is classed from that
    course, and a stand-on vessel keeps it -- not the 60 deg she is still steering."""
    b = book()
    tm = timing(t=6.0, may=4.0, must=2.5)
    own = OwnShip(0, 0, 60, 1.0)
    active, events = b.update(own, [Target("T", -6, 6, 90, 1.0)], tm, 0.0, 1.0)
    (enc, geo), = active
    assert enc.type is EncounterType.CROSSING_STAND_ON and enc.action is Action.KEEP
    assert enc.ref_heading_deg == 0.0 and enc.ref_speed_mps == 1.0
    # met on the present course (north) with the way back elsewhere: she keeps the present one
    b2 = book()
    (enc2, _), = b2.update(OwnShip(0, 0, 0, 1.0), [Target("T", -6, 6, 90, 1.0)], tm, 45.0, 1.0)[0]
    assert enc2.ref_heading_deg == 0.0


def test_a_tracked_meeting_ends_only_on_a_report_made_since_it_was_clear():
    """Issue 29: a stand-on vessel must not resume on a stale track. Past and clear on a picture
    whose latest report was made before it became clear is not enough: she waits for a fresh
    report that shows it (the perfect world's targets, fixed_s None, end as before)."""
    b = book()
    tm = timing()
    b.update(OwnShip(0, 0, 0, 1.0), [Target("T", 0, 8, 180, 1.0, fixed_s=0.0)], tm)
    b.update(OwnShip(2, 5, 0, 1.0, 3.0), [Target("T", -2, 3, 180, 1.0, fixed_s=1.0)], tm, 0.0, 1.0)
    t_end = 3.0 + tm.clear_s
    stale = Target("T", -2, 2, 180, 1.0, fixed_s=2.0)          # her last report before it was clear (3 s)
    active, events = b.update(OwnShip(2, 6, 0, 1.0, t_end), [stale], tm, 0.0, 1.0)
    assert active and events == []
    fresh = Target("T", -2, 1.5, 180, 1.0, fixed_s=t_end + 0.5)  # a report made since: it shows her clear
    active, events = b.update(OwnShip(2, 6.5, 0, 1.0, t_end + 1.0), [fresh], tm, 0.0, 1.0)
    assert active == [] and [e.kind for e in events] == ["end"]


def test_a_second_vessel_she_stands_on_for_is_kept_by_the_course_she_already_keeps():
    """Stand-on to a crosser from port, a step later she is overtaken too, her hull yawed 1.1 deg
    off the course she keeps: one course keeps both meetings (there is none to keep for each).
    A second meeting met on a course plainly altered (10 deg) takes that course."""
    b = book()
    tm = timing(t=20.0, may=8.0, must=4.0)
    active, _ = b.update(OwnShip(0, 0, 0.0, 1.0), [Target("P", -10, 10, 90, 1.0)], tm)
    assert active[0][0].type is EncounterType.CROSSING_STAND_ON and active[0][0].ref_heading_deg == 0.0
    active, _ = b.update(OwnShip(0, 1, 358.9, 1.0, 1.0), [Target("P", -9, 10, 90, 1.0), Target("O", 0, -8, 0, 2.0)], tm)
    second = next(e for e, _ in active if e.other == "O")
    assert second.type is EncounterType.OVERTAKEN
    assert (second.ref_heading_deg, second.ref_speed_mps) == (0.0, 1.0)
    b2 = book()
    b2.update(OwnShip(0, 0, 0.0, 1.0), [Target("P", -10, 10, 90, 1.0)], tm)
    active, _ = b2.update(OwnShip(0, 1, 350.0, 1.0, 1.0), [Target("P", -9, 10, 90, 1.0), Target("O", 0, -8, 350, 2.0)], tm)
    assert next(e for e, _ in active if e.other == "O").ref_heading_deg == 350.0


@pytest.mark.parametrize("new_cog, ends", [(20.0, True), (70.0, False), (160.0, False)])
def test_a_meeting_whose_other_vessel_turned_away_for_good_is_over_passed_or_not(new_cog, ends):
    """A crosser from port (she stands on) turns 70 deg to port -- against Rule 15 -- and sails on
    north-north-east on her port bow, 8 m off, ahead of her beam and never past: no risk is left
    on either course, and the way north is clear while the other holds her new one -- the
    meeting is over (its geometry is gone), though it would not be if she went back to east.
    Turned only 20 deg, it is the same meeting and she is not yet past; turned 70 deg to
    starboard, to pass astern of her, it is the give-way vessel's lawful avoidance, seen through
    until she is past."""
    b = book()
    tm = timing(t=20.0, may=8.0, must=4.0)
    active, _ = b.update(OwnShip(0, 0, 0.0, 1.0), [Target("P", -10, 10, 90, 1.0)], tm, 0.0, 1.0)
    assert active[0][0].type is EncounterType.CROSSING_STAND_ON
    rad = math.radians(new_cog)
    kinds = []
    for t in (2.0, 3.0, 4.0):
        tgt = Target("P", -8 + (t - 2) * math.sin(rad), 10 + (t - 2) * math.cos(rad), new_cog, 1.0)
        active, events = b.update(OwnShip(0, t, 0.0, 1.0, t), [tgt], tm, 0.0, 1.0)
        kinds += [e.kind for e in events]
    assert (active == [] and kinds == ["end"]) is ends, (active, kinds)
    if ends:   # sailing on as she is, she opens nothing again (the way back was not asked of her old course)
        tgt = Target("P", -8 + 3 * math.sin(rad), 10 + 3 * math.cos(rad), new_cog, 1.0)
        assert b.update(OwnShip(0, 5.0, 0.0, 1.0, 5.0), [tgt], tm, 0.0, 1.0) == ([], [])
        assert b.reopenings == 0
