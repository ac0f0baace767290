"""Collision risk: keep the predicted closest approach to every nearby target at least m, in
an encounter or not.

* Collision risk, per target: ``W_RISK * w * max(0, 1 - CPA / (risk m))^2 * u``, where
  u = 1 / (1 + TCPA / horizon) makes a near approach soon worse than one later, and
  ``SafetyMargins.risk`` (1.25) asks for a quarter of m to spare so that small errors of the
  straight-line prediction do not bring the vessel under m. Within ``SafetyMargins.clear_cpa``
  (1.1) x m, where the encounter book would not yet call a meeting clear, the approach also
  costs ``W_NEAR * u`` x how far into that band it reaches (``W_NEAR`` at m): the
  prediction is not the world (its turns and speed changes are smoother than a step's, the
  targets may not hold on), and a plan that passes just over m to save a little of the way
  comes out under it. A closest approach under m
  adds ``W_UNDER * u``, more than any rule term can weigh (the safe distance comes before
  the side to pass on), and one under a third of m ``W_COLLISION * u`` on top. Under m the
  depth counts too, undiscounted: ``W_DEPTH * (1 - CPA / m)``. When every manoeuvre
  passes under m (a target that closed unseen, or one that broke the rules late), the one
  that passes widest wins -- urgency alone would prefer a closer approach that comes later.
  Inside m already, the breach is now: the urgency is 1 for every candidate, so one whose
  approach goes on closing to the horizon's end is not excused for coming "later" (she
  would run on beside a ship inside m rather than open the range). Most manoeuvres' closest approach is then the present range; what tells
  them apart is how fast each opens it: the intrusion (the mean over the horizon of
  ``max(0, 1 - range / m)``) costs ``W_INTRUSION`` x it. ``w`` is 1, and 2 once Rule 17(b) says that the own
  ship alone must avoid the collision; it is 0 for the one candidate that keeps the course
  and speed of a stand-on vessel still bound to keep them (Rule 17(a)(i): the other vessel
  is to act) -- a stand-on vessel that leaves her course for any reason answers for it.
"""

from __future__ import annotations

import numpy as np

from usv_guidance.behaviours.situation import Situation
from usv_guidance.colregs import Action
from usv_guidance.kernels import collision_cost
from usv_guidance.margins import MARGINS


_MARGINS = (MARGINS.risk, MARGINS.clear_cpa)   # the kernel's multiples of m


class CollisionRisk:
    name = "collision risk"
    W_RISK = 100.0
    W_UNDER = 200.0
    W_NEAR = 20.0
    W_COLLISION = 500.0
    W_DEPTH = 400.0
    W_INTRUSION = 400.0

    @property
    def weights_tuple(self) -> tuple:
        """The kernel's weights: (W_RISK, W_NEAR, W_UNDER, W_COLLISION, W_DEPTH, W_INTRUSION)."""
        return (self.W_RISK, self.W_NEAR, self.W_UNDER, self.W_COLLISION, self.W_DEPTH, self.W_INTRUSION)

    @staticmethod
    def weights(s: Situation) -> np.ndarray:
        """[C, N] weight of each target's risk for each candidate."""
        w = np.ones((len(s.cand.headings_deg), len(s.targets)))
        for enc, _, i in s.encounters:
            if s.bound_to_keep(enc):   # not while giving way to a third, nor past her waypoint
                w[s.keeps(enc), i] = 0.0
            elif enc.action is Action.RULE17_MUST:
                w[:, i] = 2.0
        return w

    def cost(self, s: Situation) -> np.ndarray:
        if not s.targets:
            return np.zeros(len(s.cand.headings_deg))
        return collision_cost(s.pred.cpa_m, s.pred.tcpa_s, s.pred.range_m, self.weights(s), s.pred.intrusion,
                              s.pred.horizon_s, s.safe_distance_m, _MARGINS, self.weights_tuple)
