"""The daemon always knows its water: a nautical chart or fences, or it says so; --arm
refuses to sail blind unless told the water is open; a mission that crosses a shoal is
refused (from a file and from the autopilot) until a ground station sends another."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
import shapely
from mavhelpers import AP, heartbeat, texts, wire

from sitl_bridge.autopilot import Autopilot
from usv_guidance.charts import ChartStore, ChartVessel, read_chart
from usv_guidance.cli import main
from usv_guidance.daemon.config import ConfigError, mission_from_file
from usv_guidance.daemon.core import DaemonConfig, GuidanceDaemon
from usv_guidance.daemon.guidance_setup import chart_margin_m
from usv_guidance.daemon.water import BLIND, WaterWatch
from usv_guidance.geo import LocalFrame
from usv_guidance.kinematics import VesselLimits
from usv_guidance.link.mav import MODE_HOLD, mavlink

ROOT = Path(__file__).resolve().parent.parent
NOAA = ROOT.parent / "shared" / "testdata" / "charts" / "US4MD81M" / "US4MD81M.000"
needs_chart = pytest.mark.skipif(not NOAA.exists() and not os.environ.get("CI"),
                                 reason="../shared/testdata is not beside the checkout")
HOME = (38.9500, -76.4000)              # deep water east of Greenbury Point (10.9-18.2 m)
FRAME = LocalFrame(*HOME)
GREENBURY = [(38.9650, -76.4700), (38.9850, -76.4300)]   # the leg across the shoal
SAFE = [(38.9300, -76.4000), (38.9300, -76.4300), (38.9400, -76.4300)]   # deep water, 800 m off a shoal


def fix(t_s, lat, lon):
    return wire(AP.global_position_int_encode(int(t_s * 1000), int(round(lat * 1e7)), int(round(lon * 1e7)), 0, 0,
                                              0, 0, 0, 0))


def sail(d, ap, t0, seconds, armed=True, mode=None):
    """Heartbeats and fixes at home; the daemon's mission messages answered by ``ap``."""
    out, t = [], t0
    for _ in range(int(round(seconds / 0.2))):
        t += 0.2
        if abs(t - round(t)) < 1e-6:
            d.on_message(heartbeat(armed=armed, **({"mode": mode} if mode is not None else {})), 0, t)
        d.on_message(fix(t, *HOME), 0, t)
        for _, m in d.tick(t):
            out.append((0, m))
            if ap is not None and m.get_type().startswith("MISSION_"):
                for _, reply in ap.handle(wire(m, d.mav), 0, t):
                    d.on_message(wire(reply), 0, t)
    return out, t


def autopilot(route_deg):
    return Autopilot(FRAME, (0.0, 0.0), 0.0, 2.0, VesselLimits(), AP,
                     route_m=[FRAME.geodetic2enu(lat, lon) for lat, lon in route_deg])


# --- the watcher ------------------------------------------------------------------------------
def test_water_watch_says_it_at_start_and_every_minute_and_withholds_arming():
    w = WaterWatch(chart_known=False, open_water=False, every_s=60.0)
    said = w.on_mission(fences_known=False, arm=True, now_s=0.0)
    assert len(said) == 1 and said[0][1] == "critical" and "--arm refused" in said[0][0] and "--open-water" in said[0][0]
    assert not w.may_arm(True)
    assert w.poll(30.0) is None and w.poll(60.0) == BLIND and w.poll(90.0) is None
    told = WaterWatch(chart_known=False, open_water=True)
    assert "--open-water" in told.on_mission(False, True, 0.0)[0][0] and told.may_arm(True)
    charted = WaterWatch(chart_known=True, open_water=False)
    assert charted.on_mission(False, True, 0.0) == [] and charted.may_arm(True) and charted.poll(1e6) is None
    fenced = WaterWatch(chart_known=False, open_water=False)
    assert fenced.on_mission(True, True, 0.0) == [] and fenced.may_arm(True)


# --- the daemon, blind ------------------------------------------------------------------------
@pytest.mark.parametrize("open_water", [False, True])
def test_arm_refuses_to_sail_blind_with_one_statustext_unless_open_water(open_water):
    d = GuidanceDaemon(DaemonConfig(arm=True, open_water=open_water))
    out, t = sail(d, autopilot(SAFE), 0.0, 8.0, armed=False, mode=MODE_HOLD)
    assert d.guidance is not None
    blind = [s for s in texts(out) if s.startswith("no chart and no fence")]
    asks = [m for _, m in out if m.get_type() == "COMMAND_LONG"
            and m.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM]
    if open_water:
        assert blind == ["no chart and no fence: the planner sees no rocks (--open-water: sailing as told)"]
        assert asks
    else:
        assert len(blind) == 1 and "--arm refused" in blind[0] and "--open-water" in blind[0]
        assert not asks
        # said again a minute later, still not arming
        more, _ = sail(d, None, t, 61.0, armed=False, mode=MODE_HOLD)
        assert BLIND in texts(more)
        assert not [m for _, m in more if m.get_type() == "COMMAND_LONG"]


