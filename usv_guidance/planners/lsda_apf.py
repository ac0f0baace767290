"""LSDA-APF: local static and dynamic obstacle aware artificial potential field.

Implements the Algorithm box of the paper (Sec. 3.2, Steps 1-6):

1. potentials of the candidate points around the vessel by Eq. (10), with the
   goal-weighted repulsion of Eq. (12) so the goal is the global minimum even
   when it lies next to a rock;
2. the next point is the feasible candidate that minimises Eq. (13);
3. repeat until an obstacle's range (Step 4) or a vessel's safe range (Step 5);
4. **discrimination mechanism**: when no candidate is lower than the present
   point, v_status becomes true and the vessel escapes the local minimum;
5. **COLREGS**: per Eq. (14) an encounter puts the vessel in local avoidance; the
   rules (``colregs``, ``encounters``) decide who alters, and to which side;
6. arrival at the goal ends the leg.

Static obstacles: the map is one obstacle set whose nearest point gives rho_obs,
so a wall repels like a rock (summing Eq. 12 over every occupied cell would
make long walls repel more than small rocks, an artefact of the cell size).

Escape from a local minimum (Step 4), two variants, chosen by ``escape``:

* ``virtual`` -- the paper as written: Eq. (11) adds 1/2 xi rho(v_pre, goal)^2 to
  the potential of the cell where the vessel is trapped, and the cell keeps it.
  Repeated, this fills the basin cell by cell; on a U-shaped bay it works, but it
  sails several times the shortest path.
* ``wavefront`` (default, beyond the paper) -- the trap is handed to the global
  planner: the vessel descends the grid's shortest-path distance to the goal
  (Dijkstra, computed once per goal) until the potential has dropped below
  ``escape_exit_fraction`` (0.9) of its value at the trap. Below that value the
  trap's basin cannot be re-entered by descent, so the same trap never catches
  the vessel twice. If the goal is unreachable on the grid the planner says so.

Vessels enter the potential only in local avoidance: each target in an open
encounter adds an Eq. (12)-shaped repulsion around its predicted position, with
the safe distance m as its influence radius. The rules are constraints on the
candidates: a give-way, head-on or overtaking vessel only considers headings
30-120 deg to starboard of the course it held when the encounter began, and
only those whose closest approach to every target in encounter is at least m
(if none clears, the widest-clearing one at half speed: "starboard or slow");
among those it prefers headings that stay clear of rocks until the closest
approach has passed. It then holds the chosen heading while it still clears. Once the closest
approach has passed, any heading that keeps every target beyond m will do, so
the vessel works back toward its goal until it is past and clear. A stand-on vessel keeps
course and speed, unless Rule 17 applies or the course runs into a rock.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import replace
from collections.abc import Sequence

import numpy as np

from usv_guidance.colregs import Action, EncounterType, cpa_tcpa, relative_bearing_deg
from usv_guidance.encounters import EncounterBook
from usv_guidance.fields import attractive_potential, goal_weighted_repulsive_potential, lsda_total_potential, virtual_potential
from usv_guidance.geometry import bearing_deg, velocity_en, wrap_deg_180
from usv_guidance.grid import OccupancyGrid
from usv_guidance.messages import Move, OwnShip, Target
from usv_guidance.planners import register
from usv_guidance.planners.astar import distance_field_cells
from usv_guidance.planners.base import Planner, PlannerConfig, Ring


@register("lsda-apf")
class LsdaApf(Planner):
    def __init__(self, grid: OccupancyGrid, config: PlannerConfig | None = None) -> None:
        super().__init__(grid, config)
        self.book = EncounterBook(self.config.encounters)
        self._distance_fields: dict[tuple[int, int], np.ndarray] = {}
        self.reset()

    def reset(self) -> None:
        self.book.reset()
        self._goal: tuple[float, float] | None = None
        self._virtual = np.zeros((self.grid.width, self.grid.height))
        self._escaping = False
        self._u_trap = math.inf
        self._prev_m: tuple[float, float] | None = None
        self._passed: set[str] = set()
        self._recent_cells: deque = deque(maxlen=self.config.stall_steps)
        self.restart_progress()

    def prepare(self, goals_m) -> None:
        """Build the escape's distance field of every goal now: a Dijkstra over a large chart takes
        a noticeable fraction of a second, which must not stall a control step at sea."""
        for goal in goals_m:
            cell = self.grid.world2cell(*goal)
            if self.grid.in_bounds_cell(*cell):
                self._distance_field(cell)

    # --- potentials ---------------------------------------------------------
    def static_potential(self, fx, fy, gx: float, gy: float, ring: Ring | None = None):
        """Eq. (10) without vessels at cell coordinates (fx, fy), for a goal at (gx, gy).

        With the ``ring`` the points belong to, points that lie beyond every rock's
        influence (the vessel's clearance exceeds ring radius + rho0) skip the
        obstacle-distance query.
        """
        p = self.config.fields
        rho_goal = np.hypot(np.asarray(fx) - gx, np.asarray(fy) - gy)
        if ring is not None and ring.clearance_cells > ring.radius_cells + p.rho0_cells:
            rho_obs = np.full(np.shape(rho_goal), np.inf)
        else:
            rho_obs = self.grid.obstacle_distance_cells(fx, fy, self._exact_within)
        u_att = attractive_potential(rho_goal, p.xi)
        u_rep = goal_weighted_repulsive_potential(rho_obs, rho_goal, p.rho0_cells, p.eta)
        ix = np.minimum(np.maximum(np.floor(fx).astype(int), 0), self.grid.width - 1)
        iy = np.minimum(np.maximum(np.floor(fy).astype(int), 0), self.grid.height - 1)
        return lsda_total_potential(u_att, u_rep, self._virtual[ix, iy])

    def _vessel_potential(self, ring: Ring, gx: float, gy: float, active) -> np.ndarray:
        """Eq. (12)-shaped repulsion of the vessels in encounter, at their predicted positions."""
        c = self.grid.cell_size_m
        dt = self.config.dt_s
        rho0 = self.config.encounters.safe_distance_m / c
        total = np.zeros_like(ring.fx)
        rho_goal = np.hypot(ring.fx - gx, ring.fy - gy)
        for _, geo in active:
            t = geo.target
            ve, vn = velocity_en(t.cog_deg, t.sog_mps)
            tx, ty = self.grid.world2cellf(t.east_m + ve * dt, t.north_m + vn * dt)
            rho = np.hypot(ring.fx - tx, ring.fy - ty)
            total += goal_weighted_repulsive_potential(rho, rho_goal, rho0, self.config.fields.eta)
        return total

    def _min_cpa(self, own: OwnShip, ring: Ring, speed_mps: float, targets) -> np.ndarray:
        """Closest approach to the nearest of ``targets`` (to the edge of its hull) if the own ship
        sails each candidate heading: every target and heading at once."""
        if not targets:
            return np.full(ring.fx.shape, np.inf)
        rad = np.radians(ring.headings_deg)[None, :]
        t_cog = np.radians(np.fromiter((t.cog_deg for t in targets), float, len(targets)))[:, None]
        t_sog = np.fromiter((t.sog_mps for t in targets), float, len(targets))[:, None]
        rx = np.fromiter((t.east_m for t in targets), float, len(targets))[:, None] - own.east_m
        ry = np.fromiter((t.north_m for t in targets), float, len(targets))[:, None] - own.north_m
        radius = np.fromiter((t.radius_m for t in targets), float, len(targets))[:, None]
        cpa, _ = cpa_tcpa(rx, ry, t_sog * np.sin(t_cog) - speed_mps * np.sin(rad),
                          t_sog * np.cos(t_cog) - speed_mps * np.cos(rad))
        return (cpa - radius).min(axis=0)

    def _recently_passed(self, own: OwnShip, targets: Sequence[Target], events) -> list[Target]:
        """Targets whose encounter has ended but which are still inside the Eq. (14) trigger range.

        The own ship must not turn back across their track while it works back to its
        goal; they are forgotten once the range has opened past the trigger range.
        """
        for ev in events:
            if not ev.started:
                self._passed.add(ev.other)
        out = []
        for t in targets:
            if t.target_id not in self._passed:
                continue
            rng = math.hypot(t.east_m - own.east_m, t.north_m - own.north_m)
            if rng < self.book.trigger_range_m(own.speed_mps, own.speed_mps + t.sog_mps):
                out.append(t)
            else:
                self._passed.discard(t.target_id)
        return out

    def _distance_field(self, goal_cell: tuple[int, int]) -> np.ndarray:
        field = self._distance_fields.get(goal_cell)
        if field is None:
            field = distance_field_cells(self.grid, goal_cell)
            self._distance_fields[goal_cell] = field
        return field

    def _geodesic(self, fx, fy, goal_cell) -> np.ndarray:
        field = self._distance_field(goal_cell)
        ix = np.clip(np.floor(fx).astype(int), 0, self.grid.width - 1)
        iy = np.clip(np.floor(fy).astype(int), 0, self.grid.height - 1)
        return field[ix, iy] + np.hypot(fx - (ix + 0.5), fy - (iy + 0.5))

    # --- the step -------------------------------------------------------------
    def plan(
        self,
        own: OwnShip,
        goal_m: tuple[float, float] | None,
        cruise_speed_mps: float,
        targets: Sequence[Target] = (),
    ) -> Move:
        if goal_m is None:
            return Move(own.east_m, own.north_m, own.heading_deg, 0.0, "arrived", "no goal")
        if goal_m != self._goal:  # a new leg: forget the traps of the old one
            self._goal = goal_m
            self._virtual[:] = 0.0
            self._escaping = False
            self.restart_progress()
        done = self.arrived(own, goal_m)
        goal_bearing = float(bearing_deg(goal_m[0] - own.east_m, goal_m[1] - own.north_m))
        active, events = self.book.update(own, targets, goal_bearing, cruise_speed_mps)
        if done is not None:
            return replace(done, events=tuple(events))
        try:
            if active:
                self.restart_progress()
                return self._local(own, goal_m, cruise_speed_mps, active, events)
            return self._global(own, goal_m, cruise_speed_mps, events, self._recently_passed(own, targets, events))
        finally:
            self._prev_m = (own.east_m, own.north_m)

    def _global(self, own: OwnShip, goal_m, cruise: float, events, nearby=()) -> Move:
        """Steps 2-4, 6: descend Eq. (13); on a local minimum, the discrimination mechanism.

        ``nearby`` vessels (just passed, or stand-on targets when the held course is
        blocked by rocks) constrain the choice: a candidate heading that would bring
        one of them under m is not taken, so the vessel never turns back into a ship
        it has just passed.
        """
        grid = self.grid
        gx, gy = grid.world2cellf(*goal_m)
        px, py = grid.world2cellf(own.east_m, own.north_m)
        ring = self.ring(own, goal_m, cruise)
        # the present point and the ring in one evaluation
        u_all = self.static_potential(np.append(ring.fx, px), np.append(ring.fy, py), gx, gy, ring)
        u_now, u_end = float(u_all[-1]), u_all[:-1]
        if ring.fx[-1] == gx and ring.fy[-1] == gy:
            u_end[-1] = 0.0  # Eq. (12): the goal is the global minimum
        goal_cell = grid.world2cell(*goal_m)

        if self._escaping and u_now < self.config.escape_exit_fraction * self._u_trap:
            self._escaping = False
            self.restart_progress()
        moving_on = self.progress(u_now) if not self._escaping else True
        here = grid.world2cell(own.east_m, own.north_m)
        self._recent_cells.append((min(max(here[0], 0), grid.width - 1), min(max(here[1], 0), grid.height - 1)))
        clear = None
        if nearby:
            clear = self._min_cpa(own, ring, cruise, nearby) >= self.config.encounters.safe_distance_m
        if not self._escaping:
            best = self.pick_descent(ring, u_now, u_end, own.heading_deg) if moving_on else None
            if best is not None and clear is not None and not clear[best]:
                safe = self.pick_descent(ring, u_now, u_end, own.heading_deg, mask=clear)
                if safe is None:  # every way down would cut a nearby ship's track: best clear heading
                    pool = ring.free & clear
                    if pool.any():
                        pick = int(np.argmin(np.where(pool, u_end, np.inf)))
                        return self.command(own, float(ring.headings_deg[pick]), cruise, goal_m, mode="local",
                                            reason="keeping clear of a nearby vessel", potential=u_now, events=events)
                    return self.command(own, float(ring.headings_deg[best]), 0.5 * cruise, goal_m, mode="local",
                                        reason="no heading keeps clear of a nearby vessel: slow down",
                                        potential=u_now, events=events)
                best = safe
            if best is not None:
                return self.command(own, float(ring.headings_deg[best]), cruise, goal_m, mode="global",
                                    reason="descending the potential", potential=u_now, events=events)
            # Step 4: no lower candidate (or no new low for stall_steps) -> v_status = true
            if self.config.escape == "virtual":
                return self._virtual_escape(own, goal_m, cruise, ring, u_now, u_end, gx, gy, events,
                                            circling=not moving_on)
            here = grid.world2cell(own.east_m, own.north_m)
            if not np.isfinite(self._distance_field(goal_cell)[np.clip(here[0], 0, grid.width - 1), np.clip(here[1], 0, grid.height - 1)]):
                return Move(own.east_m, own.north_m, own.heading_deg, 0.0, "stuck",
                            "local minimum and the goal is unreachable on the grid", True, u_now, tuple(events))
            self._escaping = True
            self._u_trap = min(u_now, self._u_best)
        pool = ring.free if clear is None or not (ring.free & clear).any() else ring.free & clear
        geo = np.where(pool, self._geodesic(ring.fx, ring.fy, goal_cell), np.inf)
        best = int(np.argmin(geo))
        # the centres of the own and the neighbouring cells: a way on even where every ring
        # point is cut off (a corridor narrower than the ring), since centre-to-centre moves
        # of the distance field are always free
        cx, cy, free_c = self._neighbour_centres(px, py)
        geo_c = np.where(free_c, self._distance_field(goal_cell)[np.clip(np.floor(cx).astype(int), 0, grid.width - 1),
                                                                np.clip(np.floor(cy).astype(int), 0, grid.height - 1)],
                         np.inf)
        k = int(np.argmin(geo_c))
        reason = f"escaping local minimum (U {u_now:.0f}, trap {self._u_trap:.0f})"
        if geo_c[k] < geo[best] - 0.5 or not np.isfinite(geo[best]):
            if not np.isfinite(geo_c[k]):
                return Move(own.east_m, own.north_m, own.heading_deg, 0.0, "stuck",
                            "local minimum with no free candidate", True, u_now, tuple(events))
            d_cells = math.hypot(cx[k] - px, cy[k] - py)  # >= 0.05: see _neighbour_centres
            heading = float(bearing_deg(cx[k] - px, cy[k] - py))
            return self.command(own, heading, cruise, goal_m, mode="global", reason=reason + " via cell centres",
                                discrimination=True, potential=u_now, events=events,
                                max_distance_m=max(d_cells * grid.cell_size_m, 1e-3))
        return self.command(own, float(ring.headings_deg[best]), cruise, goal_m, mode="global",
                            reason=reason, discrimination=True, potential=u_now, events=events)

    def _neighbour_centres(self, px: float, py: float):
        """Centres (cells) of the 3 x 3 block around the own cell and whether each is reachable in a straight line."""
        ix, iy = math.floor(px), math.floor(py)
        offs = np.array([(dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if dx or dy])
        cx = ix + 0.5 + offs[:, 0]
        cy = iy + 0.5 + offs[:, 1]
        own_centre_x, own_centre_y = ix + 0.5, iy + 0.5
        # from the own cell's centre every free neighbour centre is free (diagonals need both sides)
        free = self.grid.segments_free_cells(own_centre_x, own_centre_y, cx, cy)
        at_centre = math.hypot(px - own_centre_x, py - own_centre_y) < 0.05
        if not at_centre:  # first go to the own cell's centre (always free: inside the cell)
            return np.array([own_centre_x]), np.array([own_centre_y]), np.array([True])
        return cx, cy, free

    def _virtual_escape(self, own, goal_m, cruise, ring, u_now, u_end, gx, gy, events, circling=False) -> Move:
        """The paper's Step 4 as written: raise the trapped cell by Eq. (11) until a neighbour is lower.

        A vessel that circles (no new low for ``stall_steps``) was trapped in each cell of
        the circle: each of those cells gets the Eq. (11) potential once as well.
        """
        grid = self.grid
        prev = self._prev_m or (own.east_m, own.north_m)
        vx, vy = grid.world2cellf(*prev)
        rho_prev = math.hypot(vx - gx, vy - gy)
        here = grid.world2cell(own.east_m, own.north_m)
        ix, iy = np.clip(here[0], 0, grid.width - 1), np.clip(here[1], 0, grid.height - 1)
        self.restart_progress()
        bump = float(virtual_potential(max(rho_prev, 0.5), self.config.fields.xi, True))
        if circling:
            for cell in set(self._recent_cells) - {(ix, iy)}:
                self._virtual[cell] += bump
            u_end = self.static_potential(ring.fx, ring.fy, gx, gy)
        for _ in range(64):
            self._virtual[ix, iy] += bump
            u_now += bump
            best = self.pick_descent(ring, u_now, u_end, own.heading_deg)
            if best is not None:
                return self.command(own, float(ring.headings_deg[best]), cruise, goal_m, mode="global",
                                    reason="virtual potential Eq. (11) lifted the trap", discrimination=True,
                                    potential=u_now, events=events)
        return Move(own.east_m, own.north_m, own.heading_deg, 0.0, "stuck",
                    "local minimum: no free candidate", True, u_now, tuple(events))

    def _local(self, own: OwnShip, goal_m, cruise: float, active, events) -> Move:
        """Step 5: COLREGS avoidance while any encounter is open (Eq. 14 = 1)."""
        cfg = self.config
        grid = self.grid
        m = cfg.encounters.safe_distance_m
        gx, gy = grid.world2cellf(*goal_m)
        ring = self.ring(own, goal_m, cruise)
        give_way = [(e, g) for e, g in active if e.action is not Action.KEEP]
        summary = "; ".join(f"{e.type} with {e.other}: {e.action}" for e, _ in active)

        if not give_way:  # stand-on (and overtaken): keep course and speed
            enc = active[0][0]
            keep = self.command(own, enc.ref_heading_deg, enc.ref_speed_mps, goal_m, mode="local", reason=summary,
                                events=events)
            if abs(wrap_deg_180(keep.heading_deg - enc.ref_heading_deg)) < 1e-6 and keep.speed_mps > 0:
                return keep
            # the held course runs into the static map: sail on by the potential (escaping a
            # trap if need be), still keeping every target beyond m
            move = self._global(own, goal_m, cruise, events, [g.target for _, g in active])
            return replace(move, mode="local", reason=f"{summary}; course blocked by rocks: {move.reason}")

        # headings allowed by the rules: to starboard of the course of every give-way
        # encounter whose closest approach is still ahead; once it has passed, any
        # heading that keeps the target beyond m will do (returning toward the goal)
        approaching = [(e, g) for e, g in give_way if g.tcpa_s > 0]
        # Rule 17(c) forbids turning to port for a vessel on the own port side; for one on the
        # starboard side (a ship overtaking from the starboard quarter, say) a starboard turn
        # would run into her, so that encounter leaves the side free and the widest CPA decides
        bound = [e for e, g in approaching
                 if not (e.action is Action.RULE17 and 0.0 < relative_bearing_deg(
                     own.east_m, own.north_m, own.heading_deg, g.target.east_m, g.target.north_m) < 180.0)]
        rel = [wrap_deg_180(ring.headings_deg - e.ref_heading_deg) for e in bound]
        window = np.ones_like(ring.free)
        for lo in (cfg.min_alteration_deg, 0.0):
            window = np.ones_like(ring.free)
            for r in rel:
                window &= (r >= lo) & (r <= cfg.max_alteration_deg)
            if (window & ring.free).any():
                break
        if not (window & ring.free).any():
            window = np.ones_like(ring.free)

        # closest approach to every vessel in encounter if we sail each candidate heading
        speed = cruise
        min_cpa = self._min_cpa(own, ring, speed, [g.target for _, g in active])
        # a target already passed may be resuming its own course: stay clear of that too
        resuming = [replace(g.target, cog_deg=e.target_ref_cog_deg, sog_mps=e.target_ref_sog_mps)
                    for e, g in active if g.tcpa_s <= 0]
        if resuming:
            min_cpa = np.minimum(min_cpa, self._min_cpa(own, ring, speed, resuming))
        ok = ring.free & window & (min_cpa >= m)
        if ok.any():
            # an alteration must not lead into danger: the heading must stay clear of rocks
            # until the closest approach has passed (at most the look-ahead time)
            t_ahead = min(max((g.tcpa_s for _, g in active), default=0.0), cfg.encounters.lookahead_s)
            reach_cells = speed * t_ahead / grid.cell_size_m
            if reach_cells > ring.radius_cells:
                px, py = grid.world2cellf(own.east_m, own.north_m)
                hx = px + reach_cells * np.sin(np.radians(ring.headings_deg))
                hy = py + reach_cells * np.cos(np.radians(ring.headings_deg))
                long_free = grid.segments_free_cells(float(px), float(py), hx, hy)
                if (ok & long_free).any():
                    ok &= long_free

        for enc, _ in approaching:  # hold the alteration while it still clears
            h = enc.avoid_heading_deg
            if h is not None:
                same = np.abs(wrap_deg_180(ring.headings_deg - h)) < 1e-6
                if (ok & same).any():
                    return self.command(own, h, speed, goal_m, mode="local", reason=summary, events=events)
        if ok.any():
            u = self.static_potential(ring.fx, ring.fy, gx, gy, ring) + self._vessel_potential(ring, gx, gy, active)
            best = int(np.argmin(np.where(ok, u, np.inf)))
            reason = summary
        else:  # nothing clears by m: the widest-clearing allowed heading, and slow down
            pool = ring.free & window
            if not pool.any():
                pool = ring.free
            if not pool.any():
                return Move(own.east_m, own.north_m, own.heading_deg, 0.0, "blocked",
                            summary + "; no free heading", False, math.nan, tuple(events))
            best = int(np.argmax(np.where(pool, min_cpa, -np.inf)))
            if any(e.type is EncounterType.OVERTAKEN for e, _ in active):
                reason = summary + f"; no heading clears by {m:.1f} m: widest-clearing heading at full speed"
            else:  # slowing gives the target time to pass ahead ("starboard or slow")
                speed = 0.5 * cruise
                reason = summary + f"; no heading clears by {m:.1f} m: slow down"
        heading = float(ring.headings_deg[best])
        for enc, _ in approaching:
            enc.avoid_heading_deg = heading
        return self.command(own, heading, speed, goal_m, mode="local", reason=reason, events=events)
