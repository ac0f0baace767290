"""The arbiter on the decisions of recorded passages (the paper's head-on, crossing and
overtaking, every Imazu case at model scale, random encounters with rocks at two scales):
every rule object and branch is reached, latched and not, the total is the terms' sum in
their order, and the decision is the cheapest candidate. Each situation is copied as it is
decided (the encounter book goes on changing its meetings)."""

import copy

import numpy as np
import pytest

from usv_guidance.behaviours import arbiter
from usv_guidance.colregs import Action, EncounterType
from usv_guidance.eval.imazu import imazu_scenarios
from usv_guidance.eval.random_suite import random_scenarios
from usv_guidance.eval.scales import SCALES
from usv_guidance.planners import lsda_apf
from usv_guidance.scenario import load_scenario, parse_scenario
from usv_guidance.sim.world import simulate


def recorded_situations():
    from conftest import SCENARIOS

    scenarios = [load_scenario(SCENARIOS / f"{name}.toml") for name in ("head_on", "crossing", "overtaking")]
    scenarios += [parse_scenario(d, source=d["name"]) for d in imazu_scenarios(SCALES["model"])]
    for scale in ("usv", "ship"):
        scenarios += [parse_scenario(d, source=d["name"])
                      for d in random_scenarios(8, seed=3, obstacles=True, scale=SCALES[scale])]
    seen = []
    decide = lsda_apf.decide

    def record(s):
        seen.append(copy.deepcopy(s))
        return decide(s)

    lsda_apf.decide = record
    try:
        for scn in scenarios:
            simulate(scn)
    finally:
        lsda_apf.decide = decide
    return seen


@pytest.fixture(scope="module")
def situations():
    return recorded_situations()


pytestmark = pytest.mark.slow


def test_every_rule_and_branch_is_reached(situations):
    """Each rule object's branches: crossing give-way, head-on, overtaking abaft and forward of
    the other's beam, stand-on bound to keep, acting for a vessel on her port side; the side
    rules latched past the closest approach too, and the way back charged."""
    assert len(situations) > 1000
    seen = set()
    waited = 0
    for s in situations:
        terms, total = arbiter.terms_of(s)
        waited += int((terms["way back"] > 0).any())
        for enc, rule, i, latched in arbiter.ruled(s):
            assert enc.type in rule.governs
            branch = rule.name
            if enc.type is EncounterType.OVERTAKING:
                branch += " forward" if s.forward_of_target_beam(i) else " abaft"
            elif rule.name == "rule 17":
                branch += (" keep" if s.bound_to_keep(enc)
                           else " port side" if enc.action is not Action.KEEP and s.on_port_side_at_start(enc)
                           else " free")
            seen.add((branch, latched))
    names = {b for b, _ in seen}
    assert {"rule 14", "rule 15", "rule 13 abaft", "rule 13 forward", "rule 17 keep", "rule 17 port side"} <= names
    assert {("rule 14", True), ("rule 15", True), ("rule 17 port side", True)} <= seen
    assert waited > 100, "the way back was never charged"


def test_the_total_is_the_terms_sum_in_order_and_the_decision_its_least(situations):
    for s in situations[::7]:
        terms, total = arbiter.terms_of(s)
        assert list(terms)[:4] == ["collision risk", "grounding", "rule 8", "waypoint"]
        assert list(terms)[-1] == "way back"
        assert np.array_equal(sum(terms.values()), total)
        d = arbiter.decide(s)
        best = int(np.argmin(total))
        assert (d.heading_deg, d.speed_mps) == (float(s.cand.headings_deg[best]), float(s.cand.speeds_mps[best]))
        assert d.terms == {k: float(v[best]) for k, v in terms.items()}


def test_a_prediction_without_intrusion_is_scored_too(situations):
    """A prediction made without a safe distance has no intrusion (``Prediction.intrusion`` None):
    the collision-risk term then has no intrusion part, and is no larger."""
    from dataclasses import replace

    for s in situations[::25]:
        plain = replace(s, pred=replace(s.pred, intrusion=None))
        with_intrusion = arbiter.ALWAYS[0].cost(s)
        assert (arbiter.ALWAYS[0].cost(plain) <= with_intrusion).all()


def test_a_latched_rule_with_no_candidate_closing_is_left_out(situations):
    """Past the closest approach a latched side rule only scores the candidates that close the
    range again; with none, the rule is dropped."""
    dropped = 0
    for s in situations:
        for enc, rule, i, latched in arbiter.ruled(s):
            if latched and not (s.pred.tcpa_s[:, i] > 0).any():
                dropped += 1
                assert f"{rule.name}:{enc.other}" not in arbiter.terms_of(s)[0]
    assert dropped > 0, "no latched rule without a closing candidate: the case was never exercised"
