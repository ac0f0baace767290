"""The mission protocol server of the stand-in autopilot (``autopilot.Autopilot`` inherits it):
upload, download, clear and set current, for the mission (type 0; item 0 is home, as
ArduPilot keeps it), the geofence (type 1, ``sitl_bridge.fence``) and the rally points (type
2), with a retry of an item that did not come. It keeps its items on the autopilot
(``mission``, ``fence_items``, ``rally_items``, ``geofence``) and answers with its encoder
(``mav``)."""

from __future__ import annotations

from dataclasses import dataclass

from sitl_bridge.fence import FenceError, Geofence
from usv_guidance.link.mav import mavlink

MISSION_RETRY_S = 1.5


@dataclass(frozen=True)
class Item:
    """A stored mission item, exactly as MISSION_ITEM_INT carries it."""

    seq: int
    frame: int
    command: int
    current: int
    autocontinue: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int
    y: int
    z: float

    def to_msg(self, mav, target_system: int, target_component: int, mission_type: int = 0):
        return mav.mission_item_int_encode(target_system, target_component, self.seq, self.frame, self.command,
                                           self.current, self.autocontinue, self.param1, self.param2, self.param3,
                                           self.param4, self.x, self.y, self.z, mission_type)


class MissionServer:
    MISSION_TYPES = {mavlink.MAV_MISSION_TYPE_MISSION: "Mission", mavlink.MAV_MISSION_TYPE_FENCE: "Fence",
                     mavlink.MAV_MISSION_TYPE_RALLY: "Rally"}

    def items_of(self, mtype: int) -> list[Item]:
        """The stored items of a mission type: the mission (item 0 home), the fence or the rally points."""
        if mtype == mavlink.MAV_MISSION_TYPE_FENCE:
            return self.fence_items
        if mtype == mavlink.MAV_MISSION_TYPE_RALLY:
            return self.rally_items
        return self.mission

    def _store(self, mtype: int, items: list[Item]) -> int:
        """Keep uploaded (or cleared) items; the MISSION_ACK result (a fence that makes no
        fences is refused, and the old one kept)."""
        A = mavlink
        if mtype == A.MAV_MISSION_TYPE_FENCE:
            try:
                self.geofence = Geofence.from_items(items, self.frame)
            except FenceError as err:
                self.say(f"Fence: {err}"[:50], A.MAV_SEVERITY_WARNING)
                return A.MAV_MISSION_INVALID
            self.fence_items = items
            self.fence_breached = False
        elif mtype == A.MAV_MISSION_TYPE_RALLY:
            self.rally_items = items
        else:
            self.mission = items or [self._home_item()]
            self.set_current(1 if len(self.mission) > 1 else 0)
        return A.MAV_MISSION_ACCEPTED

    def _mission(self, msg, link: int, t_s: float) -> list:
        kind = msg.get_type()
        A = mavlink
        mtype = getattr(msg, "mission_type", 0)
        src_sys, src_comp = msg.get_srcSystem(), msg.get_srcComponent()
        ack = lambda result: [self.mav.mission_ack_encode(src_sys, src_comp, result, mtype)]   # noqa: E731
        if kind != "MISSION_SET_CURRENT" and mtype not in self.MISSION_TYPES:
            return ack(A.MAV_MISSION_UNSUPPORTED)
        items = self.items_of(mtype)
        if kind == "MISSION_REQUEST_LIST":
            return [self.mav.mission_count_encode(src_sys, src_comp, len(items), mtype)]
        if kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            if not 0 <= msg.seq < len(items):
                return ack(A.MAV_MISSION_INVALID_SEQUENCE)
            return [items[msg.seq].to_msg(self.mav, src_sys, src_comp, mtype)]
        if kind == "MISSION_CLEAR_ALL":
            return ack(self._store(mtype, []))
        if kind == "MISSION_COUNT":
            if msg.count == 0:
                return ack(self._store(mtype, []))
            self._upload = {"count": int(msg.count), "items": {}, "link": link, "peer": (src_sys, src_comp),
                            "asked_s": t_s, "tries": 1, "type": mtype}
            return [self.mav.mission_request_int_encode(src_sys, src_comp, 0, mtype)]
        if kind in ("MISSION_ITEM_INT", "MISSION_ITEM") and msg.current == 2 and mtype == A.MAV_MISSION_TYPE_MISSION:
            lat, lon = (msg.x / 1e7, msg.y / 1e7) if kind == "MISSION_ITEM_INT" else (msg.x, msg.y)
            ok = msg.command == A.MAV_CMD_NAV_WAYPOINT and self.go_to(lat, lon)   # "guided LAT LON": go there now
            return ack(A.MAV_MISSION_ACCEPTED if ok else A.MAV_MISSION_ERROR)
        if kind in ("MISSION_ITEM_INT", "MISSION_ITEM") and self._upload is not None:
            up = self._upload
            if mtype != up["type"] or not 0 <= msg.seq < up["count"]:
                return []
            if kind == "MISSION_ITEM_INT":
                x, y = int(msg.x), int(msg.y)
            else:
                x, y = int(round(msg.x * 1e7)), int(round(msg.y * 1e7))
            up["items"][msg.seq] = Item(msg.seq, msg.frame, msg.command, msg.current, msg.autocontinue, msg.param1,
                                        msg.param2, msg.param3, msg.param4, x, y, msg.z)
            up["asked_s"], up["tries"] = t_s, 1
            if len(up["items"]) == up["count"]:
                self._upload = None
                result = self._store(mtype, [up["items"][s] for s in range(up["count"])])
                if result == A.MAV_MISSION_ACCEPTED:
                    self.say(f"{self.MISSION_TYPES[mtype]} received: {up['count']} items")
                return ack(result)
            nxt = next(s for s in range(up["count"]) if s not in up["items"])
            return [self.mav.mission_request_int_encode(src_sys, src_comp, nxt, mtype)]
        if kind == "MISSION_SET_CURRENT" and 0 <= msg.seq < len(self.mission):
            self.set_current(int(msg.seq))
            return [self._mission_current()]
        return []

    def poll_upload(self, t_s: float) -> list:
        """Ask again for a mission item that did not arrive in time."""
        up = self._upload
        if up is None or t_s - up["asked_s"] < MISSION_RETRY_S:
            return []
        up["tries"] += 1
        up["asked_s"] = t_s
        if up["tries"] > 5:
            self._upload = None
            self.say(f"{self.MISSION_TYPES[up['type']]} upload timed out", mavlink.MAV_SEVERITY_WARNING)
            return []
        nxt = next(s for s in range(up["count"]) if s not in up["items"])
        return [(up["link"], self.mav.mission_request_int_encode(*up["peer"], nxt, up["type"]))]
