"""Plots of a simulated run (matplotlib, Agg backend, PNG): who went where, who gave way.

Drawn: the grid's obstacles, each vessel's track (dots every 5 s), start and
goal, the safe-distance circles around both vessels at each pair's closest
approach, and a marker with the COLREGS action where each encounter started.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

from usv_guidance.sim.world import SimResult  # noqa: E402
from usv_guidance.wording import counted  # noqa: E402

_COLOURS = ["tab:green", "goldenrod", "tab:blue", "tab:red", "tab:purple", "tab:brown", "tab:pink", "tab:cyan"]


@dataclass(frozen=True)
class TrackView:
    """What the plot needs of one vessel: a label, the track rows [t, e, n, ...], start, goal, encounters."""

    label: str
    track: list
    goal_m: tuple[float, float] | None = None
    encounters: tuple = ()
    waypoints_m: tuple = ()


def plot_result(result: SimResult, out_png: str | Path, *, extra_paths: dict | None = None) -> Path:
    """Write the run's plot to ``out_png``; ``extra_paths`` maps a label to an [[e, n], ...] polyline."""
    views = []
    for run in result.vessels:
        status = "arrived" if run.arrived else ("COLLIDED" if run.collided else ("GROUNDED" if run.grounded else (
            "under way" if not run.guided else run.last_mode)))
        views.append(TrackView(f"{run.spec.name} ({run.guidance_name}): {status}", run.track, run.spec.goal_m,
                               tuple(run.encounters), tuple(run.spec.waypoints_m)))
    closest = [(i, j, sep, t, pa, pb) for (i, j), (sep, t, pa, pb) in result.closest.items()]
    sep = result.min_separation_m
    sep_txt = f"{sep:.2f} m" if math.isfinite(sep) else "n/a"
    title = (f"{result.scenario.name}: {counted(result.collisions, 'collision')}, min separation {sep_txt} "
             f"(safe distance {result.scenario.safe_distance_m:g} m)")
    spec = result.scenario.grid
    if spec.chart is not None:
        title += f"; dark: no water for her draft, grey: the {spec.chart.margin_m:g} m margin and clearance"
    return plot_tracks(spec.build(), views, closest, result.scenario.safe_distance_m, title, out_png,
                       extra_paths=extra_paths, hard=spec.build_hard() if spec.has_margin else None)


