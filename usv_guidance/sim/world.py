"""In-process multi-vessel simulator: deterministic, simulated time, no sockets.

Each vessel has its own planner (``lsda-apf``, ``apf`` or ``straight``) behind a
``Guidance`` and sees every other vessel as a tracked target (present position,
course and speed; perfect tracking). All vessels decide on the same snapshot,
then all move by the kinematic model (Eq. 1, turn-rate and acceleration limits).

Rules of the count (as the scenario schema states them):

* a vessel inside an occupied cell has grounded (a collision) and stops (in a chart, a
  cell the chart says is no water for her: not its margin, which is the planner's);
* a vessel within half a cell of its goal (at sea: plus 3 x her GNSS sigma) has arrived and stops there; its run is over
  (it has berthed): from then on ``straight`` scenery, which cannot see it, is not checked
  against it, while guided vessels still keep clear of it and any contact with them counts;
* two vessels closer than ``collision_distance_m`` at any instant (straight-line
  motion between samples, so fast vessels cannot pass through each other
  unseen) have collided and stop, unless both are ``straight`` (scenery);
* a ``straight`` vessel may sail off the grid and keep going; a guided one never
  leaves it (``left_grid`` records it if it ever did);
* every vessel starts under way at its speed on its heading; a guided vessel that
  could not stop before a rock ahead at that speed starts as fast as it safely can.

The run ends at ``max_time_s``, when every guided vessel is done, or when every
guided vessel still under way has reported ``stuck`` or ``blocked`` for
``STALL_TIMEOUT_S`` in a row (nothing will change: a classic APF trap).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import numpy as np


from usv_guidance.cost import voyage_cost
from usv_guidance.encounters import EncounterParams
from usv_guidance.fields import FieldParams
from usv_guidance.guidance import Guidance, Snapshot
from usv_guidance.kinematics import KinematicState, VesselLimits, step
from usv_guidance.messages import OwnShip
from usv_guidance.planners import make_planner
from usv_guidance.planners.straight import HOLDING
from usv_guidance.planners.base import PlannerConfig
from usv_guidance.errors import ScenarioError
from usv_guidance.scenario import Scenario, VesselSpec
from usv_guidance.sea.sea_world import SeaWorld
from usv_guidance.traffic import Traffic
from usv_guidance.kernels import pairs_closest_approach
from usv_guidance.sim.metrics import flip_flop, inflection_points, path_length_m, total_turn_deg
from usv_guidance.wording import decision_text, encounter_text

# -v (INFO): each encounter as the daemon says it; -vv (DEBUG): every vessel's every decision
log = logging.getLogger("usv_guidance.sim")

STALL_TIMEOUT_S = 30.0


def planner_config(scn: Scenario, spec: VesselSpec) -> PlannerConfig:
    """The planner parameters of one vessel: scenario ``[planner]`` keys over the defaults."""
    p = scn.planner
    fields = FieldParams(**{k: p[k] for k in ("xi", "eta", "rho0_cells") if k in p})
    enc = EncounterParams(scn.safe_distance_m, scn.lookahead_s, p.get("rule17_may_tcpa_s"), p.get("rule17_must_tcpa_s"))
    extra = {k: p[k] for k in ("escape", "n_headings", "escape_exit_fraction", "stall_s") if k in p}
    return PlannerConfig(fields=fields, encounters=enc, limits=VesselLimits(spec.max_turn_rate_deg_s, spec.max_accel_mps2),
                         dt_s=scn.dt_s, **extra)


@dataclass
class VesselRun:
    spec: VesselSpec
    guidance_name: str
    guidance: Guidance
    limits: VesselLimits
    state: KinematicState
    track: list = field(default_factory=list)
    encounters: list = field(default_factory=list)
    arrived: bool = False
    collided: bool = False
    grounded: bool = False
    left_grid: bool = False
    time_s: float | None = None
    min_separation_m: float = math.inf
    stalled_s: float = 0.0
    discrimination_steps: int = 0   # steps spent escaping a local minimum (v_status true)
    flip_flops: int = 0             # commands that undid the one before (``metrics.flip_flop``)
    last_commands: tuple = ()       # the last two commanded courses, deg
    last_mode: str = ""
    last_reason: str = ""

    @property
    def done(self) -> bool:
        return self.arrived or self.collided or self.grounded or self.left_grid

    @property
    def guided(self) -> bool:
        return self.guidance_name != "straight"

    @property
    def scenery(self) -> bool:
        """A straight ship with no waypoint: she holds her course and speed and looks at nobody,
        so the simulator moves her without asking her planner (``planners.straight`` would
        answer her own heading at her cruise speed, every step)."""
        return self.guidance_name == "straight" and not self.spec.route_m and self.spec.stop_at_s is None


@dataclass
class SimResult:
    scenario: Scenario
    vessels: list[VesselRun]
    t_end_s: float
    closest: dict = field(default_factory=dict)   # (i, j) -> (separation_m, t_s, pos_i, pos_j)

    @property
    def collisions(self) -> int:
        return sum(1 for v in self.vessels if v.collided or v.grounded)

    @property
    def min_separation_m(self) -> float:
        return min((c[0] for c in self.closest.values()), default=math.inf)

    @property
    def all_reached_goal(self) -> bool:
        return all(v.arrived for v in self.vessels if v.guided)

    def vessel(self, name: str) -> VesselRun:
        return next(v for v in self.vessels if v.spec.name == name)

    def to_json(self) -> dict:
        def finite(x):
            return None if x is None or not math.isfinite(x) else round(float(x), 4)

        geo = self.scenario.grid.geo_origin
        frame = None
        if geo is not None:
            from usv_guidance.geo import LocalFrame

            frame = LocalFrame(*geo)
        out = []
        for v in self.vessels:
            pts = [(row[1], row[2]) for row in v.track]
            time_s = v.time_s if v.time_s is not None else self.t_end_s
            length = path_length_m(pts)
            turn = total_turn_deg(pts)
            out.append({
                "name": v.spec.name,
                "guidance": v.guidance_name,
                "mmsi": v.spec.mmsi,
                "reached_goal": v.arrived,
                "collided": v.collided,
                "grounded": v.grounded,
                "left_grid": v.left_grid,
                "final_mode": v.last_mode,
                "final_reason": v.last_reason,
                "time_s": finite(time_s),
                "path_length_m": finite(length),
                "inflection_points": inflection_points(pts),
                "min_separation_m": finite(v.min_separation_m),
                "discrimination_steps": v.discrimination_steps,
                "cost": {k: finite(val) for k, val in voyage_cost(length, turn, time_s).items()},
                "encounters": v.encounters,
                "track": [[round(x, 4) for x in row] for row in v.track],
            })
            if frame is not None:      # the same rows with the position as latitude and longitude
                rows = np.asarray(v.track, dtype=float).reshape(-1, 5)
                lat, lon = frame.enu2geodetic(rows[:, 1], rows[:, 2])
                out[-1]["track_deg"] = [[round(float(t), 4), round(float(la), 7), round(float(lo), 7), round(float(h), 4),
                                         round(float(sp), 4)] for t, la, lo, h, sp in
                                        zip(rows[:, 0], np.atleast_1d(lat), np.atleast_1d(lon), rows[:, 3], rows[:, 4])]
        return {
            "scenario": self.scenario.name,
            "source": self.scenario.source,
            "t_end_s": self.t_end_s,
            "collisions": self.collisions,
            "min_separation_m": finite(self.min_separation_m),
            "safe_distance_m": self.scenario.safe_distance_m,
            "all_reached_goal": self.all_reached_goal,
            "vessels": out,
        }


def guidance_for(scn: Scenario, spec: VesselSpec, grid, planner_override: str | None) -> tuple[str, Guidance]:
    """The planner name and the Guidance a scenario vessel sails by (the SITL's traffic uses it too)."""
    name = spec.guidance
    if name == "mavlink":
        if not spec.route_m:
            raise ScenarioError(f"vessel {spec.name!r} (guidance = \"mavlink\") has no goal_m: its mission comes "
                                "over MAVLink, so only usv-sitl can sail it", source=scn.source, field="goal_m")
        name = "lsda-apf"  # in-process stand-in for an externally guided boat
    if planner_override and name != "straight":
        name = planner_override
    planner = make_planner(name, grid, planner_config(scn, spec))
    route = spec.route_m
    if scn.grid.chart is not None and name != "straight" and route:
        # in a chart, the paper's Step 3: the global path round what the chart puts between her
        # waypoints (A*, line of sight), as the daemon sails a mission; where there is none (she
        # starts within the margin), her own waypoints, and the planner says why it stops
        from usv_guidance.mission.global_path import global_route

        turning_radius_m = spec.speed_mps / math.radians(spec.max_turn_rate_deg_s)
        path, _ = global_route(grid, spec.start_m, route, keep_off_m=turning_radius_m)
        if path is not None:
            route = list(path.points_m)
    # the per-goal work (the escape's distance field) now, not inside the first step that needs it
    planner.prepare(route)
    return name, Guidance(planner, route, spec.speed_mps)


def simulate(scn: Scenario, planner: str | None = None, observer=None) -> SimResult:
    """Run a scenario to the end; ``planner`` replaces the guidance of every non-straight vessel.
    ``observer(t_s, name, own, seen, setpoint, guidance, truth)``, if given, is told each step of
    each guided vessel what she was told (``own``, ``seen``), what she decided and where every
    vessel really was (``truth``, a ``Traffic``): a viewer's hook (``view``); it changes nothing.

    Scenery (straight ships with no waypoint) is moved without asking her planner, and once
    her heading and speed have settled (the first step wraps the heading and reaches her
    speed), by the same displacement every step, worked out once as ``kinematics.step`` works
    it out. The closest approach of every pair within each step is one array computation
    (``kernels.pairs_closest_approach``, as ``sim.metrics.steps_closest_approach``). Both give
    the results the per-vessel, per-pair loops gave, exactly. Each step reads every vessel's
    position once, as arrays: the traffic the vessels see, the step's start and end for the
    closest approach, and the grounding check."""
    grid = scn.grid.build()
    # what a vessel grounds on: the same grid, but for the margins (the planner's, not the sea bed's)
    hard = scn.grid.build_hard() if scn.grid.has_margin else grid
    runs = []
    sea = None
    if scn.sea is not None:   # the imperfect world: targets through AIS and a tracker, GNSS, a real hull
        sea = SeaWorld(scn.sea, scn.vessels, [v.name for v in scn.vessels if v.guided], scn.dt_s, scn.safe_distance_m)
    for spec in scn.vessels:
        name, guidance = guidance_for(scn, spec, grid, planner)
        speed = spec.speed_mps
        if name != "straight":  # under way at its speed, unless it could not stop before a rock ahead
            speed = guidance.planner.safe_initial_speed_mps(spec.start_m[0], spec.start_m[1], spec.heading_deg, speed)
        state = KinematicState(spec.start_m[0], spec.start_m[1], spec.heading_deg, speed)
        hull = VesselLimits(spec.max_turn_rate_deg_s, spec.max_accel_mps2)
        run = VesselRun(spec, name, guidance, sea.hull(hull) if sea is not None and spec.guided else hull, state)
        run.track.append([0.0, state.east_m, state.north_m, state.heading_deg, state.speed_mps])
        runs.append(run)
    n = len(runs)
    names = tuple(r.spec.name for r in runs)
    mmsis = tuple(r.spec.mmsi for r in runs)
    no_radius = np.zeros(n)
    no_radius.flags.writeable = False   # shared by every step's traffic
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n) if runs[i].guided or runs[j].guided]
    pi = np.array([i for i, _ in pairs], dtype=np.int64)
    pj = np.array([j for _, j in pairs], dtype=np.int64)
    guided = np.array([r.guided for r in runs], dtype=bool)
    any_guided = bool(guided.any())
    scenery = [r.scenery for r in runs]
    dt = scn.dt_s
    n_steps = int(math.floor(scn.max_time_s / dt + 1e-9))
    last_leg = [len(r.guidance.waypoints_m) - 1 for r in runs]
    # within half a cell of her goal she has arrived; at sea, within that and her GNSS fix's error
    # (3 sigma): she stops where her fix says she is there, and the fix is all she knows
    arrival_m = 0.5 * grid.cell_size_m + (3.0 * scn.sea.gnss_sigma_m if scn.sea is not None else 0.0)
    drift: dict[int, tuple[float, float]] = {}   # settled scenery: (east, north) moved each step
    # each pair's closest approach so far (at sea): separation, time, where each was, and the
    # step it was first recorded (the result's dict lists the pairs in that order)
    pair_best = np.full(len(pairs), math.inf)
    best_t = np.zeros(len(pairs))
    best_at = np.zeros((4, len(pairs)))
    first_step = np.full(len(pairs), n_steps + 1)
    # a berthed vessel and blind scenery: neither run is still at sea together (changes only
    # when a vessel arrives)
    at_sea = np.ones(len(pairs), dtype=bool)
    # where each vessel begins the step: the start, then where the last step ended her
    east = np.array([r.state.east_m for r in runs], dtype=float)
    north = np.array([r.state.north_m for r in runs], dtype=float)
    t = 0.0
    for k in range(1, n_steps + 1):
        t_prev, t = t, k * dt
        # every vessel as the others see her, as arrays (a Target made only for one that is looked at)
        traffic = Traffic(names, east, north, np.array([r.state.heading_deg for r in runs], dtype=float),
                          np.array([r.state.speed_mps for r in runs], dtype=float), no_radius, mmsis)
        commands = {}
        if sea is not None:
            sea.transmit(t_prev, {r.spec.name: (r.state.east_m, r.state.north_m, r.state.heading_deg, r.state.speed_mps)
                                  for r in runs})
        for i, run in enumerate(runs):
            if run.done:
                continue
            if scenery[i]:
                commands[i] = None
                continue
            s = run.state
            if sea is not None and run.guided:   # what she is told: her GNSS fix, her tracker's targets
                fix_e, fix_n = sea.fix(run.spec.name, t_prev, s.east_m, s.north_m)
                own = OwnShip(fix_e, fix_n, s.heading_deg, s.speed_mps, t_prev)
                seen = sea.traffic_for(run.spec.name, t_prev)
            else:
                own = OwnShip(s.east_m, s.north_m, s.heading_deg, s.speed_mps, t_prev)
                seen = traffic.without(i)
            sp = run.guidance.step(Snapshot(own, seen))
            commands[i] = sp
            if observer is not None:
                observer(t_prev, run.spec.name, own, seen, sp, run.guidance, traffic)
            if sp.mode != "arrived":
                run.last_commands, flipped = flip_flop(run.last_commands, sp.heading_deg)
                run.flip_flops += flipped
            run.last_mode, run.last_reason = sp.mode, sp.reason
            if sp.events and log.isEnabledFor(logging.INFO):
                decision = decision_text(own, sp) if sp.mode == "local" else ""
                for ev in sp.events:
                    log.info("t=%6.1f s  %s: %s", t_prev, run.spec.name, encounter_text(ev, decision))
            if log.isEnabledFor(logging.DEBUG):
                log.debug("t=%6.1f s  %s: %s (%s) -> heading %.0f deg, %.2f m/s", t_prev, run.spec.name, sp.mode,
                          sp.reason, sp.heading_deg, sp.speed_mps)
            for ev in sp.events:
                run.encounters.append({
                    "t_s": ev.t_s, "other": ev.other, "type": ev.type, "action": ev.action,
                    "event": ev.kind,
                    "range_m": round(ev.range_m, 3) if math.isfinite(ev.range_m) else None,
                    "cpa_m": round(ev.cpa_m, 3) if math.isfinite(ev.cpa_m) else None,
                    "east_m": round(s.east_m, 3), "north_m": round(s.north_m, 3),
                })
            run.stalled_s = run.stalled_s + dt if sp.mode in ("stuck", "blocked") else 0.0
            run.discrimination_steps += int(sp.discrimination)
        for i, sp in commands.items():
            run = runs[i]
            if sp is None:   # scenery: her own heading at her cruise speed, as her planner says
                s = run.state
                if i in drift:
                    de, dn = drift[i]
                    run.state = KinematicState(s.east_m + de, s.north_m + dn, s.heading_deg, s.speed_mps)
                else:
                    run.state = step(s, s.heading_deg, run.guidance.cruise_speed_mps, dt, run.limits)
                    h, v = run.state.heading_deg, run.state.speed_mps
                    if h == s.heading_deg and v == s.speed_mps:   # settled: every later step is this one
                        rad = math.radians(h)
                        drift[i] = (v * dt * math.sin(rad), v * dt * math.cos(rad))
                run.last_mode, run.last_reason = "global", HOLDING
            elif sp.mode == "arrived":
                run.state = KinematicState(run.state.east_m, run.state.north_m, run.state.heading_deg, 0.0)
            else:
                stopped = run.spec.stop_at_s is not None and t_prev >= run.spec.stop_at_s
                run.state = step(run.state, sp.heading_deg, 0.0 if stopped else sp.speed_mps, dt, run.limits)
                if sea is not None and run.guided:   # the current and the wind carry her
                    s = run.state
                    run.state = KinematicState(s.east_m + sea.drift_m[0], s.north_m + sea.drift_m[1], s.heading_deg,
                                               s.speed_mps)
        # where each is as the step ends (what follows changes no position: a vessel that is
        # done stops where she is)
        east_after = np.array([r.state.east_m for r in runs], dtype=float)
        north_after = np.array([r.state.north_m for r in runs], dtype=float)
        aground = hard.is_occupied(east_after, north_after).tolist()
        arrivals = False
        for i in commands:
            run = runs[i]
            s = run.state
            if aground[i]:
                run.grounded = True
            elif run.guided and not grid.contains(s.east_m, s.north_m):
                run.left_grid = True
            goal = run.spec.goal_m
            if (goal is not None and not run.done and run.guidance.index >= last_leg[i]
                    and math.hypot(goal[0] - s.east_m, goal[1] - s.north_m) <= arrival_m):
                run.arrived = arrivals = True
            if run.done:
                run.time_s = t
                run.state = KinematicState(s.east_m, s.north_m, s.heading_deg, 0.0)
            run.track.append([t, run.state.east_m, run.state.north_m, run.state.heading_deg, run.state.speed_mps])
        if pairs:
            if arrivals:
                arrived = np.array([r.arrived for r in runs], dtype=bool)
                at_sea = ~((arrived[pi] & ~guided[pj]) | (arrived[pj] & ~guided[pi]))
            sep, tc, pax, pay, pbx, pby = pairs_closest_approach(east, north, east_after, north_after, pi, pj, dt)
            better = at_sea & (sep < pair_best)
            if better.any():   # past their closest approaches most pairs improve on nothing
                pair_best[better] = sep[better]
                best_t[better] = t_prev + tc[better]
                for row, xs in enumerate((pax, pay, pbx, pby)):
                    best_at[row, better] = xs[better]
                first_step[better & (first_step > n_steps)] = k
            touching = sep < scn.collision_distance_m
            if touching.any():
                for p in np.flatnonzero(at_sea & touching).tolist():
                    for r in (runs[pairs[p][0]], runs[pairs[p][1]]):
                        if not r.collided:
                            r.collided = True
                            r.time_s = t
                            r.state = KinematicState(r.state.east_m, r.state.north_m, r.state.heading_deg, 0.0)
        east, north = east_after, north_after
        guided_open = [r for r in runs if r.guided and not r.done]
        if any_guided and not guided_open:
            break
        if guided_open and all(r.stalled_s >= STALL_TIMEOUT_S for r in guided_open):
            break
    # each vessel's least separation: the least of her pairs' (each the least over the steps at sea)
    for p, sep in enumerate(pair_best.tolist()):
        for r in (runs[pairs[p][0]], runs[pairs[p][1]]):
            r.min_separation_m = min(r.min_separation_m, sep)
    seen = sorted(np.flatnonzero(first_step <= n_steps).tolist(), key=lambda q: (first_step[q], q))
    closest = {pairs[p]: (float(pair_best[p]), float(best_t[p]), (float(best_at[0, p]), float(best_at[1, p])),
                          (float(best_at[2, p]), float(best_at[3, p]))) for p in seen}
    return SimResult(scn, runs, t, closest)
