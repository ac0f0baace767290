"""Where the daemon's mission comes from: a file given at start, or the autopilot's own,
downloaded by the mission protocol (``mission_client``) and read by the one mission
interpreter. A download that fails is begun again; a mission with no waypoint is asked
for again later. After an autopilot restart the autopilot's mission is downloaded again
(``recheck``) while the boat sails on the one she has: it may have been changed or
cleared while the autopilot was down."""

from __future__ import annotations

import dataclasses
import logging

from usv_guidance.daemon.mission_client import MissionDownload, MissionSpec, fences_from_items, mission_from_items
from usv_guidance.link.mav import mavlink
from usv_guidance.mission.model import MissionError
from usv_guidance.wording import counted

log = logging.getLogger("usv_guidance.daemon")
_NAMES = {0: "mission", 1: "fence", 2: "rally points"}


class MissionSource:
    REFUSED_RETRY_S = 5.0   # a refused mission: how often the autopilot's is downloaded again

    def __init__(self, mission: MissionSpec | None, cruise_speed_mps: float, chart=None) -> None:
        self.mission = mission
        self.chart = chart          # the static world of every mission downloaded (``charts.rules.ChartFeatures``)
        self.download: MissionDownload | None = None
        self.cruise_speed_mps = cruise_speed_mps
        self.rechecking = False     # downloading again after an autopilot restart
        self.changed = False        # the recheck found another mission (the daemon takes it and clears this)
        self.refused: MissionSpec | None = None   # the last mission refused (the chart): not taken again
        self._next_download_s = -1e18
        self._stage = 0          # which of _STAGES is being downloaded
        self._parts: dict = {}   # mission type -> the items downloaded so far
        self._why = "its restart"
        self._total_checked: int | None = None

    def take_change(self) -> bool:
        """True once after a recheck found another mission (the daemon rebuilds its guidance)."""
        changed, self.changed = self.changed, False
        return changed

    def refuse(self, ap_now_s: float) -> None:
        """The mission crosses what the chart says is no water: drop it, and download the
        autopilot's again every ``REFUSED_RETRY_S`` until a ground station has sent another."""
        self.refused, self.mission, self.download = self.mission, None, None
        self.rechecking, self._stage, self._parts = False, 0, {}
        self._next_download_s = ap_now_s + self.REFUSED_RETRY_S

    @property
    def ready(self) -> bool:
        return self.mission is not None

    @property
    def downloading(self) -> bool:
        return self.mission is None or self.rechecking

    def recheck(self, why: str = "its restart") -> None:
        """The autopilot restarted, or says its plan changed (``why``): download its mission,
        fence and rally points again, keeping these meanwhile. A mission from a file is the
        operator's: it stays."""
        if self.mission is not None and self.mission.source == "autopilot" and not self.rechecking:
            self.rechecking, self.download, self._why = True, None, why
            self._stage, self._parts = 0, {}

    def on_total(self, total: int) -> None:
        """MISSION_CURRENT's item count: a count that is not the downloaded mission's means
        another mission on the autopilot (checked once per new count)."""
        m = self.mission
        if (m is not None and m.items_count is not None and total != m.items_count
                and total != self._total_checked):
            self._total_checked = total
            self.recheck("a new mission on the autopilot")

    _STAGES = (mavlink.MAV_MISSION_TYPE_MISSION, mavlink.MAV_MISSION_TYPE_FENCE, mavlink.MAV_MISSION_TYPE_RALLY)

    def poll(self, mav, system: int, component: int, ap_now_s: float) -> tuple[list, str | None]:
        """(messages to send, a text for the operator or None): start, repeat or finish the
        download of the mission, then of the fence, then of the rally points."""
        if self.download is None and ap_now_s < self._next_download_s:
            return [], None
        mtype = self._STAGES[self._stage]
        if self.download is None or (self.download.failed and not self.download.refused):
            if self.download is not None:
                log.warning("%s download failed; retrying", _NAMES[mtype])
            self.download = MissionDownload(system, component, mission_type=mtype)
            return self.download.start(mav, ap_now_s), None
        out = [] if self.download.refused else self.download.poll(mav, ap_now_s)
        if not (self.download.done or self.download.refused):
            return out, None
        if self.download.refused:
            log.info("the autopilot keeps no %s (it refused the download)", _NAMES[mtype])
        self._parts[mtype] = [] if self.download.refused else self.download.ordered()
        if self._stage == 0:
            spec, warnings = mission_from_items(self._parts[mtype], self.cruise_speed_mps)
            for w in warnings:
                log.warning("autopilot's mission: %s", w)
            if spec is None and not self.rechecking:
                log.warning("the autopilot's mission has no waypoints; asking again in a while")
                self.download, self._parts = None, {}
                return out, None
            if spec is None:       # cleared while it was down, or since: the boat goes on with what she has
                self.rechecking, self.download, self._parts = False, None, {}
                return out, f"the autopilot's mission is empty across {self._why}: sailing on with the one she has"
        if self._stage < len(self._STAGES) - 1:
            self._stage, self.download = self._stage + 1, None
            return out + self.poll(mav, system, component, ap_now_s)[0], None
        return out, self._finish(ap_now_s)

    def _finish(self, ap_now_s: float) -> str | None:
        """All three downloaded: the mission as the autopilot keeps it now."""
        spec, _ = mission_from_items(self._parts[self._STAGES[0]], self.cruise_speed_mps)
        text = None
        try:
            fences, rally = fences_from_items(self._parts[self._STAGES[1]], self._parts[self._STAGES[2]])
        except MissionError as err:
            fences, rally = None, ()
            text = f"the autopilot's fence cannot be read ({err}): sailing without it"
        spec = dataclasses.replace(spec, fences=fences, rally_deg=rally, world_known=fences is not None and not fences.empty)
        self.download, self._stage, self._parts = None, 0, {}
        fence_text = "" if not spec.fenced else (
            f", fence: {len(fences.inclusion_polygons) + len(fences.inclusion_circles)} inclusion and "
            f"{counted(len(fences.exclusion_polygons) + len(fences.exclusion_circles), 'exclusion zone')}")
        rally_text = f", {counted(len(rally), 'rally point')}" if rally else ""
        if self.rechecking:
            self.rechecking = False
            if spec == self.mission:
                return text or f"mission unchanged across {self._why}"
            self.mission, self.changed = spec, True
            return (f"the autopilot's mission changed across {self._why}: {counted(len(spec.waypoints_deg), 'waypoint')}"
                    f"{fence_text}{rally_text}, picked up at the nearest leg")
        if self.refused is not None and spec == self.refused:     # still the one refused: wait for another
            self._next_download_s = ap_now_s + self.REFUSED_RETRY_S
            return None
        self.mission = spec
        return text or f"mission: {counted(len(spec.waypoints_deg), 'waypoint')} from the autopilot{fence_text}{rally_text}"

    def on_message(self, mav, msg, ap_now_s: float) -> list:
        """MISSION_COUNT, MISSION_ITEM_INT and MISSION_ACK during a download; the replies."""
        if self.download is None or not self.downloading:
            return []
        return self.download.on_message(mav, msg, ap_now_s)
