"""The guidance daemon: a thin adapter from MAVLink (and later NMEA) to the core and back.

``mav`` sets up pymavlink for MAVLink 2; ``endpoints`` parses connection strings;
``inbound`` turns MAVLink messages into core messages (refusing NaN and "unknown"
sentinels); ``outbound`` encodes setpoints; ``mission_client`` downloads the
autopilot's mission; ``links`` keeps the redundant links and their failover;
``core`` is the daemon's logic with an injected clock (no sockets); ``runner``
connects it to real sockets.
"""
