"""The compiled kernels and their NumPy references choose the same moves on recorded passages:
the paper's five scenarios, the trap layouts and the 22 Imazu cases. Every step of every vessel
(time, position, heading, speed, mode) and every encounter event must be equal, exactly: a
compiled path is only faster, never another decision."""

import pytest
from layouts import TRAPS

from usv_guidance import kernels
from usv_guidance.eval.imazu import imazu_scenarios
from usv_guidance.eval.scales import SCALES
from usv_guidance.scenario import load_scenario, parse_scenario
from usv_guidance.sim.world import simulate

PAPER = ["local_optimum", "head_on", "crossing", "overtaking", "static_obstacles"]


def passage(scn):
    """Every vessel's recorded steps and encounter events, the final state, and how many
    encounters were opened (local avoidance, where the kernels run, decided while they lasted)."""
    r = simulate(scn)
    opened = sum(len(v.encounters) for v in r.vessels)
    return [(v.spec.name, v.track, v.encounters, v.arrived, v.collided, v.grounded) for v in r.vessels], opened


def both_ways(scn):
    with kernels.use_reference(True):
        ref, opened = passage(scn)
    with kernels.use_reference(False):
        fast, _ = passage(scn)
    return ref, fast, opened


def scenarios():
    from conftest import SCENARIOS

    out = [(f"paper-{name}", load_scenario(SCENARIOS / f"{name}.toml")) for name in PAPER]
    out += [(f"trap-{name}", parse_scenario(make(1.0))) for name, make in TRAPS.items()]
    out += [(f"{d['name']}-model", parse_scenario(d, source=d["name"])) for d in imazu_scenarios(SCALES["model"])]
    return out


CASES = scenarios()


@pytest.mark.parametrize("scn", [s for _, s in CASES], ids=[n for n, _ in CASES])
def test_compiled_and_reference_choose_the_same_moves(scn):
    ref, fast, opened = both_ways(scn)
    assert fast == ref
    if scn.name.startswith("imazu") or scn.name in ("head_on", "crossing", "overtaking"):
        assert opened > 0, "no encounter: the kernels of local avoidance were never exercised"
