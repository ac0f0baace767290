"""Classic artificial potential field (Khatib 1986), the paper's Eq. (4)-(9) only.

The baseline of Figs. 9a, 11a, 13a and 15a: attraction Eq. (4), repulsion Eq. (6)
from the nearest static obstacle and from every other vessel's present position
(within rho0), steepest descent over the same candidate ring as LSDA-APF. There
is no escape and no COLREGS: where no candidate is lower than the present point
the vessel stops and reports ``stuck``, with the resultant force of Eq. (9);
so it does when it circles in a basin without reaching a new low (``stall_s``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from usv_guidance.fields import (
    attractive_force,
    attractive_potential,
    classic_total_force,
    classic_total_potential,
    repulsive_force,
    repulsive_potential,
)
from usv_guidance.messages import Move, OwnShip, Target
from usv_guidance.planners import register
from usv_guidance.planners.base import Planner


@register("apf")
class ClassicApf(Planner):
    def reset(self) -> None:
        self._goal = None
        self.restart_progress()

    def _vessels_cells(self, targets: Sequence[Target]) -> tuple[np.ndarray, np.ndarray]:
        if not targets:
            return np.empty(0), np.empty(0)
        tx, ty = self.grid.world2cellf([t.east_m for t in targets], [t.north_m for t in targets])
        return np.atleast_1d(tx), np.atleast_1d(ty)

    def potential(self, fx, fy, gx: float, gy: float, vx: np.ndarray, vy: np.ndarray):
        p = self.config.fields
        fx = np.asarray(fx, dtype=float)
        fy = np.asarray(fy, dtype=float)
        u_att = attractive_potential(np.hypot(fx - gx, fy - gy), p.xi)
        u_rep = repulsive_potential(self.grid.obstacle_distance_cells(fx, fy, self._exact_within), p.rho0_cells, p.eta)
        for x, y in zip(vx, vy):
            u_rep = u_rep + repulsive_potential(np.hypot(fx - x, fy - y), p.rho0_cells, p.eta)
        return classic_total_potential(u_rep, u_att)

    def force(self, fx: float, fy: float, gx: float, gy: float, vx, vy) -> np.ndarray:
        """Resultant force of Eq. (9) at a point (cells), for diagnostics."""
        p = self.config.fields
        ox, oy = self.grid.nearest_obstacle_point_cells(fx, fy)
        f = attractive_force([gx - fx, gy - fy], p.xi)
        reps = [[fx - float(ox), fy - float(oy)]] if np.isfinite(ox) else []
        reps += [[fx - x, fy - y] for x, y in zip(vx, vy)]
        if reps:
            f = classic_total_force(repulsive_force(np.array(reps), p.rho0_cells, p.eta).sum(axis=0), f)
        return f

    def plan(
        self,
        own: OwnShip,
        goal_m: tuple[float, float] | None,
        cruise_speed_mps: float,
        targets: Sequence[Target] = (),
    ) -> Move:
        if goal_m is None:
            return Move(own.east_m, own.north_m, own.heading_deg, 0.0, "arrived", "no goal")
        done = self.arrived(own, goal_m)
        if done is not None:
            return done
        grid = self.grid
        gx, gy = grid.world2cellf(*goal_m)
        px, py = grid.world2cellf(own.east_m, own.north_m)
        vx, vy = self._vessels_cells(targets)
        ring = self.ring(own, goal_m, cruise_speed_mps)
        u_now = float(self.potential(px, py, gx, gy, vx, vy))
        u_end = self.potential(ring.fx, ring.fy, gx, gy, vx, vy)
        if goal_m != getattr(self, "_goal", None):
            self._goal = goal_m
            self.restart_progress()
        moving_on = self.progress(u_now, self.stall_steps(cruise_speed_mps))
        best = self.pick_descent(ring, u_now, u_end, own.heading_deg) if moving_on else None
        if best is None:
            f = self.force(float(px), float(py), float(gx), float(gy), vx, vy)
            return Move(own.east_m, own.north_m, own.heading_deg, 0.0, "stuck",
                        f"local minimum: no lower neighbour (|F| = {math.hypot(*f):.1f})", False, u_now)
        return self.command(own, float(ring.headings_deg[best]), cruise_speed_mps, goal_m, mode="global",
                            reason="descending the potential", potential=u_now)
