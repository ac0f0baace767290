import math

import pytest

from usv_guidance.colregs import Action, EncounterType, classify, cpa_tcpa, planned_action, relative_bearing_deg


@pytest.mark.parametrize("own_h, tx, ty, expected", [
    (0, 0, 10, 0), (0, 10, 0, 90), (90, 0, 10, 270), (350, 0, 10, 10), (45, 10, 10, 0),
], ids=str)
def test_relative_bearing_eq3(own_h, tx, ty, expected):
    assert relative_bearing_deg(0, 0, own_h, tx, ty) == pytest.approx(expected)


# own ship at the origin heading north at 1 m/s; target position, course, speed
CASES = {
    "reciprocal dead ahead": ((0, 10, 180, 1.0), EncounterType.HEAD_ON),
    "nearly reciprocal, 10 deg off": ((1, 10, 190, 1.0), EncounterType.HEAD_ON),
    "from starboard, crossing": ((10, 10, 270, 1.0), EncounterType.CROSSING_GIVE_WAY),
    "from port, crossing": ((-10, 10, 90, 1.0), EncounterType.CROSSING_STAND_ON),
    "slower ship ahead, same course": ((0, 10, 0, 0.3), EncounterType.OVERTAKING),
    "faster ship astern": ((0, -10, 0, 2.0), EncounterType.OVERTAKEN),
    "faster ship on the starboard quarter": ((5, -10, 350, 2.0), EncounterType.OVERTAKEN),
    "crossing dead ahead at right angles": ((0, 10, 270, 1.0), EncounterType.CROSSING_GIVE_WAY),
}


@pytest.mark.parametrize("name", list(CASES), ids=list(CASES))
def test_classification(name):
    (tx, ty, cog, sog), expected = CASES[name]
    assert classify(0, 0, 0, 1.0, tx, ty, cog, sog) is expected


def test_classification_is_mirror_consistent():
    # give-way for one is stand-on for the other, head-on for both, overtaking vs overtaken
    assert classify(0, 0, 0, 1, 10, 10, 270, 1) is EncounterType.CROSSING_GIVE_WAY
    assert classify(10, 10, 270, 1, 0, 0, 0, 1) is EncounterType.CROSSING_STAND_ON
    assert classify(0, 0, 0, 2, 0, 10, 0, 1) is EncounterType.OVERTAKING
    assert classify(0, 10, 0, 1, 0, 0, 0, 2) is EncounterType.OVERTAKEN


def test_actions():
    assert planned_action(EncounterType.HEAD_ON) is Action.STARBOARD
    assert planned_action(EncounterType.CROSSING_GIVE_WAY) is Action.STARBOARD
    assert planned_action(EncounterType.OVERTAKING) is Action.STARBOARD
    assert planned_action(EncounterType.CROSSING_STAND_ON) is Action.KEEP
    assert planned_action(EncounterType.OVERTAKEN) is Action.KEEP


def test_cpa_collision_course_and_zero_relative_speed():
    cpa, tcpa = cpa_tcpa(10.0, 0.0, -1.0, 0.0)
    assert cpa == pytest.approx(0.0) and tcpa == pytest.approx(10.0)
    cpa, tcpa = cpa_tcpa(3.0, 4.0, 0.0, 0.0)  # same velocity: the present range, never inf
    assert cpa == pytest.approx(5.0) and tcpa == 0.0
    cpa, tcpa = cpa_tcpa(10.0, 2.0, 1.0, 0.0)  # opening: passed, range now
    assert tcpa < 0 and cpa == pytest.approx(math.hypot(10, 2))
