"""The SITL's parameter table and MAVLink's parameter protocol, as ArduPilot Rover serves them.

A ground station fetches the whole table before it shows a vehicle (QGroundControl waits
for it; MAVProxy retries PARAM_REQUEST_LIST until it has it), reads and sets single
values, and expects each set to be echoed back as PARAM_VALUE. The boat uses the values:

==================  ======  ==================================================================
``WP_SPEED``        m/s     AUTO speed; 0 = ``CRUISE_SPEED`` (a mission's DO_CHANGE_SPEED
                            overrides both until the next)
``CRUISE_SPEED``    m/s     speed when ``WP_SPEED`` is 0, and the scale of SET_ATTITUDE_TARGET's thrust
``WP_RADIUS``       m       acceptance radius of a waypoint whose param2 is 0
``GUID_TIMEOUT``    s       GUIDED: no setpoint this long -> the boat stops and says so
``ATC_STR_RAT_MAX`` deg/s   turn-rate limit of the hull
``ATC_ACCEL_MAX``   m/s/s   acceleration limit of the hull
``ARMING_CHECK``    bitmask 0 = arm without checks; otherwise arming needs a position (always
                            true in this SITL)
``FENCE_ENABLE``    0/1     geofence checks against the uploaded fence (``sitl_bridge.fence``)
``FENCE_ACTION``    0-4     on a breach: 0 report only, 1 RTL, 2 HOLD, 3-4 SmartRTL (= RTL here)
``SYSID_THISMAV``   id      the vehicle's MAVLink system id; as on ArduPilot it takes effect
                            at the next start (saved with ``--params``)
==================  ======  ==================================================================

Values live for the run. With a file (``usv-sitl --params FILE``) they are loaded at start
and saved on every change, in the ``NAME VALUE`` lines of ArduPilot's and MAVProxy's
``.parm`` files (``param save`` / ``param load``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from usv_guidance.link.mav import mavlink, param_name
from usv_guidance.errors import ScenarioError

REAL32 = mavlink.MAV_PARAM_TYPE_REAL32
INT8 = mavlink.MAV_PARAM_TYPE_INT8
INT32 = mavlink.MAV_PARAM_TYPE_INT32


@dataclass(frozen=True)
class ParamSpec:
    name: str
    default: float
    lo: float
    hi: float
    kind: int = REAL32


def rover_table(cruise_speed_mps: float, turn_rate_deg_s: float, accel_mps2: float,
                system_id: int = 1) -> tuple[ParamSpec, ...]:
    """The parameters this SITL serves, with defaults from the scenario's boat."""
    return (
        ParamSpec("ARMING_CHECK", 1, 0, 2 ** 31 - 1, INT32),
        ParamSpec("ATC_ACCEL_MAX", accel_mps2, 0.01, 100.0),
        ParamSpec("ATC_STR_RAT_MAX", turn_rate_deg_s, 1.0, 1000.0),
        ParamSpec("CRUISE_SPEED", cruise_speed_mps, 0.0, 100.0),
        ParamSpec("FENCE_ACTION", 1, 0, 4, INT8),
        ParamSpec("FENCE_ENABLE", 0, 0, 1, INT8),
        ParamSpec("GUID_TIMEOUT", 3.0, 0.1, 120.0),
        ParamSpec("SYSID_THISMAV", system_id, 1, 255, INT32),
        ParamSpec("WP_RADIUS", 2.0, 0.1, 1000.0),
        ParamSpec("WP_SPEED", 0.0, 0.0, 100.0),
    )


class ParamTable:
    """Named values with limits; optionally backed by a ``.parm`` file."""

    def __init__(self, specs: tuple[ParamSpec, ...], path: Path | None = None) -> None:
        self.specs = {s.name: s for s in specs}
        self.names = [s.name for s in specs]
        self.values = {s.name: float(s.default) for s in specs}
        self.path = path
        if path is not None and path.exists():
            self._load(path)

    def __getitem__(self, name: str) -> float:
        return self.values[name]

    def set(self, name: str, value: float, *, save: bool = True) -> bool:
        """Set a known parameter to a finite value within its limits; False if refused. With a
        file, the table is saved (``save=False`` while loading it)."""
        spec = self.specs.get(name)
        if spec is None or not math.isfinite(value) or not spec.lo <= value <= spec.hi:
            return False
        if spec.kind != REAL32:
            value = float(round(value))
        self.values[name] = float(value)
        if save and self.path is not None:
            self.save(self.path)
        return True

    def save(self, path: Path) -> None:
        path.write_text("".join(f"{n} {self.values[n]:.7g}\n" for n in self.names), encoding="utf-8")

    def _load(self, path: Path) -> None:
        for k, raw in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
            line = raw.split("#", 1)[0].strip()
            if not line:
                continue
            parts = line.replace(",", " ").split()
            if len(parts) != 2:
                raise ScenarioError(f"line {k}: expected NAME VALUE, got {raw.strip()!r}", source=str(path))
            name, text = parts
            try:
                value = float(text)
            except ValueError:
                raise ScenarioError(f"line {k}: {name} has no number: {text!r}", source=str(path)) from None
            if name in self.specs and not self.set(name, value, save=False):
                s = self.specs[name]
                raise ScenarioError(f"line {k}: {name} = {text} is outside {s.lo:g}..{s.hi:g}", source=str(path))
            # names this SITL does not serve are kept out, as ArduPilot ignores unknown ones

    # --- the protocol ------------------------------------------------------------------
    def value_msg(self, mav, name: str):
        spec = self.specs[name]
        return mav.param_value_encode(name.encode("ascii"), self.values[name], spec.kind, len(self.names),
                                      self.names.index(name))

    def handle(self, mav, msg) -> list:
        """Replies to PARAM_REQUEST_LIST, PARAM_REQUEST_READ and PARAM_SET (others: none)."""
        kind = msg.get_type()
        if kind == "PARAM_REQUEST_LIST":
            return [self.value_msg(mav, n) for n in self.names]
        if kind == "PARAM_REQUEST_READ":
            if msg.param_index >= 0:
                return [self.value_msg(mav, self.names[msg.param_index])] if msg.param_index < len(self.names) else []
            name = param_name(msg.param_id)
            return [self.value_msg(mav, name)] if name in self.specs else []
        if kind == "PARAM_SET":
            name = param_name(msg.param_id)
            if name not in self.specs:
                return []              # ArduPilot answers an unknown name with silence
            self.set(name, float(msg.param_value))
            return [self.value_msg(mav, name)]   # the value now held: a refused set echoes the old one
        return []