def test_without_arm_a_blind_daemon_warns_and_obeys_the_operator():
    d = GuidanceDaemon(DaemonConfig())
    out, _ = sail(d, autopilot(SAFE), 0.0, 8.0)
    assert any(s.startswith("no chart and no fence") for s in texts(out))
    assert [m for _, m in out if m.get_type() == "SET_POSITION_TARGET_GLOBAL_INT"]   # GUIDED by hand: steered


# --- the daemon with a chart ------------------------------------------------------------------
@pytest.fixture(scope="module")
def chart():
    return read_chart([NOAA], ChartVessel(2.0))


@needs_chart
def test_a_downloaded_mission_across_the_shoal_is_refused_until_another_is_sent(chart):
    d = GuidanceDaemon(DaemonConfig(arm=True), chart=chart)
    out, t = sail(d, autopilot(GREENBURY), 0.0, 10.0, armed=False, mode=MODE_HOLD)
    refused = [s for s in texts(out) if s.startswith("mission refused")]
    assert len(refused) == 1, texts(out)
    assert "waypoint 1 lies in shallow water: depth area 0.0-1.8 m at 38.9650 N 76.4700 W" in refused[0]
    assert d.guidance is None
    assert not [m for _, m in out if m.get_type() in ("COMMAND_LONG", "SET_POSITION_TARGET_GLOBAL_INT")]
    # the same mission downloaded again is not said again
    again, t = sail(d, autopilot(GREENBURY), t, 12.0, armed=False, mode=MODE_HOLD)
    assert not [s for s in texts(again) if s.startswith("mission refused")]
    assert d.guidance is None
    # a ground station sends a mission in deep water: taken, and with the chart --arm engages
    taken, _ = sail(d, autopilot(SAFE), t, 12.0, armed=False, mode=MODE_HOLD)
    grid = d.guidance.planner.grid
    assert grid.occupied.any()                      # the chart's shoal west of the last leg is rocks to the planner
    # every rock on the planner's grid is the chart's: no water, or within the chart margin of it
    store = ChartStore(chart, d.frame)
    ix, iy = np.nonzero(grid.occupied)
    e, n = grid.cell2world(ix, iy)
    blocking = shapely.STRtree(store.geoms_m[store.blocks])
    near = np.zeros(len(e), dtype=bool)
    margin_m = chart_margin_m(d.config, grid.cell_size_m)
    near[blocking.query(shapely.points(e, n), predicate="dwithin", distance=margin_m + grid.cell_size_m)[0]] = True
    assert near.all()
    assert not grid.is_occupied(*d.frame.geodetic2enu(*SAFE[-1]))
    assert not any(s.startswith("no chart") for s in texts(taken))
    assert [m for _, m in taken if m.get_type() == "COMMAND_LONG"]


@needs_chart
def test_a_mission_file_across_the_shoal_is_refused_at_start(chart, tmp_path, capsys):
    wpl = tmp_path / "greenbury.waypoints"
    rows = [HOME, *GREENBURY]
    wpl.write_text("QGC WPL 110\n" + "".join(
        f"{k}\t{int(k == 0)}\t{0 if k == 0 else 3}\t16\t0\t0\t0\t0\t{lat:.7f}\t{lon:.7f}\t0\t1\n"
        for k, (lat, lon) in enumerate(rows)))
    with pytest.raises(ConfigError) as err:
        mission_from_file(wpl, DaemonConfig(), chart)
    assert "refused: waypoint 1 (item 1 (NAV_WAYPOINT)) lies in shallow water: depth area 0.0-1.8 m" in str(err.value)
    # the CLI: one line, exit 2, before any link is opened
    assert main(["run", "--connect", "udpin:127.0.0.1:9", "--mission", str(wpl), "--chart", str(NOAA),
                 "--draft-m", "2"]) == 2
    err_lines = capsys.readouterr().err.strip().splitlines()
    assert len(err_lines) == 1 and "lies in shallow water" in err_lines[0] and str(wpl) in err_lines[0]
    # and `mission --chart` reports the waypoints and the leg, exit 1
    assert main(["mission", str(wpl), "--chart", str(NOAA), "--draft-m", "2"]) == 1
    report = capsys.readouterr().out
    assert "waypoint 1 (item 1 (NAV_WAYPOINT)) lies in shallow water: depth area 0.0-1.8 m at 38.9650 N 76.4700 W" \
        in report
    assert "leg 1 crosses a depth area 0.0-1.8 m at 38.96" in report
    assert "path around:" in report
    safe = tmp_path / "safe.waypoints"
    safe.write_text("QGC WPL 110\n" + "".join(
        f"{k}\t{int(k == 0)}\t{0 if k == 0 else 3}\t16\t0\t0\t0\t0\t{lat:.7f}\t{lon:.7f}\t0\t1\n"
        for k, (lat, lon) in enumerate([HOME, *SAFE])))
    assert main(["mission", str(safe), "--chart", str(NOAA), "--draft-m", "2"]) == 0
    assert "every waypoint and leg in water" in capsys.readouterr().out
    spec = mission_from_file(safe, DaemonConfig(), chart)
    assert spec.world_known and spec.grid.occupied.any()


def test_chart_flags_need_a_draft(capsys):
    assert main(["mission", "x.plan", "--chart", "X.000"]) == 2
    assert "--draft-m" in capsys.readouterr().err
