"""The mission model: what an operator planned, in geodetic terms, and what a boat makes of it.

``Mission`` keeps every item as the file had it (so a saved ``.plan`` round-trips),
the fences and rally points. ``Mission.route()`` is the boat's reading of the items:

* NAV_WAYPOINT (16) -> a waypoint; param2, when set, is its acceptance radius (else the
  autopilot's WP_RADIUS); param1, when positive, a hold there in seconds (as Rover);
* DO_CHANGE_SPEED (178) -> param2 is the speed from there on (param2 <= 0 keeps it);
* NAV_RETURN_TO_LAUNCH (20) -> go home and hold (the route ends there; a file
  without a home says so in a warning: the autopilot's home is where it was armed);
* NAV_LOITER_TIME (19) -> hold at that point for param1 seconds; NAV_LOITER_TURNS (18) ->
  param1 turns of a circle of radius |param3| (``CIRCLE_RADIUS_M`` when 0, as Rover's
  default), held as the time those turns take at the leg's speed -- finite, so the rest
  of the mission is sailed; NAV_LOITER_UNLIM (17) -> hold there until the operator ends
  it (the route ends);
* DO_JUMP (177) -> back to the item whose jump id is param1, param2 more times (-1 means
  for ever, as Rover loops; this reading bounds repeats to ``max_repeats`` and says so);
* takeoff, land, camera, mount and anything else -> skipped, one warning each (Rover
  skips nav commands it does not support).

This is the one reading of a mission: the ``mission`` report, the daemon (a file or the
autopilot's downloaded items, ``from_mavlink_items``) and the checks against the SITL's
AUTO use it.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field

from usv_guidance.errors import UsvGuidanceError
from usv_guidance.mission import commands as C


CIRCLE_RADIUS_M = 20.0   # Rover's CIRCLE_RADIUS default: a LOITER_TURNS circle with no radius of its own


class MissionError(UsvGuidanceError):
    """A mission file is malformed or describes something a boat cannot do."""


def read_mission_text(path) -> str:
    """A mission file's text; a missing or unreadable file is a MissionError naming it."""
    from pathlib import Path

    path = Path(path)
    try:
        return path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise MissionError("file not found", source=str(path)) from None
    except IsADirectoryError:
        raise MissionError("is a folder, not a mission file", source=str(path)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise MissionError(f"cannot read: {exc}", source=str(path)) from exc


def skipped_command_warnings(items) -> list[str]:
    """One warning for each item a boat does not act on (takeoff, camera, mount...)."""
    return [f"item {k + 1}: {C.name(it.command)} has no meaning on a boat: skipped"
            for k, it in enumerate(items) if it.command not in C.MEANINGFUL]


@dataclass(frozen=True)
class Item:
    """A mission item as MAVLink carries it (lat/lon in degrees; NaN where a param is unset)."""

    command: int
    frame: int = 3
    params: tuple[float, float, float, float] = (0.0, 0.0, 0.0, math.nan)
    lat_deg: float = 0.0
    lon_deg: float = 0.0
    alt_m: float = 0.0
    autocontinue: bool = True
    jump_id: int | None = None

    def same_as(self, other: "Item") -> bool:
        def eq(a, b):
            return (math.isnan(a) and math.isnan(b)) or a == b

        return (self.command == other.command and self.frame == other.frame and self.autocontinue == other.autocontinue
                and all(eq(a, b) for a, b in zip(self.params, other.params))
                and eq(self.lat_deg, other.lat_deg) and eq(self.lon_deg, other.lon_deg) and eq(self.alt_m, other.alt_m))


@dataclass(frozen=True)
class Circle:
    lat_deg: float
    lon_deg: float
    radius_m: float


@dataclass(frozen=True)
class Fences:
    inclusion_polygons: tuple[tuple[tuple[float, float], ...], ...] = ()
    exclusion_polygons: tuple[tuple[tuple[float, float], ...], ...] = ()
    inclusion_circles: tuple[Circle, ...] = ()
    exclusion_circles: tuple[Circle, ...] = ()

    @property
    def empty(self) -> bool:
        return not (self.inclusion_polygons or self.exclusion_polygons or self.inclusion_circles
                    or self.exclusion_circles)


@dataclass(frozen=True)
class RoutePoint:
    """One place the boat sails to, with the speed it sails the leg at."""

    lat_deg: float
    lon_deg: float
    speed_mps: float
    label: str                       # "item 3 (NAV_WAYPOINT)", "home (RTL)"
    acceptance_m: float | None = None
    hold_s: float | None = None      # None: pass through; inf: hold until told otherwise
    seq: int | None = None           # the item's mission sequence number, as an autopilot counts (home 0)
    speed_changed: bool = False      # a DO_CHANGE_SPEED stands between the previous point and this one


@dataclass
class Mission:
    source: str
    home: tuple[float, float, float] | None
    items: list[Item]
    cruise_speed_mps: float | None = None
    fences: Fences = field(default_factory=Fences)
    rally: list[tuple[float, float, float]] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)

    def same_as(self, other: "Mission") -> bool:
        """Equal in everything a mission means (not in the source name or warnings)."""
        return (self.home == other.home and self.cruise_speed_mps == other.cruise_speed_mps
                and len(self.items) == len(other.items)
                and all(a.same_as(b) for a, b in zip(self.items, other.items))
                and self.fences == other.fences and self.rally == other.rally)

    @classmethod
    def from_mavlink_items(cls, items, source: str = "autopilot") -> "Mission":
        """A mission downloaded from an autopilot (MISSION_ITEM_INT rows as ``(command, frame,
        param1..4, lat_deg, lon_deg, z)``): item 0 is home, as ArduPilot keeps it; a DO_JUMP's
        param1 is an item number, as the autopilot counts them."""
        rows = list(items)
        home = None
        if rows and not (rows[0][6] == 0 and rows[0][7] == 0):
            home = (float(rows[0][6]), float(rows[0][7]), float(rows[0][8]))
        body = [Item(int(r[0]), int(r[1]), (float(r[2]), float(r[3]), float(r[4]), float(r[5])), float(r[6]),
                     float(r[7]), float(r[8]), True, k) for k, r in enumerate(rows[1:], 1)]
        m = cls(source, home, body)
        m.warnings = skipped_command_warnings(body)
        return m

    def route(self, default_speed_mps: float = 2.0, max_repeats: int = 10) -> tuple[list[RoutePoint], list[str]]:
        """The boat's reading of the items (see the module docstring), and its warnings: the
        points of ``legs`` with DO_JUMP repeats bounded to ``max_repeats``."""
        warnings: list[str] = []
        return list(self.legs(default_speed_mps, max_repeats, warnings=warnings)), warnings

    def legs(self, default_speed_mps: float = 2.0, max_repeats: int | None = 10, start_seq: int = 1,
             warnings: list[str] | None = None) -> Iterator[RoutePoint]:
        """The route points one by one, as an autopilot's AUTO meets them, from the item whose
        mission sequence number is ``start_seq`` (home is 0, the first item 1). With
        ``max_repeats`` None a DO_JUMP of repeat -1 loops for ever, as Rover's AUTO does; the
        iterator then never ends. ``warnings`` collects what the reading had to say."""
        said = warnings if warnings is not None else []
        speed = self.cruise_speed_mps or default_speed_mps
        changed = False
        jumps_left: dict[int, int] = {}
        by_jump_id = {it.jump_id: k for k, it in enumerate(self.items) if it.jump_id is not None}
        k = max(start_seq - 1, 0)
        idle = 0   # items read since the last point: a loop of jumps with no point in it never ends
        while k < len(self.items):
            idle += 1
            if idle > 100_000:
                raise MissionError("DO_JUMPs do not end", source=self.source, field="items")
            it = self.items[k]
            label = f"item {k + 1} ({C.name(it.command)})"
            if it.command == C.DO_CHANGE_SPEED:
                if it.params[1] > 0:
                    speed, changed = float(it.params[1]), True
            elif it.command in C.NAV_WITH_POSITION:
                accept = it.params[1] if it.command == C.NAV_WAYPOINT and it.params[1] > 0 else None
                hold = None
                if it.command == C.NAV_WAYPOINT and it.params[0] > 0:
                    hold = float(it.params[0])
                elif it.command == C.NAV_LOITER_TIME:
                    hold = max(0.0, float(it.params[0]))
                elif it.command == C.NAV_LOITER_TURNS:
                    radius = abs(float(it.params[2])) if math.isfinite(it.params[2]) and it.params[2] else CIRCLE_RADIUS_M
                    hold = max(0.0, float(it.params[0])) * 2.0 * math.pi * radius / speed
                elif it.command == C.NAV_LOITER_UNLIM:
                    hold = math.inf
                yield RoutePoint(it.lat_deg, it.lon_deg, speed, label, accept, hold, k + 1, changed)
                idle, changed = 0, False
                if hold == math.inf:
                    return
            elif it.command == C.NAV_RETURN_TO_LAUNCH:
                if self.home is None:
                    said.append(f"{label}: the file has no home; the boat returns to where it was armed")
                    return
                yield RoutePoint(self.home[0], self.home[1], speed, f"home ({label})", None, math.inf, k + 1, changed)
                return
            elif it.command == C.DO_JUMP:
                if not (math.isfinite(it.params[0]) and math.isfinite(it.params[1])):
                    raise MissionError("a DO_JUMP needs its target item (param1) and repeat count (param2)",
                                       source=self.source, field=label)
                target = int(it.params[0])
                if k not in jumps_left:
                    count = int(it.params[1])
                    if count < 0 and max_repeats is not None:
                        said.append(f"{label}: repeats for ever (AUTO loops as Rover does); this reading "
                                    f"is bounded to {max_repeats}")
                        count = max_repeats
                    elif max_repeats is not None and count > max_repeats:
                        said.append(f"{label}: repeat count {count} bounded to {max_repeats}")
                        count = max_repeats
                    jumps_left[k] = count
                dest = by_jump_id.get(target, target - 1 if 0 < target <= len(self.items) else None)
                if dest is None:
                    raise MissionError(f"jumps to item {target}, which does not exist", source=self.source,
                                       field=label)
                if jumps_left[k] != 0:   # -1 (only when unbounded): for ever
                    jumps_left[k] -= jumps_left[k] > 0
                    k = dest
                    continue
            k += 1
