"""Foxglove, live and logged: the ``scene`` messages over a foxglove-sdk WebSocket server (the
Foxglove app connects to ``ws://HOST:PORT``) and into an MCAP file, on the same channels.

``FoxgloveSink(mcap_path=..., serve=(host, port))`` opens either or both; ``step`` publishes one
control step, ``static`` the mission and the chart, ``say`` a text, ``truth`` the simulator's
vessels. Every message is stamped with the caller's time in nanoseconds (``log_time``): the
daemon's is the Unix time of its step, the simulator's a fixed start plus its own clock, so a
recording replays at its own pace.

A live client that connects late has missed the mission and the chart: ``static`` is sent again
every ``STATIC_EVERY_S`` (30 s) by the caller's clock, and a recording holds them that often.
The ``/tracks/map`` circles are drawn at most once a second of the caller's time.
"""

from __future__ import annotations

import math

import foxglove
from foxglove.channels import GeoJsonChannel, LocationFixChannel, LogChannel, PoseInFrameChannel
from foxglove.messages import (GeoJson, LocationFix, LocationFixPositionCovarianceType, Log, LogLevel, Pose,
                               PoseInFrame, Quaternion, Timestamp, Vector3)

from usv_guidance.view import scene

STATIC_EVERY_S = 30.0
MAP_EVERY_S = 1.0
LEVELS = {"emergency": LogLevel.Fatal, "critical": LogLevel.Fatal, "error": LogLevel.Error,
          "warning": LogLevel.Warning, "notice": LogLevel.Info, "info": LogLevel.Info, "debug": LogLevel.Debug}

_OBJECT = {"type": "object"}
SCHEMAS = {
    "/tracks": {"type": "object", "title": "usv_guidance.tracks", "properties": {
        "t_s": {"type": "number"}, "tracks": {"type": "array", "items": _OBJECT}}},
    "/encounters": {"type": "object", "title": "usv_guidance.encounters", "properties": {
        "t_s": {"type": "number"}, "encounters": {"type": "array", "items": _OBJECT}}},
    "/decision": {"type": "object", "title": "usv_guidance.decision", "properties": {
        "t_s": {"type": "number"}, "mode": {"type": "string"}, "heading_deg": {"type": ["number", "null"]},
        "speed_mps": {"type": ["number", "null"]}, "rule": {"type": "string"}, "reason": {"type": "string"},
        "terms": _OBJECT, "candidates": {"type": "array", "items": _OBJECT}}},
}


def _stamp(t_ns: int) -> Timestamp:
    return Timestamp(sec=t_ns // 1_000_000_000, nsec=t_ns % 1_000_000_000)


class FoxgloveSink:
    def __init__(self, mcap_path=None, serve: tuple[str, int] | None = None, name: str = "usv-guidance") -> None:
        self.ctx = foxglove.Context()
        self.writer = foxglove.open_mcap(str(mcap_path), allow_overwrite=True, context=self.ctx) if mcap_path else None
        self.server = None
        if serve is not None:
            self.server = foxglove.start_server(name=name, host=serve[0], port=serve[1], context=self.ctx)
        c = self.ctx
        self.fix = LocationFixChannel("/own/fix", context=c)
        self.pose = PoseInFrameChannel("/own/pose", context=c)
        self.json = {topic: foxglove.Channel(topic, schema=schema, context=c) for topic, schema in SCHEMAS.items()}
        self.geo = {topic: GeoJsonChannel(topic, context=c) for topic in ("/tracks/map", "/mission", "/chart", "/truth")}
        self.log = LogChannel("/log", context=c)
        self._static_at_s = -math.inf
        self._map_at_s = -math.inf
        self._static_args = None

    @property
    def port(self) -> int | None:
        """The live server's port (the one asked for, or the one given for port 0)."""
        return self.server.port if self.server is not None else None

    def step(self, t_ns: int, t_s: float, frame, own, own_lat_lon, traffic, sp, planner, safe_distance_m: float,
             sources_of=None, ellipse_of=None) -> None:
        """One control step: where she is, what she tracks, the open encounters and the decision."""
        stamp = _stamp(t_ns)
        heading = math.radians(own.heading_deg)
        ve, vn = own.speed_mps * math.sin(heading), own.speed_mps * math.cos(heading)
        self.fix.log(LocationFix(timestamp=stamp, frame_id="own", latitude=own_lat_lon[0], longitude=own_lat_lon[1],
                                 altitude=0.0, position_covariance=[0.0] * 9,
                                 position_covariance_type=LocationFixPositionCovarianceType.Unknown,
                                 heading=heading, velocity=Vector3(x=ve, y=vn, z=0.0)), log_time=t_ns)
        yaw = math.radians(90.0 - own.heading_deg)          # ENU: from east, anticlockwise
        self.pose.log(PoseInFrame(timestamp=stamp, frame_id="local", pose=Pose(
            position=Vector3(x=own.east_m, y=own.north_m, z=0.0),
            orientation=Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2.0), w=math.cos(yaw / 2.0)))), log_time=t_ns)
        tracks = scene.tracks_payload(frame, traffic, t_s, sources_of, ellipse_of)
        self.json["/tracks"].log(tracks, log_time=t_ns)
        if t_s - self._map_at_s >= MAP_EVERY_S:
            self._map_at_s = t_s
            self.geo["/tracks/map"].log(GeoJson(geojson=scene.tracks_geojson(frame, tracks, safe_distance_m)),
                                        log_time=t_ns)
        book = getattr(planner, "book", None)
        self.json["/encounters"].log(scene.encounters_payload(book, t_s), log_time=t_ns)
        self.json["/decision"].log(scene.decision_payload(sp, getattr(planner, "last_decision", None), t_s),
                                   log_time=t_ns)
        if self._static_args is not None and t_s - self._static_at_s >= STATIC_EVERY_S:
            self._send_static(t_ns, t_s)

    def static(self, t_ns: int, t_s: float, frame, start_m, waypoints_m, grid) -> None:
        """The mission's legs and the chart; sent now and again every ``STATIC_EVERY_S``."""
        self._static_args = (scene.mission_geojson(frame, start_m, waypoints_m), scene.chart_geojson(frame, grid))
        self._send_static(t_ns, t_s)

    def _send_static(self, t_ns: int, t_s: float) -> None:
        self._static_at_s = t_s
        mission, chart = self._static_args
        self.geo["/mission"].log(GeoJson(geojson=mission), log_time=t_ns)
        self.geo["/chart"].log(GeoJson(geojson=chart), log_time=t_ns)

    def say(self, t_ns: int, text: str, severity: str = "info", name: str = "usv-guidance") -> None:
        self.log.log(Log(timestamp=_stamp(t_ns), level=LEVELS.get(severity, LogLevel.Info), message=text, name=name),
                     log_time=t_ns)

    def truth(self, t_ns: int, frame, traffic) -> None:
        self.geo["/truth"].log(GeoJson(geojson=scene.truth_geojson(frame, traffic)), log_time=t_ns)

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()
            self.writer = None
        if self.server is not None:
            self.server.stop()
            self.server = None


def parse_serve(text: str) -> tuple[str, int]:
    """``[HOST:]PORT`` -> (host, port): 127.0.0.1 unless a host is given (``--foxglove``)."""
    host, _, port = text.rpartition(":")
    try:
        number = int(port)
    except ValueError:
        number = -1
    if not 0 <= number < 65536:
        from usv_guidance.errors import UsvGuidanceError

        raise UsvGuidanceError(f"{text!r} is not [HOST:]PORT (a port 0-65535; 0: any free one)", field="--foxglove")
    return host or "127.0.0.1", number

