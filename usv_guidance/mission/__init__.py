"""Missions: QGroundControl ``.plan`` and ``QGC WPL 110`` files in, ``.plan`` out; fences
as obstacles on the planner's grid; the global path between waypoints (Step 3)."""

from __future__ import annotations

from pathlib import Path

from usv_guidance.mission.model import Circle, Fences, Item, Mission, MissionError, RoutePoint, read_mission_text
from usv_guidance.mission.qgc_plan import load_plan, parse_plan, save_plan
from usv_guidance.mission.wpl import load_wpl, parse_wpl


def load_mission(path: str | Path) -> Mission:
    """A ``.plan`` (JSON) or a ``QGC WPL 110`` file, told apart by content (a ``.plan`` name
    is always read as JSON, so that a broken one says what is wrong with its JSON)."""
    path = Path(path)
    text = read_mission_text(path)
    head = text.lstrip()[:20]
    if head.startswith("{") or path.suffix.lower() == ".plan":
        return parse_plan(text, str(path))
    if head.startswith("QGC WPL") or head.startswith("RALLY"):
        return parse_wpl(text, str(path))
    if not head:
        raise MissionError("the file is empty", source=str(path))
    raise MissionError("neither a QGroundControl .plan (JSON) nor a QGC WPL 110 file", source=str(path), field="line 1")


__all__ = ["Circle", "Fences", "Item", "Mission", "MissionError", "RoutePoint", "load_mission", "load_plan",
           "load_wpl", "parse_plan", "parse_wpl", "save_plan"]
