"""The arbiter's compiled pass (``kernels.arbiter_terms``) gives every behaviour's term, the way
back included, exactly as the behaviour modules compute it: the same names in the same order,
the same float64 bits, and the same total, on the decisions of recorded passages (the paper's head-on, crossing and
overtaking, every Imazu case at model scale, random encounters with rocks at two scales). Each
situation is copied as it is decided (the encounter book goes on changing its meetings), and
every form the kernel knows must occur, latched and not, so a rule cannot drift unseen."""

import copy

import numpy as np
import pytest

from usv_guidance import kernels
from usv_guidance.behaviours import arbiter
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


def bits(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def same_terms_both_ways(s) -> dict:
    """The terms of ``s`` from the modules and from the compiled pass: the same names in the
    same order, every value and the total the same to the bit. Returns the modules' terms."""
    with kernels.use_reference(True):
        ref, ref_sum = arbiter.terms_of(s)
    fast, fast_sum = arbiter.terms_of(s)
    assert list(fast) == list(ref)
    for name, value in ref.items():
        assert np.array_equal(bits(fast[name]), bits(np.broadcast_to(value, fast[name].shape))), name
    assert np.array_equal(bits(fast_sum), bits(ref_sum))
    return ref


def test_compiled_terms_equal_the_behaviour_modules_bit_for_bit(situations):
    assert len(situations) > 1000
    forms = set()
    waited = 0
    for s in situations:
        ref = same_terms_both_ways(s)
        waited += int((ref["way back"] > 0).any())
        forms |= {(arbiter._rule_form(s, enc, i)[0], latched) for enc, i, latched in arbiter.ruled(s)}
    # every form of the kernel: crossing give-way (1), head-on (2), overtaking abaft (3) and
    # forward of the other's beam (4), stand-on bound to keep (5), with nothing to keep (6), no
    # port turn (7); the side rules latched past the closest approach too
    assert {f for f, _ in forms} == {1, 2, 3, 4, 5, 6, 7}
    assert {(1, True), (2, True), (7, True)} <= forms
    assert waited > 100, "the way back was never charged: its part of the kernel went untested"


def test_a_prediction_without_intrusion_agrees_too(situations):
    """A prediction made without a safe distance has no intrusion (``Prediction.intrusion`` None):
    the collision-risk term then has no intrusion part, on both paths."""
    from dataclasses import replace

    for s in situations[::25]:
        s = replace(s, pred=replace(s.pred, intrusion=None))
        same_terms_both_ways(s)


def test_the_decision_is_the_same_both_ways(situations):
    """``decide`` takes its picks (the cheapest, the reference, the nearest target, the
    runners-up) from the same compiled pass: the same Decision."""
    changed = 0
    for s in situations:
        with kernels.use_reference(True):
            ref = arbiter.decide(s)
        fast = arbiter.decide(s)
        assert fast == ref
        changed += int(ref.rule != "waypoint")
    assert changed > 100


def test_a_latched_rule_with_no_candidate_closing_is_left_out(situations):
    """Past the closest approach a latched side rule only scores the candidates that close the
    range again; with none, the reference drops the rule, and so does the compiled pass."""
    dropped = 0
    for s in situations:
        for enc, i, latched in arbiter.ruled(s):
            if latched and not (s.pred.tcpa_s[:, i] > 0).any():
                dropped += 1
                key = f"{arbiter.RULES[enc.type][0]}:{enc.other}"
                assert key not in arbiter.terms_of(s)[0]
                with kernels.use_reference(True):
                    assert key not in arbiter.terms_of(s)[0]
    assert dropped > 0, "no latched rule without a closing candidate: the case was never exercised"


def test_thresholds_hit_exactly_agree_too(situations):
    """The same situations moved onto the thresholds: whole-degree courses, so alterations of
    exactly 1, 5 and 30 degrees occur (Rule 8's small change, the port tolerance, a readily
    apparent alteration), the last decision a whole degree off some candidate, and stand-on
    vessels keeping under 0.1 m/s with candidates at the edges of the speed tolerance."""
    rng = np.random.default_rng(7)
    from dataclasses import replace

    from usv_guidance.behaviours.prediction import Candidates

    picked = [situations[k] for k in rng.choice(len(situations), 400, replace=False)]
    on_edge = 0
    for s in picked:
        s = copy.deepcopy(s)
        heads = np.round(s.cand.headings_deg)
        for enc, _, _ in s.encounters:
            enc.ref_heading_deg = float(rng.choice(heads) + rng.choice([-30.0, -5.0, -1.0, 0.0, 1.0, 5.0, 30.0]))
            if enc.stand_on and rng.random() < 0.5:
                enc.ref_speed_mps = 0.05
        speeds = s.cand.speeds_mps.copy()
        speeds[::3] = 0.05 + rng.choice([-0.0051, -0.005, -0.0025, 0.0, 0.0025, 0.005, 0.0051], len(speeds[::3]))
        cand = Candidates(heads, s.cand.speed_factors, speeds)
        previous = (float(rng.choice(heads) + rng.choice([-30.0, -1.0, 1.0, 30.0])), 1.0)
        s = replace(s, cand=cand, previous=previous, nominal_heading_deg=float(np.round(s.nominal_heading_deg)))
        same_terms_both_ways(s)
        on_edge += int(np.any(np.abs(np.abs(heads - previous[0]) - 1.0) == 0.0))
    assert on_edge > 50


def test_the_kernels_argmin_is_numpys():
    from usv_guidance.kernels_jit import _argmin

    rng = np.random.default_rng(6)
    for n in (1, 2, 7, 60):
        for _ in range(50):
            a = rng.choice([0.0, -0.0, 1.0, np.nan, np.inf, -np.inf], n)
            spread = rng.random(n) < 0.5
            a[spread] = rng.random(int(spread.sum()))
            assert _argmin(a) == np.argmin(a), a


def test_the_kernels_stable_order_is_numpys():
    """The way back is worked out first for the cheapest candidates in ``argsort(kind="stable")``'s
    order: ties keep their index order, NaNs come last, -0.0 ties with 0.0."""
    from usv_guidance.kernels_jit import _stable_argsort

    rng = np.random.default_rng(5)
    for n in (1, 2, 7, 60, 200):
        for _ in range(30):
            a = rng.choice([0.0, -0.0, 1.0, 2.5, np.nan, np.inf, -np.inf, 1e-300], n)
            spread = rng.random(n) < 0.5
            a[spread] = rng.random(int(spread.sum()))   # and distinct values among the ties
            assert np.array_equal(_stable_argsort(a), np.argsort(a, kind="stable")), a
