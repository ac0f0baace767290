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

Vessels enter only in local avoidance (Step 5), and not as potentials: while an
encounter is open, one decision is taken against every nearby vessel by the
behaviours of ``usv_guidance.behaviours`` -- a rule module per encounter class
(Rules 8, 13-17), collision risk and grounding over a predicted horizon, and the
wish of this global mode (the descent's heading) as the waypoint behaviour --
combined by one arbiter, a scenario search over course offsets and speed factors
(SB-MPC, Johansen et al. 2016). The encounter state machine (``encounters``) and
every time threshold (``timing``) are scale-free. Once an encounter has ended, the
global mode keeps the vessel from turning back across a ship it has just passed.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import replace
from collections.abc import Sequence

import numpy as np

from usv_guidance.behaviours.arbiter import decide
from usv_guidance.behaviours.prediction import make_candidates, predict
from usv_guidance.behaviours.situation import Situation
from usv_guidance.behaviours.steadiness import Alteration
from usv_guidance.encounters import EncounterBook
from usv_guidance.fields import virtual_potential
from usv_guidance.geometry import bearing_deg, wrap_deg_180, wrap_deg_360
from usv_guidance.grid import OccupancyGrid
from usv_guidance.kernels import headings_cpa, lsda_potential
from usv_guidance.kinematics import KinematicState, step
from usv_guidance.margins import MARGINS
from usv_guidance.messages import Move, OwnShip, Target
from usv_guidance.planners import register
from usv_guidance.planners.base import Planner, PlannerConfig, Ring
from usv_guidance.traffic import Traffic


# the reason a back-out (``LsdaApf._back_out``) starts with: the daemon says it when it begins
BACKING_OUT = "inside the rocks' margin: backing out"

# course offsets (deg, + = starboard) from the course held when the oldest open encounter began
CANDIDATE_OFFSETS_DEG = (-90, -75, -60, -45, -30, -15, 0, 15, 30, 45, 60, 75, 90, 120, 150, 180, -120, -150)


@register("lsda-apf")
class LsdaApf(Planner):
    def __init__(self, grid: OccupancyGrid, config: PlannerConfig | None = None) -> None:
        super().__init__(grid, config)
        self.book = EncounterBook(self.config.encounters)
        self._distance_fields: dict[tuple[int, int], np.ndarray] = {}
        self.reset()

    def reset(self) -> None:
        self.book.reset()
        self.last_decision = None       # the arbiter's last Decision (local mode), for a view
        self._goal: tuple[float, float] | None = None
        # Eq. (11)'s raised cells (the virtual escape): no array until a cell is raised, which the
        # default escape never does (a float per cell is 32 MB at 2000 x 2000)
        self._virtual: np.ndarray | None = None
        self._escaping = False
        self._u_trap = math.inf
        self._prev_m: tuple[float, float] | None = None
        self._recent_cells: deque = deque()   # the cells of the last stall_s, trimmed in _global
        self._decision: tuple[float, float] | None = None   # the arbiter's last (course, speed factor)
        self._alteration: Alteration | None = None   # the last course change it made (held: ``steadiness``)
        self.restart_progress()

    def prepare(self, goals_m) -> None:
        """Build the escape's distance field of every goal now: a Dijkstra over a large chart takes
        a noticeable fraction of a second, which must not stall a control step at sea."""
        for goal in goals_m:
            cell = self.grid.world2cell(*goal)
            if self.grid.in_bounds_cell(*cell):
                self._distance_field(cell)

    # --- potentials ---------------------------------------------------------
    def static_potential(self, fx, fy, gx: float, gy: float):
        """Eq. (10) without vessels at cell coordinates (fx, fy), for a goal at (gx, gy), with
        Eq. (11)'s raised cells where the virtual escape raised them. (The step's own points,
        the ring and the present point, come from ``ring(..., potential=True)`` in one pass.)"""
        p = self.config.fields
        fx = np.ascontiguousarray(fx, dtype=float)
        fy = np.ascontiguousarray(fy, dtype=float)
        nx, ny = self.grid._nearest_obstacle_cells()
        r = max(int(self._exact_within), 0)
        rocks = nx.size > 0   # a chart without rocks: an empty map, never read
        u = lsda_potential(fx, fy, gx, gy, nx, ny, self.grid._padded(r), r, rocks, p.xi, p.eta, p.rho0_cells)
        return u if self._virtual is None else u + self._raised(fx, fy)

    def _raised(self, fx, fy) -> np.ndarray:
        """Eq. (10)'s virtual term, Eq. (11), at cell coordinates (fx, fy): what the paper's escape
        has added to their cells (``_virtual`` must exist)."""
        return self._virtual[self.grid.cell_indices(fx, fy)]

    def _min_cpa(self, own: OwnShip, ring: Ring, speed_mps: float, targets) -> np.ndarray:
        """Closest approach to the nearest of ``targets`` (to the edge of its hull) if the own ship
        sails each candidate heading: every target and heading at once (``kernels.headings_cpa``)."""
        tr = Traffic.of(targets)
        return headings_cpa(ring.headings_deg, speed_mps, own.east_m, own.north_m, tr.east_m, tr.north_m, tr.cog_deg,
                            tr.sog_mps, tr.radius_m)

    def _recently_passed(self, targets: Traffic) -> list[Target]:
        """Targets whose encounter has ended but which are still inside the Eq. (14) trigger range:
        the encounter book's closed meetings (``EncounterBook.closed``, kept until the target is
        out of that reach).

        The own ship must not turn back across their track while it works back to its goal.
        The book is the one record of them: a meeting that ended while another was still open
        (a local step) is as recently passed as one that ended on a global step (usv random-1-0890:
        an overtaking that ended while she stood on for a crossing ship was forgotten, and the
        descent took her on a course 13 m from the slow ship she had overtaken).
        """
        closed = self.book.closed
        if not closed:
            return []
        return [targets[i] for i, tid in enumerate(targets.ids) if tid in closed]

    def _distance_field(self, goal_cell: tuple[int, int]) -> np.ndarray:
        field = self._distance_fields.get(goal_cell)
        if field is None:
            # numba comes in with the first field (prepare(), or a trap), not with the planner: not on every CLI start
            from usv_guidance.planners.distance_field import distance_field_cells

            field = distance_field_cells(self.grid.occupied, goal_cell)
            self._distance_fields[goal_cell] = field
        return field

    def _geodesic(self, fx, fy, goal_cell) -> np.ndarray:
        ix, iy = self.grid.cell_indices(fx, fy)
        return self._distance_field(goal_cell)[ix, iy] + np.hypot(fx - (ix + 0.5), fy - (iy + 0.5))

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
        targets = Traffic.of(targets)   # the arrays once, for the screening and the look round
        if goal_m != self._goal:  # a new leg: forget the traps of the old one
            self._goal = goal_m
            self._virtual = None
            self._escaping = False
            self.restart_progress()
        done = self.arrived(own, goal_m)
        goal_bearing = float(bearing_deg(goal_m[0] - own.east_m, goal_m[1] - own.north_m))
        timing = self.timing(cruise_speed_mps)
        active, events = self.book.update(own, targets, timing, goal_bearing, cruise_speed_mps, goal_m,
                                          self.config.limits)
        if done is not None:
            return replace(done, events=tuple(events))
        try:
            if self.grid.is_occupied(own.east_m, own.north_m):
                return self._back_out(own, goal_m, cruise_speed_mps, events)
            if active:
                return self._local(own, goal_m, cruise_speed_mps, targets, active, events)
            if self._decision is not None:   # back from avoiding traffic: the way round it was no trap
                self.restart_progress()
            self._decision = self._alteration = None
            return self._global(own, goal_m, cruise_speed_mps, events, self._recently_passed(targets))
        finally:
            self._prev_m = (own.east_m, own.north_m)

    def _global(self, own: OwnShip, goal_m, cruise: float, events, nearby=(), wish: bool = False) -> Move:
        """Steps 2-4, 6: descend Eq. (13); on a local minimum, the discrimination mechanism.

        ``nearby`` vessels (just passed, or stand-on targets when the held course is
        blocked by rocks) constrain the choice: a candidate heading that would bring
        one of them under ``SafetyMargins.risk`` x m (the local mode's risk) is not taken, so
        the vessel never turns back into a ship it has just passed.

        A ``wish`` (the local mode asking which way the descent would go) neither counts her
        progress nor declares a trap: while she keeps out of a ship's way the COLREGS layer
        steers her, and the potential she climbs doing so is no local minimum (a give-way
        vessel led 130 s away from her goal was declared trapped from inside the meeting, and
        escaped through cell centres in open water once it was over). With no way down it
        gives the way the escape would take, as a wish.
        """
        grid = self.grid
        gx, gy = grid.world2cellf(*goal_m)
        px, py = grid.world2cellf(own.east_m, own.north_m)
        ring = self.ring(own, goal_m, cruise, potential=True)   # Eq. (10) at the ring, then here
        u_all = ring.potential
        if self._virtual is not None:   # Eq. (11)'s raised cells (the paper's escape)
            u_all = u_all + self._raised(np.append(ring.fx, px), np.append(ring.fy, py))
        u_now, u_end = float(u_all[-1]), u_all[:-1]
        if ring.fx[-1] == gx and ring.fy[-1] == gy:
            u_end[-1] = 0.0  # Eq. (12): the goal is the global minimum
        goal_cell = grid.world2cell(*goal_m)

        if self._escaping and u_now < self.config.escape_exit_fraction * self._u_trap:
            self._escaping = False
            self.restart_progress()
        stall = self.stall_steps(cruise)
        moving_on = self.progress(u_now, stall) if not (self._escaping or wish) else True
        here = grid.world2cell(own.east_m, own.north_m)
        self._recent_cells.append((min(max(here[0], 0), grid.width - 1), min(max(here[1], 0), grid.height - 1)))
        while len(self._recent_cells) > stall:
            self._recent_cells.popleft()
        clear = None
        if nearby:
            # under risk x m, as the local mode counts a risk: a descent planned to m exactly came out under it
            clear = self._min_cpa(own, ring, cruise, nearby) >= MARGINS.risk * self.config.encounters.safe_distance_m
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
        # Step 4: no lower candidate (or no new low for stall_s) -> v_status = true; a wish only looks
        if not self._escaping and not wish:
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
        geo_c = np.where(free_c, self._distance_field(goal_cell)[grid.cell_indices(cx, cy)], np.inf)
        k = int(np.argmin(geo_c))
        reason = f"escaping local minimum (U {u_now:.0f}, trap {self._u_trap:.0f})"
        if geo_c[k] < geo[best] - 0.5 or not np.isfinite(geo[best]):
            if not np.isfinite(geo_c[k]):
                return Move(own.east_m, own.north_m, own.heading_deg, 0.0, "stuck",
                            "local minimum with no free candidate", True, u_now, tuple(events))
            d_cells = math.hypot(cx[k] - px, cy[k] - py)  # >= 0.05: see _neighbour_centres
            heading = float(bearing_deg(cx[k] - px, cy[k] - py))
            return self.command(own, heading, cruise, goal_m, mode="global", reason=reason + " via cell centres",
                                discrimination=self._escaping, potential=u_now, events=events,
                                max_distance_m=max(d_cells * grid.cell_size_m, 1e-3))
        return self.command(own, float(ring.headings_deg[best]), cruise, goal_m, mode="global",
                            reason=reason, discrimination=self._escaping, potential=u_now, events=events)

    def _back_out(self, own: OwnShip, goal_m, cruise: float, events) -> Move:
        """Inside an occupied cell (the rocks' margin): head for the nearest free cell
        from which the goal is reachable, the shortest way out; turn on the spot while it lies
        more than 90 deg off the heading (a turning circle would sweep further in), then
        sail at half speed. The straight line to it crosses only cells nearer than it, so
        none outside the margin band she is in (the chart's margin is at least two cells).
        Traffic is not looked at: the back-out lasts the few seconds to that cell."""
        grid = self.grid
        field = self._distance_field(grid.world2cell(*goal_m))
        px, py = grid.world2cellf(own.east_m, own.north_m)
        ix, iy = math.floor(px), math.floor(py)
        r = 2
        while True:
            x0, x1 = max(0, ix - r), min(grid.width, ix + r + 1)
            y0, y1 = max(0, iy - r), min(grid.height, iy + r + 1)
            cx = np.arange(x0, x1)[:, None] + 0.5
            cy = np.arange(y0, y1)[None, :] + 0.5
            d = np.where(np.isfinite(field[x0:x1, y0:y1]), np.hypot(cx - px, cy - py), np.inf)
            k = np.unravel_index(int(np.argmin(d)), d.shape)
            if d[k] <= r:        # every cell within r lies in the window: this is the nearest
                break
            if r > grid.width + grid.height:
                return Move(own.east_m, own.north_m, own.heading_deg, 0.0, "stuck",
                            "inside the rocks' margin and no free cell reaches the goal", False, math.nan,
                            tuple(events))
            r *= 2
        tx, ty = float(cx[k[0], 0]), float(cy[0, k[1]])
        heading = float(bearing_deg(tx - px, ty - py))
        distance_m = float(d[k]) * grid.cell_size_m
        turn = abs(wrap_deg_180(heading - own.heading_deg))
        speed = 0.0 if turn > 90.0 else min(0.5 * cruise, distance_m / self.config.dt_s)
        lim = self.config.limits
        nxt = step(KinematicState(own.east_m, own.north_m, own.heading_deg, own.speed_mps), heading, speed,
                   self.config.dt_s, lim)
        how = "turning to it" if speed == 0.0 else f"at {speed:.1f} m/s"
        return Move(nxt.east_m, nxt.north_m, wrap_deg_360(heading), speed, "global",
                    f"{BACKING_OUT} to open water {distance_m:.0f} m away on {heading:.0f} "
                    f"deg, {how}", False, math.nan, tuple(events), backing_out=True)

    # the 8 neighbours of a cell, (dx, dy)
    _NEIGHBOURS = np.array([(dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if dx or dy])

    def _neighbour_centres(self, px: float, py: float):
        """Centres (cells) of the 3 x 3 block around the own cell and whether each is reachable in a straight line."""
        ix, iy = math.floor(px), math.floor(py)
        own_centre_x, own_centre_y = ix + 0.5, iy + 0.5
        if math.hypot(px - own_centre_x, py - own_centre_y) >= 0.05:
            # first go to the own cell's centre (always free: inside the cell)
            return np.array([own_centre_x]), np.array([own_centre_y]), np.array([True])
        cx = ix + 0.5 + self._NEIGHBOURS[:, 0]
        cy = iy + 0.5 + self._NEIGHBOURS[:, 1]
        # from the own cell's centre every free neighbour centre is free (diagonals need both sides)
        return cx, cy, self.grid.segments_free_cells(own_centre_x, own_centre_y, cx, cy)

    def _virtual_escape(self, own, goal_m, cruise, ring, u_now, u_end, gx, gy, events, circling=False) -> Move:
        """The paper's Step 4 as written: raise the trapped cell by Eq. (11) until a neighbour is lower.

        A vessel that circles (no new low for ``stall_s``) was trapped in each cell of
        the circle: each of those cells gets the Eq. (11) potential once as well.
        """
        grid = self.grid
        prev = self._prev_m or (own.east_m, own.north_m)
        vx, vy = grid.world2cellf(*prev)
        rho_prev = math.hypot(vx - gx, vy - gy)
        here = grid.world2cell(own.east_m, own.north_m)
        ix, iy = np.clip(here[0], 0, grid.width - 1), np.clip(here[1], 0, grid.height - 1)
        self.restart_progress()
        if self._virtual is None:
            self._virtual = np.zeros((grid.width, grid.height))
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

    def _decide(self, own: OwnShip, heading_deg: float, factor: float, near: Traffic, cruise: float) -> None:
        """Remember the decision flown, and the alteration it makes from the last one (``steadiness``)."""
        # the first decision of a meeting alters from the course she was on
        made = Alteration.of(own.t_s, self._decision[0] if self._decision else own.heading_deg, heading_deg, near, cruise)
        if made is not None:
            self._alteration = made
        self._decision = (heading_deg, factor)

    def _local(self, own: OwnShip, goal_m, cruise: float, targets: Traffic, active, events) -> Move:
        """Step 5: COLREGS avoidance while any encounter is open (Eq. 14 = 1).

        The global mode (descent or trap escape, Steps 2-4) still runs and gives the
        heading it would steer without traffic: the waypoint behaviour's reference. One decision against every nearby target: the arbiter (``behaviours.arbiter``) scores
        candidate courses (offsets from the course held when the oldest open encounter began,
        plus the nominal, the present and the last decided course) at full, half and no speed
        by their predicted outcome, and ``command`` makes the winner safe to fly this step.
        """
        cfg = self.config
        timing = self.timing(cruise)
        m = cfg.encounters.safe_distance_m
        horizon = timing.prediction_s
        # the global behaviour's wish: Eq. (13)'s descent, or the escape from a trap (Step 4)
        wish = self._global(own, goal_m, cruise, (), wish=True)
        nominal = wish.heading_deg
        oldest = min((e for e, _ in active), key=lambda e: e.t_start_s)
        extra = [nominal, own.heading_deg] + ([self._decision[0]] if self._decision else [])
        factors = [1.0, 0.5, 0.0]
        for enc, _ in active:  # a stand-on vessel's exact course and speed are always a candidate
            if enc.stand_on:
                extra.append(enc.ref_heading_deg)
                factors.append(min(enc.ref_speed_mps / cruise, 1.0))
        cand = make_candidates(oldest.ref_heading_deg, CANDIDATE_OFFSETS_DEG, extra, sorted(set(factors)), cruise)
        reach = m + max(own.speed_mps, cruise) * horizon
        near = targets.take(targets.within(own.east_m, own.north_m, reach + targets.sog_mps * horizon))
        index = {tid: k for k, tid in enumerate(near.ids)}
        d_goal = math.hypot(goal_m[0] - own.east_m, goal_m[1] - own.north_m)
        # an alteration must not lead into danger: clear of rocks until the closest approaches have
        # passed, and for one manoeuvre time at least (room to make the next decision)
        t_rocks = min(horizon, max(max((g.tcpa_s for _, g in active), default=0.0), timing.manoeuvre_s))
        # a course that approaches the waypoint stops there; one that opens from it does not (she
        # is not sailing for it: capping it too left her no way to clear a ship bound over her goal)
        goal_bearing = bearing_deg(goal_m[0] - own.east_m, goal_m[1] - own.north_m)
        travel = np.where(np.abs(wrap_deg_180(cand.headings_deg - goal_bearing)) < 90.0, d_goal, np.inf)
        pred = predict(own, cand, cfg.limits, near, horizon, self.grid, max_travel_m=travel, ground_within_s=t_rocks,
                       safe_distance_m=m)
        held = self._alteration.holds(own.t_s, timing.manoeuvre_s, near, events, cruise) if self._alteration else 0
        situation = Situation(own, cand, pred, near,
                              tuple((e, g, index[e.other]) for e, g in active if e.other in index),
                              m, timing, nominal, cruise, self._decision, goal_m, cfg.limits, held)
        d = decide(situation)
        self.last_decision = d          # what it weighed, for whoever shows it (``view``)
        summary = "; ".join(f"{e.type} with {e.other}: {e.action}" for e, _ in active)
        why = d.rule if not d.target_id else f"{d.rule} ({d.target_id})"
        reason = (f"{summary} -> course {d.heading_deg:.0f} at {d.speed_factor:.0%} speed by {why}; "
                  f"predicted CPA {d.cpa_m:.1f} m to {d.cpa_target_id}")
        move = self.command(own, d.heading_deg, d.speed_mps, goal_m, mode="local", reason=reason, events=events,
                            discrimination=wish.discrimination)
        if move.mode == "blocked" and d.speed_mps > 0:
            # the choice cannot be flown from here (the prediction's samples missed a rock a
            # metre away): the next cheapest that can, rather than lying stopped for ever
            for heading, speed, factor, cpa in d.runners_up:
                if speed <= 0:
                    continue
                alt = self.command(own, heading, speed, goal_m, mode="local", events=events,
                                   reason=f"{summary} -> course {d.heading_deg:.0f} blocked by rocks; course "
                                          f"{heading:.0f} at {factor:.0%} speed instead",
                                   discrimination=wish.discrimination)
                if alt.mode != "blocked":
                    self._decide(own, heading, factor, near, cruise)
                    return replace(alt, rule=d.rule, rule_target=d.target_id, predicted_cpa_m=cpa)
        self._decide(own, d.heading_deg, d.speed_factor, near, cruise)
        return replace(move, rule=d.rule, rule_target=d.target_id, predicted_cpa_m=d.cpa_m)
