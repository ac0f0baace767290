"""MAVSDK (an independent MAVLink implementation) talks to the SITL as a ground station."""

import asyncio
import math

import pytest
from e2e import LONG_RUN, free_port, sitl

mavsdk = pytest.importorskip("mavsdk")
from mavsdk import ComponentType, Configuration  # noqa: E402
from mavsdk.asyncio import Mavsdk  # noqa: E402
from mavsdk.asyncio.plugins.action import ActionAsync  # noqa: E402
from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync  # noqa: E402
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync  # noqa: E402
from mavsdk.plugins.mission_raw import MissionItem  # noqa: E402

pytestmark = pytest.mark.slow


async def first_finite_position(tel, timeout_s):
    async def wait():
        async for pos in tel.subscribe_position():
            if math.isfinite(pos.latitude_deg) and math.isfinite(pos.longitude_deg):
                return pos

    return await asyncio.wait_for(wait(), timeout_s)


async def session(port):
    cfg = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(cfg) as m:
        await m.add_any_connection(f"udpin://127.0.0.1:{port}")
        system = await m.first_autopilot(timeout_s=15.0)
        assert system is not None
        await asyncio.sleep(0.5)
        systems = await m.get_systems()
        pos = await first_finite_position(TelemetryAsync(system), 15)
        mission = MissionRawAsync(system)
        items = [MissionItem(seq=i, frame=0 if i == 0 else 6, command=16 if i != 1 else 178,
                             current=1 if i == 0 else 0, autocontinue=1, param1=0.0 if i != 1 else 1.0,
                             param2=2.0 + i, param3=0.0 if i != 1 else -1.0, param4=0.0,
                             x=599000000 + 1500 * i, y=107000000 + 700 * i, z=0.0, mission_type=0) for i in range(5)]
        await asyncio.wait_for(mission.upload_mission(items), 15)
        back = await asyncio.wait_for(mission.download_mission(), 15)
        await asyncio.wait_for(ActionAsync(system).arm(), 15)
        armed = False
        tel = TelemetryAsync(system)
        for _ in range(40):
            armed = await asyncio.wait_for(tel.armed(), 5)
            if armed:
                break
            await asyncio.sleep(0.1)
        return systems, pos, items, back, armed


def test_mavsdk_sees_one_autopilot_reads_position_round_trips_a_mission_and_arms(tmp_path):
    scenario = tmp_path / "long.toml"
    scenario.write_text(LONG_RUN)
    port = free_port()
    proc = sitl(tmp_path, scenario, [port], speedup=1.0)
    try:
        systems, pos, items, back, armed = asyncio.run(session(port))
    finally:
        proc.stop()
    assert len(systems) == 1
    # the boat starts at local (0, -900) of the origin 59.9 N, 10.7 E
    assert pos.latitude_deg == pytest.approx(59.9 - 900 / 111_400, abs=2e-4)
    assert pos.longitude_deg == pytest.approx(10.7, abs=1e-6)
    fields = ("seq", "frame", "command", "autocontinue", "param1", "param2", "param3", "param4", "x", "y", "z")
    assert [tuple(getattr(b, f) for f in fields) for b in back] == [tuple(getattr(i, f) for f in fields) for i in items]
    assert armed
