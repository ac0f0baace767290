"""Plot of a mission: the chart (fences raw and inflated), route points and the global path."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from usv_guidance.mission.chart import Chart  # noqa: E402
from usv_guidance.sim.plot import save_png  # noqa: E402


def plot_mission(chart: Chart, path, out_png: str | Path, *, title: str = "", tracks: dict | None = None) -> Path:
    g, raw = chart.grid, chart.raw
    w_m, h_m = g.size_m
    ox, oy = g.origin_m
    fig, ax = plt.subplots(figsize=(8, max(4.0, min(12.0, 8 * h_m / w_m)) + 0.6), dpi=110)
    shade = np.where(raw.occupied, 1.0, np.where(g.occupied, 0.45, 0.0))
    ax.imshow(shade.T, origin="lower", extent=(ox, ox + w_m, oy, oy + h_m), cmap="Greys", vmin=0, vmax=1.3,
              interpolation="nearest")
    if path is not None:
        for leg in path.legs_m:
            ax.plot([p[0] for p in leg], [p[1] for p in leg], ":", color="0.5", lw=1)
        pts = [chart.home_m, *path.points_m]
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "-", color="tab:blue", lw=2,
                label="global path (A*, line of sight)")
    for k, (p, rp) in enumerate(zip(chart.route_m, chart.route), start=1):
        ax.plot(*p, "P", color="tab:green", ms=10, mec="k")
        ax.annotate(f"{k}", p, xytext=(5, 5), textcoords="offset points", fontsize=8)
    ax.plot(*chart.home_m, "o", color="tab:red", ms=9, mec="k", label="home")
    for label, pts in (tracks or {}).items():
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "-", lw=1.5, label=label)
    ax.set_aspect("equal")
    ax.set_xlabel("east of home [m]")
    ax.set_ylabel("north of home [m]")
    ax.set_title(title + f"  (dark: fences; grey: {chart.margin_m:g} m margin)", fontsize=9)
    ax.legend(loc="upper left", fontsize=7)
    return save_png(fig, out_png)
