import pytest

from usv_guidance.colregs import Action, EncounterType
from usv_guidance.encounters import EncounterBook, EncounterParams
from usv_guidance.messages import OwnShip, Target


def book(m=3.0, t=3.0):
    return EncounterBook(EncounterParams(safe_distance_m=m, lookahead_s=t, rule17_tcpa_s=2.0))


def test_eq14_trigger_range_and_risk():
    b = book()
    own = OwnShip(0, 0, 0, 1.0)
    # on a collision course but beyond m + v*t (3 + 2*3 = 9 m with closing 2 m/s): global
    active, events = b.update(own, [Target("T", 0, 12, 180, 1.0)])
    assert active == [] and events == []
    active, events = b.update(own, [Target("T", 0, 8.5, 180, 1.0)])
    assert [e.type for e in events] == ["head-on"] and active[0][0].action is Action.STARBOARD
    # no risk (passes 6 m abeam): never an encounter, however close
    b2 = book()
    assert b2.update(own, [Target("T", 6, 4, 180, 1.0)]) == ([], [])


def test_release_when_range_opens_past_m_and_clear_to_resume():
    b = book()
    b.update(OwnShip(0, 0, 0, 1.0), [Target("T", 0, 8, 180, 1.0)])
    # passed port to port, 4 m apart and opening, resuming north is clear
    active, events = b.update(OwnShip(2, 5, 0, 1.0, 3.0), [Target("T", -2, 3, 180, 1.0)], 0.0, 1.0)
    assert active == [] and len(events) == 1 and not events[0].started


def test_not_released_while_resuming_would_cut_the_targets_track():
    b = book()
    b.update(OwnShip(0, 0, 0, 2.0), [Target("T", 0, 6, 0, 0.5)])  # overtaking
    # now 4 m to starboard of the target and level with it, opening slowly; the goal lies
    # across the target's bow: resuming toward it would bring the target under m
    active, events = b.update(OwnShip(4, 6, 30, 2.0, 2.0), [Target("T", 0, 7, 0, 0.5)], 300.0, 2.0)
    assert active and active[0][0].type is EncounterType.OVERTAKING


def test_stand_on_escalates_to_rule17_when_close_and_give_way_does_not_act():
    b = book()
    own = OwnShip(0, 0, 0, 1.0)
    active, _ = b.update(own, [Target("T", -4, 4, 90, 1.0)])   # from port, collision at (0, 4): stand on
    assert active[0][0].action is Action.KEEP
    # 2.5 s later nobody has acted and the collision is 1.5 s away: Rule 17
    active, events = b.update(OwnShip(0, 2.5, 0, 1.0, 2.5), [Target("T", -1.5, 4, 90, 1.0)])
    assert active[0][0].action is Action.RULE17
    assert events[-1].action == str(Action.RULE17)


def test_lost_target_ends_the_encounter():
    b = book()
    b.update(OwnShip(0, 0, 0, 1.0), [Target("T", 0, 8, 180, 1.0)])
    active, events = b.update(OwnShip(0, 1, 0, 1.0, 1.0), [])
    assert active == [] and events[0].action == "target lost"


def test_params_validated():
    with pytest.raises(ValueError):
        EncounterParams(safe_distance_m=0)
