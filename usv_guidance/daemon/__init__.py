"""The guidance daemon: a thin adapter from MAVLink and NMEA to the core and back.

``inbound`` turns MAVLink messages into core messages (refusing NaN and "unknown"
sentinels); ``outbound`` encodes setpoints and STATUSTEXTs; ``authority`` is the operator
state machine; ``mission_client`` downloads the autopilot's mission; ``links`` keeps the
autopilot's clock and the redundant links with their failover; ``ais_sources`` reads NMEA
receivers; ``config`` loads settings and mission files; ``core`` is the daemon's logic with
an injected clock (no sockets); ``runner`` connects it to real sockets. The wire itself
(dialect, endpoints, transports, tlogs) is ``usv_guidance.link``, shared with the SITL.
"""
