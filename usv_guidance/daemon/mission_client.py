"""The daemon's mission: ``MissionSpec``, and its download from the autopilot (MAVLink
mission protocol, client side), read by the one mission interpreter (``Mission.route``).

MISSION_REQUEST_LIST -> MISSION_COUNT -> MISSION_REQUEST_INT(seq) ->
MISSION_ITEM_INT(seq) ... -> MISSION_ACK. A request that gets no answer is
repeated after ``retry_s`` seconds (of the caller's clock), at most ``retries``
times, then the download fails and is started again later.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from usv_guidance.link.mav import mavlink
from usv_guidance.grid import OccupancyGrid


@dataclass(frozen=True)
class MissionItem:
    seq: int
    frame: int
    command: int
    param1: float
    param2: float
    param3: float
    param4: float
    lat_deg: float
    lon_deg: float
    z: float


@dataclass(frozen=True)
class MissionSpec:
    """A mission in geodetic terms plus, optionally, the chart as an occupancy grid in its local frame."""

    origin_deg: tuple[float, float]
    waypoints_deg: tuple[tuple[float, float], ...]
    speed_mps: float | None = None
    grid: OccupancyGrid | None = field(default=None, compare=False)
    source: str = "autopilot"
    speeds_mps: tuple[float | None, ...] | None = None   # per waypoint, the leg's speed
    holds_s: tuple[float | None, ...] | None = None      # per waypoint, how long to hold there
    acceptances_m: tuple[float | None, ...] | None = None  # per waypoint, its own acceptance radius (param2)
    seqs: tuple[int, ...] | None = None   # per waypoint, its item number in the autopilot's mission (downloaded)
    items_count: int | None = field(default=None, compare=False)   # downloaded: its items after home, as
                                                                    # MISSION_CURRENT.total counts them
    fences: object = None   # mission.model.Fences downloaded from the autopilot (mission type 1), or None
    rally_deg: tuple[tuple[float, float, float], ...] = ()   # its rally points (type 2): lat, lon, alt
    home_deg: tuple[float, float] | None = None   # where the first leg starts, if not at origin_deg (a scenario's start)
    # the static world is known: a scenario's grid, a plan's fences or a nautical chart (daemon.water)
    world_known: bool = field(default=False, compare=False)

    @property
    def fenced(self) -> bool:
        """The autopilot's fence holds a polygon or a circle."""
        return self.fences is not None and not self.fences.empty


@dataclass
class MissionDownload:
    """One download of one mission type: the mission (0), the fence (1) or the rally points (2).
    An autopilot that does not keep the type answers MISSION_ACK with an error: the download
    has failed (``refused``), and is not asked again."""

    target_system: int
    target_component: int
    retry_s: float = 1.5
    retries: int = 5
    mission_type: int = mavlink.MAV_MISSION_TYPE_MISSION
    count: int | None = None
    items: dict = field(default_factory=dict)
    done: bool = False
    failed: bool = False
    refused: bool = False
    _last_request_s: float = -1e9
    _tries: int = 0

    def start(self, mav, now_s: float):
        self._last_request_s = now_s
        self._tries = 1
        return [mav.mission_request_list_encode(self.target_system, self.target_component, self.mission_type)]

    def _request_next(self, mav, now_s: float):
        self._last_request_s = now_s
        if self.count is None:
            return [mav.mission_request_list_encode(self.target_system, self.target_component, self.mission_type)]
        missing = next(s for s in range(self.count) if s not in self.items)
        return [mav.mission_request_int_encode(self.target_system, self.target_component, missing,
                                               self.mission_type)]

    def on_message(self, mav, msg, now_s: float):
        """Feed a message; returns the messages to send in answer."""
        kind = msg.get_type()
        if self.done or self.failed:
            return []
        mine = getattr(msg, "mission_type", 0) == self.mission_type
        if (kind == "MISSION_ACK" and mine and msg.type != mavlink.MAV_MISSION_ACCEPTED
                and msg.target_system == mav.srcSystem and msg.target_component == mav.srcComponent):
            self.failed = self.refused = True     # e.g. MAV_MISSION_UNSUPPORTED: it keeps no such items
            return []
        if kind == "MISSION_COUNT" and mine:
            self.count = int(msg.count)
            self._tries = 0
            if self.count == 0:
                return self._finish(mav)
            return self._request_next(mav, now_s)
        if kind == "MISSION_ITEM_INT" and mine and self.count is not None and 0 <= msg.seq < self.count:
            self.items[msg.seq] = MissionItem(msg.seq, msg.frame, msg.command, msg.param1, msg.param2, msg.param3,
                                              msg.param4, msg.x / 1e7, msg.y / 1e7, msg.z)
            self._tries = 0
            if len(self.items) == self.count:
                return self._finish(mav)
            return self._request_next(mav, now_s)
        return []

    def _finish(self, mav):
        self.done = True
        return [mav.mission_ack_encode(self.target_system, self.target_component, mavlink.MAV_MISSION_ACCEPTED,
                                       self.mission_type)]

    def poll(self, mav, now_s: float):
        """Repeat a request that was not answered in time."""
        if self.done or self.failed or now_s - self._last_request_s < self.retry_s:
            return []
        self._tries += 1
        if self._tries > self.retries:
            self.failed = True
            return []
        return self._request_next(mav, now_s)

    def ordered(self) -> list[MissionItem]:
        return [self.items[s] for s in sorted(self.items)]


def fences_from_items(fence: list[MissionItem], rally: list[MissionItem]):
    """(Fences, rally points) from the fence and rally items an autopilot served, read as a
    WPL file's fence rows are (``mission.fence_items``); bad items are a MissionError naming
    the item."""
    from usv_guidance.mission.fence_items import fences_from_rows

    rows = [(f"fence item {it.seq}", k, it.command, it.param1, it.lat_deg, it.lon_deg, it.z) for k, it in enumerate(fence)]
    fences, _ = fences_from_rows(rows, "the autopilot's fence") if rows else (None, [])
    rows = [(f"rally item {it.seq}", k, it.command, it.param1, it.lat_deg, it.lon_deg, it.z) for k, it in enumerate(rally)]
    _, points = fences_from_rows(rows, "the autopilot's rally points") if rows else (None, [])
    from usv_guidance.mission.model import Fences

    return fences or Fences(), tuple(points)


def mission_from_items(items: list[MissionItem], default_speed_mps: float):
    """(MissionSpec or None, warnings) from a downloaded mission, read by the one mission
    interpreter (``Mission.route``): DO_CHANGE_SPEED wherever it stands, holds (finite
    loiters included), DO_JUMPs, skipped commands. None when no waypoint is left to sail."""
    from usv_guidance.mission.model import Mission

    m = Mission.from_mavlink_items([(it.command, it.frame, it.param1, it.param2, it.param3, it.param4, it.lat_deg,
                                     it.lon_deg, it.z) for it in items])
    route, warnings = m.route(default_speed_mps)
    if not route:
        return None, m.warnings + warnings
    origin = m.home[:2] if m.home is not None else (route[0].lat_deg, route[0].lon_deg)
    spec = MissionSpec(origin, tuple((p.lat_deg, p.lon_deg) for p in route), route[0].speed_mps,
                       speeds_mps=tuple(p.speed_mps for p in route), holds_s=tuple(p.hold_s for p in route),
                       acceptances_m=tuple(p.acceptance_m for p in route), seqs=tuple(p.seq for p in route),
                       items_count=max(len(items) - 1, 0))
    return spec, m.warnings + warnings
