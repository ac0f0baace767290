"""Write the Foxglove layout that opens the daemon's view in one window (foxglove-sdk's typed
layouts): the map with the own ship, the tracks and their room, the mission, the chart and the
true vessels; beside it the decision, the tracks as a table, the encounters and the log.

    python tools/foxglove_layout.py [OUT.json]      # default: docs/foxglove_layout.json

The checked-in file is this tool's output (tests/test_view.py says so); import it in the
Foxglove app (Layouts, Import from file) and open a recording (demo_out/demo.mcap) or connect
to ``usv-guidance run --foxglove PORT``."""

from __future__ import annotations

import sys
from pathlib import Path

import foxglove.layouts as fl

OUT = Path(__file__).resolve().parent.parent / "docs" / "foxglove_layout.json"


def layout() -> fl.Layout:
    track = fl.MapTopicSettings(history_mode="all", show_heading=True)
    the_map = fl.MapPanel(title="chart, mission, own ship and tracks", config=fl.MapConfig(
        follow_topic="/own/fix", layer="map", zoom_level=15,
        topic_colors={"/own/fix": "#1f77b4", "/tracks/map": "#d62728", "/mission": "#2ca02c", "/chart": "#7f7f7f",
                      "/truth": "#ff7f0e"},
        topic_config={"/own/fix": track}))
    side = fl.SplitContainer(direction="column", items=[
        fl.SplitItem(proportion=2, content=fl.RawMessagesPanel(
            title="decision: rule, reason, cost terms, candidates", config=fl.RawMessagesConfig(topic_path="/decision"))),
        fl.SplitItem(proportion=2, content=fl.TablePanel(
            title="tracks: sources, room, sigma, age", config=fl.TableConfig(topic_path="/tracks.tracks"))),
        fl.SplitItem(proportion=1, content=fl.RawMessagesPanel(
            title="encounters: class, action, CPA, TCPA", config=fl.RawMessagesConfig(topic_path="/encounters"))),
        fl.SplitItem(proportion=1, content=fl.LogPanel(title="what the daemon says", config=fl.LogConfig(
            topic_to_render="/log", show_level=True, show_time=True))),
    ])
    return fl.Layout(content=fl.SplitContainer(direction="row", items=[
        fl.SplitItem(proportion=3, content=the_map), fl.SplitItem(proportion=2, content=side)]))


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    out = Path(argv[0]) if argv else OUT
    out.write_text(layout().to_json() + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
