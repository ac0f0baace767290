"""The compiled kernels and the same source run as Python (``NUMBA_DISABLE_JIT=1``) choose
the same moves on recorded passages: the paper's five scenarios, the trap layouts and the 22
Imazu cases at model scale. Every step of every vessel (time,
position, heading, speed, mode) and every encounter event must be equal: numba only makes
a loop faster, never another decision.

The uncompiled run takes ranges with Python's ``math.hypot``, which may differ from the C
library's in the last bit (``test_kernels.agree``); on these passages no decision turns on
that bit, and this test says so if one ever does."""

import hashlib
import json
import os
import subprocess
import sys

import pytest

from usv_guidance.eval.imazu import imazu_scenarios
from usv_guidance.eval.scales import SCALES
from usv_guidance.scenario import load_scenario, parse_scenario
from usv_guidance.sim.world import simulate

pytestmark = pytest.mark.slow

PAPER = ["local_optimum", "head_on", "crossing", "overtaking", "static_obstacles"]

# the child: simulate the named passages and print one fingerprint per passage
CHILD = r"""
import sys
from test_kernels_uncompiled import cases, fingerprint
wanted = set(sys.argv[1:])
for name, scn in cases():
    if name in wanted:
        print(name, fingerprint(scn), flush=True)
"""


def fingerprint(scn) -> str:
    """Every vessel's recorded steps and encounter events and the final state, hashed, and how
    many encounters were opened (local avoidance, where most kernels run)."""
    r = simulate(scn)
    text = json.dumps(r.to_json(), sort_keys=True, default=str)
    opened = sum(len(v.encounters) for v in r.vessels)
    return f"{hashlib.sha256(text.encode()).hexdigest()[:20]}:{opened}"


def cases():
    from conftest import SCENARIOS

    from layouts import TRAPS

    out = [(f"paper-{name}", load_scenario(SCENARIOS / f"{name}.toml")) for name in PAPER]
    out += [(f"trap-{name}", parse_scenario(make(1.0))) for name, make in TRAPS.items()]
    out += [(f"{d['name']}-model", parse_scenario(d, source=d["name"])) for d in imazu_scenarios(SCALES["model"])]
    return out


def test_compiled_and_uncompiled_choose_the_same_moves():
    here = os.path.dirname(os.path.abspath(__file__))
    compiled = {name: fingerprint(scn) for name, scn in cases()}
    env = dict(os.environ, NUMBA_DISABLE_JIT="1", PYTHONPATH=os.pathsep.join([here, os.environ.get("PYTHONPATH", "")]))
    out = subprocess.run([sys.executable, "-c", CHILD, *compiled], env=env, capture_output=True, text=True,
                         timeout=1500, cwd=here)
    assert out.returncode == 0, out.stderr[-2000:]
    uncompiled = dict(line.split(" ", 1) for line in out.stdout.splitlines())
    assert uncompiled == compiled
    opened = {name: int(fp.split(":")[1]) for name, fp in compiled.items()}
    assert all(opened[n] > 0 for n in opened if n.startswith("imazu") or n in
               ("paper-head_on", "paper-crossing", "paper-overtaking")), opened
