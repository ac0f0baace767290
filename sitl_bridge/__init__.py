"""usv-sitl: a stand-in autopilot that behaves like ArduPilot Rover (boat frame) on the wire.

``autopilot`` is the vehicle and its MAVLink behaviour (modes, commands, missions,
guided setpoints, telemetry) as a pure state machine; ``traffic`` simulates the
other vessels and their AIS; ``cli`` runs both over UDP in (scaled) real time.
"""
