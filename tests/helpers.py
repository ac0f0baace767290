"""Assertions on simulated tracks shared by the tests."""

from __future__ import annotations

from usv_guidance.geometry import wrap_deg_180


def heading_changes_during(run, t_start: float, t_end: float) -> list[float]:
    """Signed heading changes (deg, + = starboard) relative to the heading at ``t_start``."""
    rows = [r for r in run.track if t_start <= r[0] <= t_end]
    h0 = rows[0][3]
    return [float(wrap_deg_180(r[3] - h0)) for r in rows]


def encounter_window(run, other: str) -> tuple[float, float]:
    """Start and end time of the first encounter of ``run`` with ``other``."""
    starts = [e["t_s"] for e in run.encounters if e["other"] == other and e["event"] == "start"]
    ends = [e["t_s"] for e in run.encounters if e["other"] == other and e["event"] == "end"]
    t0 = starts[0]
    t1 = next((t for t in ends if t >= t0), run.track[-1][0])
    return t0, t1


def track_never_touches_rocks(run, grid) -> bool:
    pts = [(r[1], r[2]) for r in run.track]
    return all(grid.segment_free(a, b) for a, b in zip(pts, pts[1:]) if a != b)
