"""End to end, the static world over the wire: a ground station uploads the harbour plan to
the SITL (mission, fence and rally points), the daemon is given no file and downloads all
three, and the boat sails the harbour without grounding; with no chart and no fence, --arm
refuses in one STATUSTEXT, and --open-water sails."""

from __future__ import annotations

import json

import pytest
from e2e import ALONE, Gcs, daemon, free_port, plan_rows, sitl

from usv_guidance.demo import demo_scenario_path
from usv_guidance.link.mav import mavlink as A
from usv_guidance.mission import load_mission

pytestmark = pytest.mark.slow


def test_harbour_plan_uploaded_by_a_ground_station_keeps_her_off_the_islets(tmp_path):
    scenario = demo_scenario_path()
    plan = load_mission(scenario.with_suffix(".plan"))
    plan.rally.append((plan.home[0], plan.home[1], 0.0))       # and a rally point at home
    p_d, p_g = free_port(), free_port()
    record = tmp_path / "record.json"
    gcs = Gcs(p_g)
    # lock-stepped: nothing sails until the daemon steers, however long the upload takes
    s = sitl(tmp_path, scenario, [p_d, p_g], speedup=20.0, record=record, extra=("--lockstep",))
    d = None
    try:
        assert gcs.wait_for(lambda: gcs.position_count > 0, 20), s.output()
        for mtype, rows in plan_rows(plan).items():
            assert gcs.upload(mtype, rows) == A.MAV_MISSION_ACCEPTED, mtype
        d = daemon(tmp_path, [p_d], None, "--fence-margin-m", "20")
        assert gcs.wait_for(lambda: gcs.said("mission complete") is not None or not d.alive(), 600), d.output()
        said = [t for _, _, t in gcs.texts]
        assert any(t.startswith("mission: 3 waypoints from the autopil") for t in said), said
        assert "GROUNDED" not in said, said
        assert not any(t.startswith("no chart and no fence") for t in said)
    finally:
        if d is not None:
            d.stop()
        s.stop()
        gcs.close()
    log = d.output()
    assert "fence: 0 inclusion and 4 exclusion zones, 1 rally point" in log, log[-3000:]
    rec = json.loads(record.read_text())
    boat = next(v for v in rec["vessels"] if v["guidance"] == "mavlink")
    assert boat["grounded"] is False and len(boat["track"]) > 100


@pytest.mark.parametrize("open_water", [False, True])
def test_arm_with_no_chart_and_no_fence_refuses_unless_open_water(tmp_path, open_water):
    path = tmp_path / "alone.toml"
    path.write_text(ALONE)
    p_d, p_g = free_port(), free_port()
    gcs = Gcs(p_g)
    s = sitl(tmp_path, path, [p_d, p_g], speedup=10.0)
    d = None
    try:
        assert gcs.wait_for(lambda: gcs.position_count > 0, 20), s.output()
        # the scenario's route is the autopilot's mission; no fence, no chart
        d = daemon(tmp_path, [p_d], None, *(["--open-water"] if open_water else []))
        if open_water:
            assert gcs.wait_for(lambda: gcs.said("armed in GUIDED") is not None, 60), d.output()
            assert gcs.wait_for(lambda: gcs.speed_mps > 1.0, 30)
        else:
            assert gcs.wait_for(lambda: gcs.said("no chart and no fence") is not None, 60), d.output()
            gcs.pump(5.0)
            # the refusal, once (its first 50-character chunk; the reminder every 60 s of the
            # autopilot's time is the bare words, and on a busy machine 5 s of pumping can hold one)
            refusals = [t for _, _, t in gcs.texts if t.startswith("no chart and no fence: the planner sees no rocks: ")]
            assert len(refusals) == 1, refusals
            assert gcs.said("armed in GUIDED") is None and gcs.speed_mps < 0.05
            assert "--arm refused" in d.output()
    finally:
        if d is not None:
            d.stop()
        s.stop()
        gcs.close()