def plot_tracks(grid, views: list[TrackView], closest, safe_distance_m: float, title: str, out_png: str | Path,
                *, extra_paths: dict | None = None, hard=None) -> Path:
    """The drawing itself: obstacles, tracks, closest approaches ``(i, j, sep, t, pa, pb)``, encounters.
    With ``hard`` (the grid a vessel grounds on, a chart's), the planner's extra cells are lighter."""
    import numpy as np

    w_m, h_m = grid.size_m
    ox, oy = grid.origin_m
    aspect = h_m / w_m if w_m else 1.0
    fig, ax = plt.subplots(figsize=(8, max(4.0, min(12.0, 8 * aspect)) + 0.6), dpi=110)
    shade = grid.occupied if hard is None else np.where(hard.occupied, 1.0, np.where(grid.occupied, 0.45, 0.0))
    ax.imshow(shade.T, origin="lower", extent=(ox, ox + w_m, oy, oy + h_m), cmap="Greys", vmin=0, vmax=1.4,
              interpolation="nearest")
    if grid.width <= 60 and grid.height <= 60:
        ax.set_xticks([ox + i * grid.cell_size_m for i in range(grid.width + 1)], minor=True)
        ax.set_yticks([oy + i * grid.cell_size_m for i in range(grid.height + 1)], minor=True)
        ax.grid(which="minor", color="0.9", linewidth=0.5)
    m = safe_distance_m
    t_end = max((v.track[-1][0] for v in views if v.track), default=0.0)
    dot_s = 5.0 if t_end <= 300 else 60.0  # a dot every 5 s (a minute on long runs)
    for k, v in enumerate(views):
        colour = _COLOURS[k % len(_COLOURS)]
        xs = [row[1] for row in v.track]
        ys = [row[2] for row in v.track]
        if not xs:
            continue
        ax.plot(xs, ys, "-", color=colour, lw=2, label=v.label)
        dots = [row for row in v.track if abs(row[0] / dot_s - round(row[0] / dot_s)) < 1e-6]
        ax.plot([r[1] for r in dots], [r[2] for r in dots], ".", color=colour, ms=5)
        ax.plot(xs[0], ys[0], "o", color=colour, ms=8, mec="k")
        for wp in v.waypoints_m:
            ax.plot(*wp, "P", color=colour, ms=9, mec="k")
        if v.goal_m is not None:
            ax.plot(*v.goal_m, "*", color=colour, ms=14, mec="k")
        for ev in v.encounters:
            if ev["event"] != "start":
                continue
            ax.plot(ev["east_m"], ev["north_m"], "D", color=colour, mec="k", ms=7)
            ax.annotate(f"{ev['type']}\n{ev['action']}", (ev["east_m"], ev["north_m"]), textcoords="offset points",
                        xytext=(6, -14), fontsize=7, color="k",
                        bbox=dict(boxstyle="round,pad=0.2", fc="white", ec=colour, alpha=0.55))  # rocks show through
    for i, j, sep, t, pa, pb in closest:
        for p, k in ((pa, i), (pb, j)):
            ax.add_patch(Circle(p, m / 2, fill=False, ls="--", color=_COLOURS[k % len(_COLOURS)], lw=1))
        ax.plot([pa[0], pb[0]], [pa[1], pb[1]], ":", color="k", lw=1)
        mid = ((pa[0] + pb[0]) / 2, (pa[1] + pb[1]) / 2)
        # beside the line joining them, not along it: the tracks run through its ends
        de, dn = pb[0] - pa[0], pb[1] - pa[1]
        norm = math.hypot(de, dn) or 1.0
        # on the side of the line away from the encounter labels (they sit below and right of
        # their diamonds): the side whose label lies farther from every one of them
        starts = [(ev["east_m"] + 0.04 * w_m, ev["north_m"] - 0.02 * h_m) for v in views for ev in v.encounters
                  if ev["event"] == "start"]
        side = max((1.0, -1.0), key=lambda k: min(
            (math.hypot(mid[0] - k * 0.03 * w_m * dn / norm - x, mid[1] + k * 0.03 * h_m * de / norm - y)
             for x, y in starts), default=0.0))
        ax.annotate(f"{sep:.1f} m at {t:.0f} s", mid, fontsize=7,
                    xytext=(-16 * side * dn / norm, 16 * side * de / norm),
                    textcoords="offset points", ha="center", va="center",
                    bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.8))
    for label, pts in (extra_paths or {}).items():
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "--", color="0.3", lw=1.5, label=label)
    ax.set_xlim(ox, ox + w_m)
    ax.set_ylim(oy, oy + h_m)
    ax.set_aspect("equal")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_title(title, fontsize=9)
    # the vessels, then what each mark means (in black: every vessel's marks are in her colour)
    marks = [Line2D([], [], ls="", marker="o", color="0.5", mec="k", ms=7, label="start"),
             Line2D([], [], ls="", marker=".", color="0.5", ms=5, label=f"every {dot_s:g} s"),
             Line2D([], [], ls="", marker="D", color="0.5", mec="k", ms=6, label="encounter begins (rule, action)")]
    if any(v.waypoints_m for v in views):
        marks.append(Line2D([], [], ls="", marker="P", color="0.5", mec="k", ms=8, label="waypoint"))
    if any(v.goal_m is not None for v in views):
        marks.append(Line2D([], [], ls="", marker="*", color="0.5", mec="k", ms=11, label="goal"))
    if closest:
        marks.append(Line2D([], [], ls="--", color="0.3", lw=1,
                            label=f"closest approach: circles {m:g} m across round each (safe distance)"))
    handles, _ = ax.get_legend_handles_labels()
    # below the chart, never over a start, a goal or a track
    ax.legend(handles=handles + marks, loc="upper center", bbox_to_anchor=(0.5, -0.08), ncol=2, fontsize=7,
              frameon=False)
    return save_png(fig, out_png)


def save_png(fig, out_png: str | Path) -> Path:
    """Lay out, write (making the folder) and close a figure; every plot of the package ends here."""
    fig.tight_layout()
    out = Path(out_png)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    plt.close(fig)
    return out
