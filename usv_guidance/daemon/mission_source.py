"""Where the daemon's mission comes from: a file given at start, or the autopilot's own,
downloaded by the mission protocol (``mission_client``) and read by the one mission
interpreter. A download that fails is begun again; a mission with no waypoint is asked
for again later. After an autopilot restart the autopilot's mission is downloaded again
(``recheck``) while the boat sails on the one she has: it may have been changed or
cleared while the autopilot was down."""

from __future__ import annotations

import logging

from usv_guidance.daemon.mission_client import MissionDownload, MissionSpec, mission_from_items

log = logging.getLogger("usv_guidance.daemon")


class MissionSource:
    REFUSED_RETRY_S = 5.0   # a refused mission: how often the autopilot's is downloaded again

    def __init__(self, mission: MissionSpec | None, cruise_speed_mps: float) -> None:
        self.mission = mission
        self.download: MissionDownload | None = None
        self.cruise_speed_mps = cruise_speed_mps
        self.rechecking = False     # downloading again after an autopilot restart
        self.changed = False        # the recheck found another mission (the daemon takes it and clears this)
        self.refused: MissionSpec | None = None   # the last mission refused (the chart): not taken again
        self._next_download_s = -1e18

    def refuse(self, ap_now_s: float) -> None:
        """The mission crosses what the chart says is no water: drop it, and download the
        autopilot's again every ``REFUSED_RETRY_S`` until a ground station has sent another."""
        self.refused, self.mission, self.download = self.mission, None, None
        self.rechecking = False
        self._next_download_s = ap_now_s + self.REFUSED_RETRY_S

    @property
    def ready(self) -> bool:
        return self.mission is not None

    @property
    def downloading(self) -> bool:
        return self.mission is None or self.rechecking

    def recheck(self) -> None:
        """The autopilot restarted: download its mission again, keeping this one meanwhile.
        A mission from a file is the operator's: it stays."""
        if self.mission is not None and self.mission.source == "autopilot":
            self.rechecking, self.download = True, None

    def poll(self, mav, system: int, component: int, ap_now_s: float) -> tuple[list, str | None]:
        """(messages to send, a text for the operator or None): start, repeat or finish the download."""
        if self.download is None and ap_now_s < self._next_download_s:
            return [], None
        if self.download is None or self.download.failed:
            if self.download is not None:
                log.warning("mission download failed; retrying")
            self.download = MissionDownload(system, component)
            return self.download.start(mav, ap_now_s), None
        out = self.download.poll(mav, ap_now_s)
        if not self.download.done:
            return out, None
        spec, warnings = mission_from_items(self.download.ordered(), self.cruise_speed_mps)
        for w in warnings:
            log.warning("autopilot's mission: %s", w)
        if self.rechecking:
            self.rechecking = False
            if spec == self.mission:
                return out, "mission unchanged across the autopilot's restart"
            if spec is None:    # cleared while it was down: the boat goes on with what she has
                return out, "the autopilot's mission is empty after its restart: sailing on with the one downloaded before"
            self.mission, self.changed = spec, True
            return out, (f"the autopilot's mission changed across its restart: {len(spec.waypoints_deg)} waypoints, "
                         "picked up at the nearest leg")
        if spec is None:
            log.warning("the autopilot's mission has no waypoints; asking again in a while")
            self.download = None
            return out, None
        if self.refused is not None and spec == self.refused:     # still the one refused: wait for another
            self.download, self._next_download_s = None, ap_now_s + self.REFUSED_RETRY_S
            return out, None
        self.mission = spec
        return out, f"mission: {len(spec.waypoints_deg)} waypoints from the autopilot"

    def on_message(self, mav, msg, ap_now_s: float) -> list:
        """MISSION_COUNT and MISSION_ITEM_INT during a download; the replies."""
        if self.download is None or not self.downloading:
            return []
        return self.download.on_message(mav, msg, ap_now_s)
