"""The guidance daemon: a thin adapter from MAVLink and NMEA to the core and back.

``core`` (``GuidanceDaemon``) is the daemon's logic with an injected clock (no sockets),
made of small parts:

* ``links``: the autopilot it serves (found by heartbeat, of its system id only), the
  autopilot's clock, and the redundant links with their failover;
* ``authority``: who has the boat -- the operator state machine;
* ``mission_source``: the mission, from a file or downloaded (``mission_client``);
* ``guidance_setup``: the ``Guidance`` for that mission (frame, chart, planner);
* ``traffic``: AIS_VESSEL and NMEA reports -> one Kalman track per MMSI;
* ``inbound`` / ``outbound``: MAVLink messages to core messages (refusing NaN and
  "unknown" sentinels) and back (setpoints, commands, STATUSTEXT chunks).

``ais_sources`` reads NMEA receivers; ``config`` loads settings and mission files;
``runner`` connects the daemon to real sockets. The wire itself (dialect, endpoints,
transports, tlogs) is ``usv_guidance.link``, shared with the SITL.
"""
