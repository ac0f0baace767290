"""The MAVLink wire, as every part that talks to an autopilot or a ground station needs it:
the daemon (``usv_guidance.daemon``), the SITL (``sitl_bridge``) and the demo. The pure core
never imports it (it is the one place pymavlink enters).

Public API:

* ``mav``: the dialect (``mavlink``, ``mavutil``, MAVLink 2 forced), ``encoder(system,
  component)``, ArduPilot Rover's custom modes (``MODE_*``, ``MODE_NAMES``),
  ``LinkSequencer`` (per-link sequence numbers, so receivers count no false loss) and
  ``StatusTextJoiner`` (MAVLink 2 STATUSTEXT chunks back into one text);
* ``endpoints``: connection strings (``parse_endpoint``: udpin, udpout, tcp, serial) and
  ``LinkError`` for a bad one;
* ``transport``: ``open_transport(endpoint)`` -> a ``Transport`` with ``recv()`` (parsed
  messages), ``send(bytes)``, ``fileno()`` and ``close()``;
* ``tlog``: ``.tlog`` files as MAVProxy writes them (``TlogWriter``, ``read``, ``write``,
  ``source``).
"""
