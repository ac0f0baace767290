"""The one planner interface, and the candidate machinery that grid planners share.

A planner looks at a ring of candidate points around the own ship,
``ring_radius_cells`` (1.5) away -- the paper's "surrounding grids", every
candidate in another cell -- in ``n_headings`` evenly spaced directions plus
the current heading and the bearing to the goal. Potentials are evaluated only
at those points ("only where the planner looks"). A candidate is feasible when
the straight segment to it touches no occupied cell and stays on the grid.
The vessel then sails the chosen direction at its own speed, which may take it
several cells in one step; that move is checked cell by cell too.

The chosen direction becomes a command that the vessel model can fly this step:
speed is capped so the boat can stop at the goal, and the predicted one-step
move (same kinematic model as the simulator, turn-rate limited) plus an
emergency stop after it must be free; when it is not, the speed is reduced, and
then the nearest safe heading in the reachable turn window is taken. Because
every accepted command leaves a free stopping path, braking straight ahead is
always possible: a guided vessel never grounds and never leaves the grid.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from usv_guidance.encounters import EncounterParams
from usv_guidance.fields import FieldParams
from usv_guidance.geometry import bearing_deg, wrap_deg_180, wrap_deg_360
from usv_guidance.grid import OccupancyGrid
from usv_guidance.limits import MAX_HEADINGS
from usv_guidance.kernels import candidate_ring, pick_descent
from usv_guidance.kinematics import KinematicState, VesselLimits, reachable_speed, step
from usv_guidance.messages import Move, OwnShip, Target
from usv_guidance.timing import Timing, derive_timing, steps_for

ESCAPES = ("wavefront", "virtual")


def arrival(own: OwnShip, reason: str) -> Move:
    """The move of a vessel that is at her goal: stopped where she is."""
    return Move(own.east_m, own.north_m, own.heading_deg, 0.0, "arrived", reason, potential=0.0)


@dataclass(frozen=True)
class PlannerConfig:
    """Parameters shared by the planners, with documented defaults.

    * ``fields``: Table 2 (xi, eta, rho0 in cells).
    * ``encounters``: safe distance m and optional overrides of the derived times.
    * ``limits``: the own ship's turn rate and acceleration.
    * ``dt_s``: control step (the paper's Delta t, 1 s).
    * ``n_headings``: directions on the candidate ring (32 = every 11.25 deg).
    * ``escape``: LSDA-APF's local-minimum escape, ``wavefront`` (default, see
      ``lsda_apf``) or ``virtual`` (the paper's Eq. 11 exactly as written).
    * ``min_alteration_deg`` / ``max_alteration_deg``: a starboard alteration for a
      give-way, head-on or overtaking encounter is at least 30 deg (Rule 8(b):
      large enough to be readily apparent) and at most 120 deg from the course
      held when the encounter started.
    * ``escape_exit_fraction``: the wavefront escape ends once the potential has
      fallen below this fraction of the potential at the trap.
    * ``ring_radius_cells``: how far from the vessel the candidates lie (1.5 cells).
    * ``latency_s``: how late a command may take effect (0 in the simulator, where
      it acts at once; the daemon sets one control period): the stopping path
      checked for every command is longer by ``speed * latency_s``.
    * ``stall_s``: a vessel whose potential has not reached a new low for this
      long is trapped even if some candidate is lower (it is circling in a basin:
      with a turn-rate-limited hull and a step longer or shorter than the ring,
      strict descent can cycle). ``None`` derives it from the vessel (``timing``:
      one full circle at the turn rate plus eight rings of sailing).

    Every other time threshold (Eq. 14's horizon, Rule 17's stages, the end of an
    encounter) is derived in ``timing`` from the safe distance, the cruise speed and
    the turn rate; ``encounters`` holds the optional overrides.
    """

    fields: FieldParams = field(default_factory=FieldParams)
    encounters: EncounterParams = field(default_factory=EncounterParams)
    limits: VesselLimits = field(default_factory=VesselLimits)
    dt_s: float = 1.0
    n_headings: int = 32
    escape: str = "wavefront"
    escape_exit_fraction: float = 0.9
    ring_radius_cells: float = 1.5
    stall_s: float | None = None
    latency_s: float = 0.0

    def __post_init__(self) -> None:
        if self.escape not in ESCAPES:
            raise ValueError(f"escape must be one of {', '.join(ESCAPES)}, not {self.escape!r}")
        if self.dt_s <= 0 or self.n_headings < 4 or self.ring_radius_cells < 1.0 or self.latency_s < 0:
            raise ValueError("dt_s must be positive, n_headings at least 4 and ring_radius_cells at least 1")
        if self.n_headings > MAX_HEADINGS:
            raise ValueError(f"n_headings must be at most {MAX_HEADINGS} (one a degree), not {self.n_headings}")


@dataclass(frozen=True)
class Ring:
    """Candidate points (cell coordinates) and the headings that lead to them."""

    headings_deg: np.ndarray
    fx: np.ndarray
    fy: np.ndarray
    free: np.ndarray
    radius_cells: float
    clearance_cells: float   # a rock-free radius around the vessel (exact out to rho0 + 1, a lower bound beyond)
    potential: np.ndarray = field(default_factory=lambda: np.empty(0))   # Eq. (10) at each point, then the own ship's


class Planner(ABC):
    """Decides the next move of one vessel. One instance per vessel; ``reset`` between runs."""

    name = "planner"

    def __init__(self, grid: OccupancyGrid, config: PlannerConfig | None = None) -> None:
        self.grid = grid
        self.config = config or PlannerConfig()
        base = np.arange(self.config.n_headings) * (360.0 / self.config.n_headings)
        self._base_headings = base
        self._base_sin = np.sin(np.radians(base))
        self._base_cos = np.cos(np.radians(base))
        self._base = (self._base_headings, self._base_sin, self._base_cos)   # the ring kernel's, packed once
        f = self.config.fields
        self._field = (float(f.xi), float(f.eta), float(f.rho0_cells))
        self._timing_memo: tuple = (None, None)
        self.restart_progress()
        # obstacle distances are exact out to beyond the influence radius rho0
        self._exact_within = int(math.ceil(self.config.fields.rho0_cells)) + 1
        self._clearance_memo: tuple = (None, math.inf)

    def reset(self) -> None:
        """Forget everything learnt during a run (encounters, traps)."""

    def set_command_latency(self, latency_s: float) -> None:
        """How late a command takes effect (``PlannerConfig.latency_s``): the daemon measures it."""
        self.config = replace(self.config, latency_s=max(0.0, float(latency_s)))

    def timing(self, cruise_speed_mps: float) -> Timing:
        """The decision layer's time thresholds at this cruise speed (``usv_guidance.timing``)."""
        if self._timing_memo[0] != cruise_speed_mps:
            cfg = self.config
            enc = cfg.encounters
            t = derive_timing(enc.safe_distance_m, cruise_speed_mps, cfg.limits.max_turn_rate_deg_s,
                              ring_m=cfg.ring_radius_cells * self.grid.cell_size_m, horizon_s=enc.lookahead_s,
                              rule17_may_s=enc.rule17_may_tcpa_s, rule17_must_s=enc.rule17_must_tcpa_s,
                              stall_s=cfg.stall_s)
            self._timing_memo = (cruise_speed_mps, t)
        return self._timing_memo[1]

    def stall_steps(self, cruise_speed_mps: float) -> int:
        return steps_for(self.timing(cruise_speed_mps).stall_s, self.config.dt_s)

    def prepare(self, goals_m) -> None:
        """Do now, before the first step, the per-goal work a planner would otherwise do mid-passage."""

    @abstractmethod
    def plan(
        self,
        own: OwnShip,
        goal_m: tuple[float, float] | None,
        cruise_speed_mps: float,
        targets: Sequence[Target] = (),
    ) -> Move:
        """The next move toward ``goal_m`` at up to ``cruise_speed_mps``, given the other vessels."""

    # --- shared helpers ---------------------------------------------------------
    def arrival_radius_m(self) -> float:
        """A vessel within half a cell of its goal has arrived."""
        return 0.5 * self.grid.cell_size_m

    def arrived(self, own: OwnShip, goal_m: tuple[float, float]) -> Move | None:
        if math.hypot(goal_m[0] - own.east_m, goal_m[1] - own.north_m) <= self.arrival_radius_m():
            return arrival(own, "within half a cell of the goal")
        return None

    def ring(self, own: OwnShip, goal_m: tuple[float, float], cruise_speed_mps: float, potential: bool = False) -> Ring:
        """The candidates round the own ship (``kernels.candidate_ring``, one compiled pass); with
        ``potential``, Eq. (10) without vessels at each of them and at the own ship too."""
        grid = self.grid
        px, py = grid.world2cellf(own.east_m, own.north_m)
        gx, gy = grid.world2cellf(goal_m[0], goal_m[1])
        nx, ny = grid._nearest_obstacle_cells()
        r = max(int(self._exact_within), 0)
        headings, fx, fy, free, clearance, u = candidate_ring(
            (px, py), (gx, gy), own.heading_deg, float(bearing_deg(gx - px, gy - py)),
            self._base, self.config.ring_radius_cells, (grid.occupied, nx, ny, grid._padded(r)), r, potential,
            self._field)
        self._clearance_memo = ((float(px), float(py)), clearance)
        return Ring(headings, fx, fy, free, self.config.ring_radius_cells, clearance, u)

    def clearance_cells(self, px: float, py: float) -> float:
        """A radius (cells) around a point proven free of rocks -- exact near them, never more than
        the true distance (``OccupancyGrid.obstacle_clearance_cells``): the open-water ring, the
        repulsion skip and the emergency-stop disc all trust it. Remembered for the last point."""
        if self._clearance_memo[0] != (px, py):
            self._clearance_memo = ((px, py), float(self.grid.obstacle_clearance_cells(px, py, self._exact_within)))
        return self._clearance_memo[1]

    def progress(self, u_now: float, stall_steps: int) -> bool:
        """Record the potential of this step; False when no new low was reached for ``stall_steps``."""
        self._steps += 1
        if u_now < self._u_best * (1.0 - 1e-3):
            self._u_best = u_now
            self._best_step = self._steps
        return self._steps - self._best_step < stall_steps

    def restart_progress(self) -> None:
        self._u_best = math.inf
        self._steps = 0
        self._best_step = 0

    @staticmethod
    def pick_descent(ring: Ring, u_now: float, u_end: np.ndarray, own_heading_deg: float, mask=None) -> int | None:
        """Steepest-descent candidate, preferring the smallest turn among near-best ones.

        Among feasible candidates that lower the potential, those that achieve at least
        90 % of the best decrease are "as good"; of those the one closest to the
        present heading wins. That keeps the course steady (fewer inflection points,
        Eq. 15's heading-change cost) without ever accepting an increase
        (``kernels.pick_descent``).
        """
        return pick_descent(ring.free, u_end, u_now, ring.headings_deg, own_heading_deg, mask)

    def stopping_distance_m(self, speed_mps: float) -> float:
        """Distance sailed from now until stopped, if this step runs at ``speed_mps`` and
        every later step brakes as hard as the acceleration limit allows."""
        a_dt = self.config.limits.max_accel_mps2 * self.config.dt_s
        n = int(speed_mps // a_dt) if a_dt > 0 else 0
        return self.config.dt_s * ((n + 1) * speed_mps - a_dt * n * (n + 1) / 2.0)

    def command(
        self,
        own: OwnShip,
        heading_deg: float,
        speed_mps: float,
        goal_m: tuple[float, float] | None,
        *,
        mode: str,
        reason: str,
        discrimination: bool = False,
        potential: float = math.nan,
        events=(),
        max_distance_m: float | None = None,
    ) -> Move:
        """Turn a desired heading and speed into a move the vessel can make safely this step.

        ``max_distance_m`` caps this step's move (a point the vessel should not overshoot).

        Safe means: this step's move *and* a straight emergency stop after it (braking at
        the acceleration limit on the new heading) touch no occupied cell and stay on the
        grid. If every command is refused, the vessel brakes straight ahead, which the
        previous step's check has already proven free.
        """
        cfg = self.config
        lim, dt = cfg.limits, cfg.dt_s
        a = lim.max_accel_mps2
        speed = speed_mps
        if goal_m is not None:  # able to stop at the goal, and to turn onto it
            d_goal = math.hypot(goal_m[0] - own.east_m, goal_m[1] - own.north_m)
            speed = min(speed, d_goal / dt, math.sqrt(2.0 * a * d_goal))
            # a goal inside the turning circle (d < 2 R sin(beta), R = v / r) is orbited for
            # ever: near it, slow down until the circle no longer encloses it
            beta = math.radians(abs(wrap_deg_180(bearing_deg(goal_m[0] - own.east_m, goal_m[1] - own.north_m)
                                                 - own.heading_deg)))
            if d_goal > 0 and math.sin(beta) > 1e-6:
                speed = min(speed, math.radians(lim.max_turn_rate_deg_s) * d_goal / (2.0 * math.sin(beta)))
        if max_distance_m is not None:
            speed = min(speed, max_distance_m / dt)
        turn = abs(wrap_deg_180(heading_deg - own.heading_deg))
        if turn > 90.0:  # turning hard: slow down to turn tight
            speed = min(speed, max(a * dt, 0.5 * speed))
        state = KinematicState(own.east_m, own.north_m, own.heading_deg, own.speed_mps)
        for trial in (speed, 0.5 * speed, 0.0):
            nxt = step(state, heading_deg, trial, dt, lim)
            if self._stop_free(own, nxt):
                if nxt.speed_mps < 1e-9 and speed > 0:  # holding still is not progress: say so
                    mode, reason = "blocked", reason + "; holding: no safe way ahead"
                return Move(nxt.east_m, nxt.north_m, wrap_deg_360(heading_deg), trial, mode, reason,
                            discrimination, potential, tuple(events))
        # the desired heading cannot be flown this step: nearest safe heading in the turn window
        max_turn = lim.max_turn_rate_deg_s * dt
        offsets = sorted(np.linspace(-max_turn, max_turn, 13),
                         key=lambda o: abs(wrap_deg_180(own.heading_deg + o - heading_deg)))
        for off in offsets:
            h = wrap_deg_360(own.heading_deg + off)
            nxt = step(state, h, 0.0, dt, lim)
            if self._stop_free(own, nxt):
                if nxt.speed_mps < 1e-9:
                    mode = "blocked"
                return Move(nxt.east_m, nxt.north_m, h, 0.0, mode, reason + "; desired heading blocked, braking",
                            discrimination, potential, tuple(events))
        v_min = reachable_speed(own.speed_mps, 0.0, dt, lim)
        return Move(own.east_m, own.north_m, own.heading_deg, 0.0, "blocked",
                    f"no safe heading: braking straight ahead from {own.speed_mps:.1f} to {v_min:.1f} m/s",
                    discrimination, potential, tuple(events))

    def safe_initial_speed_mps(self, east_m: float, north_m: float, heading_deg: float, speed_mps: float) -> float:
        """The largest speed up to ``speed_mps`` from which the vessel could still stop
        on ``heading_deg`` without touching a rock (a run that starts under way)."""
        own = OwnShip(east_m, north_m, heading_deg, speed_mps)
        for k in range(20, -1, -1):
            v = speed_mps * k / 20.0
            if self._stop_free(own, KinematicState(east_m, north_m, heading_deg, v)):
                return v
        return 0.0

    def _stop_free(self, own: OwnShip, nxt: KinematicState) -> bool:
        length = self.stopping_distance_m(nxt.speed_mps) + max(own.speed_mps, nxt.speed_mps) * self.config.latency_s
        rad = math.radians(nxt.heading_deg)
        end = (own.east_m + length * math.sin(rad), own.north_m + length * math.cos(rad))
        grid = self.grid
        px, py = grid.world2cellf(own.east_m, own.north_m)
        if length < self.clearance_cells(float(px), float(py)) * grid.cell_size_m and bool(grid.contains(*end)):
            return True  # the whole stopping path lies in a disc free of rocks, on the grid
        return grid.segment_free((own.east_m, own.north_m), end)
