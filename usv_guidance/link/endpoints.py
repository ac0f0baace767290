"""Connection strings in pymavlink's habit, parsed once into a typed endpoint.

Accepted forms (``--help`` lists them):

* ``udpin:HOST:PORT``   listen for UDP (the autopilot or a router sends to us)
* ``udpout:HOST:PORT``  send UDP to HOST:PORT (and take the replies)
* ``tcp:HOST:PORT``     connect to a TCP server (e.g. ArduPilot SITL on 5760)
* ``/dev/ttyUSB0`` or ``serial:/dev/ttyUSB0`` a serial port, with ``--baud`` (default 57600)
"""

from __future__ import annotations

from dataclasses import dataclass

from usv_guidance.errors import UsvGuidanceError

FORMS = "udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT or a serial device (/dev/ttyUSB0, COM3)"


class LinkError(UsvGuidanceError):
    """A connection string is malformed, or a link cannot be opened."""


@dataclass(frozen=True)
class Endpoint:
    kind: str            # udpin | udpout | tcp | serial
    host: str = ""
    port: int = 0
    device: str = ""
    baud: int = 57600

    @property
    def url(self) -> str:
        """The string pymavlink's ``mavlink_connection`` takes."""
        if self.kind == "serial":
            return self.device
        return f"{self.kind}:{self.host}:{self.port}"

    def __str__(self) -> str:
        return self.url if self.kind != "serial" else f"{self.device}@{self.baud}"


def parse_endpoint(text: str, baud: int = 57600) -> Endpoint:
    s = text.strip()
    if not s:
        raise LinkError(f"empty connection string; use {FORMS}", field="--connect")
    if s.startswith("serial:"):
        s = s[len("serial:"):]
        if not s:
            raise LinkError(f"{text!r}: serial needs a device; use {FORMS}", field="--connect")
        return Endpoint("serial", device=s, baud=baud)
    if s.startswith("/dev/") or s.upper().startswith("COM"):
        return Endpoint("serial", device=s, baud=baud)
    kind, sep, rest = s.partition(":")
    if not sep or kind not in ("udpin", "udpout", "tcp", "udp"):
        raise LinkError(f"{text!r} is not a connection string; use {FORMS}", field="--connect")
    if kind == "udp":
        kind = "udpin"  # pymavlink's 'udp:' listens
    host, sep, port_text = rest.rpartition(":")
    if not sep or not host:
        raise LinkError(f"{text!r}: expected {kind}:HOST:PORT", field="--connect")
    try:
        port = int(port_text)
    except ValueError:
        raise LinkError(f"{text!r}: port {port_text!r} is not a number", field="--connect") from None
    if not 0 < port < 65536:
        raise LinkError(f"{text!r}: port {port} is out of range 1-65535", field="--connect")
    return Endpoint(kind, host=host, port=port, baud=baud)
