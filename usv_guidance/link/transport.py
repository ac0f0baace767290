"""The sockets: one ``Transport`` per connection string.

UDP is handled here rather than by pymavlink's ``mavudp`` for one reason: pymavlink's
``udpin`` answers whoever sent the last datagram, so a stray or hostile sender on
the port would receive the setpoints. Here each source address has its own
parser (garbage from one cannot corrupt another's framing), replies go to the
address the autopilot's heartbeats come from, and once that address is known,
messages from any other address are dropped (``foreign``).

Which heartbeat gives the address follows the daemon's own choice of autopilot
(``pinned``, a callable: the system id the daemon serves, or None while it has not
chosen): the pinned system's heartbeat only, and while nothing is pinned, a surface
boat's (the daemon pins the first surface boat heard). Issue 31: a fake boat
(system 2) heartbeating from another address before the real autopilot took the
link even with ``--autopilot-sysid 1``, and the real boat got no setpoint.

After ``PEER_TIMEOUT_S`` of silence, the same system and component heard from a new
address takes the link only with signing on (its frames carry the key: it is the
autopilot, restarted on another port); unsigned, the new address is counted
(``moved_unsigned``) and never taken -- anyone can send that heartbeat, and it once
took the link while the real autopilot was frozen for 4 s. The old address is kept
while it speaks. TCP and serial links use pymavlink's connection classes (one peer
by construction). With a signing key every sender's frames must be signed with it
(``signing``).
"""

from __future__ import annotations

import socket
import time

PEER_TIMEOUT_S = 3.0

from usv_guidance.link import signing
from usv_guidance.link.endpoints import Endpoint, LinkError
from usv_guidance.link.mav import encoder, is_autopilot_heartbeat, mavlink, mavutil, would_serve


class Transport:
    def recv(self) -> list:
        raise NotImplementedError

    def send(self, data: bytes) -> None:
        raise NotImplementedError

    def fileno(self) -> int:
        raise NotImplementedError

    def close(self) -> None:
        pass


class UdpTransport(Transport):
    def __init__(self, ep: Endpoint, signing_key: bytes | None = None, pinned=None) -> None:
        self.ep = ep
        self.pinned = pinned or (lambda: None)   # () -> the system id the daemon serves, or None
        self.moved_unsigned = 0
        self.signing_key = signing_key   # MAVLink 2 signing: every sender's frames must carry it
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setblocking(False)
        self.peer: tuple[str, int] | None = None
        try:
            if ep.kind == "udpin":
                self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
                self.sock.bind((ep.host, ep.port))
            else:
                self.peer = (ep.host, ep.port)
        except OSError as exc:
            raise LinkError(f"cannot open {ep}: {exc.strerror or exc}", field="--connect") from exc
        self._parsers: dict = {}
        self._fallback_peer: tuple[str, int] | None = None
        self._peer_seen = -1e9
        self._peer_id: tuple[int, int] | None = None   # (system, component) of the autopilot's heartbeats
        self.bad_datagrams = 0
        self.foreign = 0

    def _parser(self, addr):
        p = self._parsers.get(addr)
        if p is None:
            if len(self._parsers) > 64:  # many senders: forget the quiet ones
                self._parsers.clear()
            p = self._parsers[addr] = encoder(0, 0)
            if self.signing_key is not None:
                signing.enable(p, self.signing_key, sign_outgoing=False)
        return p

    def recv(self) -> list:
        out = []
        for _ in range(256):
            try:
                data, addr = self.sock.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:  # e.g. ICMP port unreachable from a peer that went away
                break
            try:
                msgs = self._parser(addr).parse_buffer(data) or []
            except Exception:
                self.bad_datagrams += 1
                continue
            now = time.monotonic()
            for m in msgs:
                kind = m.get_type()
                if self.ep.kind == "udpin" and kind == "HEARTBEAT" and self._autopilot_beat(m):
                    if self.peer is None or addr == self.peer:
                        self.peer = addr
                        self._peer_id = (m.get_srcSystem(), m.get_srcComponent())
                    elif now - self._peer_seen > PEER_TIMEOUT_S and (m.get_srcSystem(), m.get_srcComponent()) == self._peer_id:
                        if self.signing_key is not None:      # signed with our key: the autopilot itself
                            self.peer = addr
                        else:
                            self.moved_unsigned += 1
                if self.peer is not None and addr != self.peer:
                    self.foreign += 1
                    continue
                if addr == self.peer and kind != "BAD_DATA":
                    self._peer_seen = now
                if kind != "BAD_DATA" and self._fallback_peer is None and self.pinned() in (None, m.get_srcSystem()):
                    self._fallback_peer = addr      # someone to send to before the autopilot is heard
                out.append(m)
        return out

    def _autopilot_beat(self, m) -> bool:
        """An autopilot's heartbeat the daemon would serve (``mav.would_serve``: the rule its
        core pins by)."""
        return is_autopilot_heartbeat(m) and would_serve(self.pinned(), m.get_srcSystem(), m.type)

    def send(self, data: bytes) -> None:
        peer = self.peer or self._fallback_peer
        if peer is None:
            return  # nobody to talk to yet
        try:
            self.sock.sendto(data, peer)
        except OSError:
            pass  # the peer is gone; the failsafes deal with a silent link

    def fileno(self) -> int:
        return self.sock.fileno()

    def close(self) -> None:
        self.sock.close()


class PymavlinkTransport(Transport):
    def __init__(self, ep: Endpoint, signing_key: bytes | None = None) -> None:
        try:
            self.conn = mavutil.mavlink_connection(ep.url, baud=ep.baud, autoreconnect=True,
                                                   source_component=mavlink.MAV_COMP_ID_ONBOARD_COMPUTER)
        except Exception as exc:
            raise LinkError(f"cannot open {ep}: {exc}", field="--connect") from exc
        self.conn.mav.robust_parsing = True
        if signing_key is not None:
            signing.enable(self.conn.mav, signing_key, sign_outgoing=False)

    def recv(self) -> list:
        out = []
        for _ in range(256):
            try:
                m = self.conn.recv_match(blocking=False)
            except Exception:
                break
            if m is None:
                break
            out.append(m)
        return out

    def send(self, data: bytes) -> None:
        try:
            self.conn.write(data)
        except Exception:
            pass

    def fileno(self) -> int:
        return self.conn.fd if getattr(self.conn, "fd", None) is not None else -1

    def close(self) -> None:
        self.conn.close()


def open_transport(ep: Endpoint, signing_key: bytes | None = None, pinned=None) -> Transport:
    """The transport for ``ep``; with ``signing_key`` it accepts only frames signed with it;
    ``pinned`` () -> the autopilot's system id the daemon serves, or None (``UdpTransport``)."""
    if ep.kind in ("udpin", "udpout"):
        return UdpTransport(ep, signing_key, pinned)
    return PymavlinkTransport(ep, signing_key)
