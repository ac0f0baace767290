"""Download the autopilot's mission (MAVLink mission protocol, client side).

MISSION_REQUEST_LIST -> MISSION_COUNT -> MISSION_REQUEST_INT(seq) ->
MISSION_ITEM_INT(seq) ... -> MISSION_ACK. A request that gets no answer is
repeated after ``retry_s`` seconds (of the caller's clock), at most ``retries``
times, then the download fails and is started again later.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from usv_guidance.daemon.mav import mavlink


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


@dataclass
class MissionDownload:
    target_system: int
    target_component: int
    retry_s: float = 1.5
    retries: int = 5
    count: int | None = None
    items: dict = field(default_factory=dict)
    done: bool = False
    failed: bool = False
    _last_request_s: float = -1e9
    _tries: int = 0

    def start(self, mav, now_s: float):
        self._last_request_s = now_s
        self._tries = 1
        return [mav.mission_request_list_encode(self.target_system, self.target_component,
                                                mavlink.MAV_MISSION_TYPE_MISSION)]

    def _request_next(self, mav, now_s: float):
        self._last_request_s = now_s
        if self.count is None:
            return [mav.mission_request_list_encode(self.target_system, self.target_component,
                                                    mavlink.MAV_MISSION_TYPE_MISSION)]
        missing = next(s for s in range(self.count) if s not in self.items)
        return [mav.mission_request_int_encode(self.target_system, self.target_component, missing,
                                               mavlink.MAV_MISSION_TYPE_MISSION)]

    def on_message(self, mav, msg, now_s: float):
        """Feed a message; returns the messages to send in answer."""
        kind = msg.get_type()
        if self.done or self.failed:
            return []
        if kind == "MISSION_COUNT" and getattr(msg, "mission_type", 0) == mavlink.MAV_MISSION_TYPE_MISSION:
            self.count = int(msg.count)
            self._tries = 0
            if self.count == 0:
                return self._finish(mav)
            return self._request_next(mav, now_s)
        if kind == "MISSION_ITEM_INT" and self.count is not None and 0 <= msg.seq < self.count:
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
                                       mavlink.MAV_MISSION_TYPE_MISSION)]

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


def waypoints_from_items(items: list[MissionItem]) -> tuple[tuple[float, float] | None, list[tuple[float, float]], float | None]:
    """(home, waypoints, speed) from a downloaded mission, the ArduPilot way: item 0 is home;
    NAV_WAYPOINT items are the route; the last DO_CHANGE_SPEED before the first waypoint sets the speed."""
    home = (items[0].lat_deg, items[0].lon_deg) if items else None
    wps: list[tuple[float, float]] = []
    speed = None
    for it in items[1:]:
        if it.command == mavlink.MAV_CMD_NAV_WAYPOINT and not (it.lat_deg == 0 and it.lon_deg == 0):
            wps.append((it.lat_deg, it.lon_deg))
        elif it.command == mavlink.MAV_CMD_DO_CHANGE_SPEED and it.param2 > 0 and speed is None:
            speed = float(it.param2)
    return home, wps, speed
