"""Where NMEA comes from -- an AIS receiver's (``--ais``) or a radar's (``--radar``): UDP
(port 10110 by custom), TCP (dAISy, AIS-catcher, OpenCPN forwarding, a radar's NMEA
server), a recording replayed with its timing, or a serial port.

    udp://0.0.0.0:10110      listen for datagrams (one or more sentences each)
    tcp://host:port          connect; reconnect every ``RECONNECT_S`` when the peer goes away
    file://path.nmea         replay: with NMEA 4.0 tag-block times (``c:``, Unix seconds) as
                             recorded, otherwise one line every 0.1 s; ``replay_speed`` scales both
    serial:///dev/ttyUSB0    a receiver on a serial port, 38400 baud (AIS's rate) unless ``?baud=N``
                             (a radar's NMEA 0183 port is usually 4800: ``?baud=4800``)

Every source is polled without blocking (``poll(wall_s) -> [line, ...]``), reads a bounded
amount a pass and a second (``_Budget``), and has a ``fileno()`` for select() where it has one
(``budget.ready``: not while its budget is spent). A source that fails is reported and
retried; it never stops the daemon.
"""

from __future__ import annotations

import logging
import re
import socket
from dataclasses import dataclass
from pathlib import Path

from usv_guidance.link.endpoints import LinkError

log = logging.getLogger("usv_guidance.daemon")
RECONNECT_S = 2.0
FILE_LINE_INTERVAL_S = 0.1
FORMS = "udp://HOST:PORT, tcp://HOST:PORT, file://PATH or serial://DEVICE[?baud=N]"


@dataclass(frozen=True)
class AisSourceSpec:
    kind: str
    host: str = ""
    port: int = 0
    path: str = ""
    baud: int = 38400
    flag: str = "--ais"          # the flag that named it: errors name it, logs say what it is

    @property
    def label(self) -> str:
        return "radar" if self.flag == "--radar" else "AIS"

    def __str__(self) -> str:
        if self.kind in ("udp", "tcp"):
            return f"{self.kind}://{self.host}:{self.port}"
        return f"{self.kind}://{self.path}"


def parse_ais_source(text: str, flag: str = "--ais") -> AisSourceSpec:
    """``text`` (one of ``FORMS``) as a source; an error names ``flag``."""
    m = re.fullmatch(r"(udp|tcp)://([^:/]+):(\d+)", text.strip())
    if m:
        port = int(m.group(3))
        if not 0 < port < 65536:
            raise LinkError(f"{text!r}: port {port} is out of range", field=flag)
        return AisSourceSpec(m.group(1), m.group(2), port, flag=flag)
    if text.startswith("file://"):
        path = text[len("file://"):]
        if not path:
            raise LinkError(f"{text!r}: file:// needs a path", field=flag)
        return AisSourceSpec("file", path=path, flag=flag)
    if text.startswith("serial://"):
        rest = text[len("serial://"):]
        dev, _, query = rest.partition("?")
        baud = 38400
        if query:
            qm = re.fullmatch(r"baud=(\d+)", query)
            if not qm:
                raise LinkError(f"{text!r}: expected ?baud=N", field=flag)
            baud = int(qm.group(1))
        if not dev:
            raise LinkError(f"{text!r}: serial:// needs a device", field=flag)
        return AisSourceSpec("serial", path=dev, baud=baud, flag=flag)
    raise LinkError(f"{text!r} is not an NMEA source; use {FORMS}", field=flag)


MAX_LINE_BYTES = 512        # an NMEA 0183 sentence is at most 82 characters; a 4.0 tag block adds some
MAX_BYTES_PER_POLL = 65536  # read per source and control-loop pass: a flood waits in the kernel's buffer
# read per source and second: an AIS receiver on both VHF channels at full load sends about
# 2,250 slots x 2 a minute, some 5 kB/s of NMEA; a feed merging many stations tens of kB/s
BYTES_PER_S = 256 * 1024


class _Budget:
    """At most ``BYTES_PER_S`` a second from one source, in a bucket that holds one second.

    Issue 31: a flood of 1 MB lines over loopback TCP was read as fast as it came (each pass of
    the loop found the socket readable at once and took another 64 kB), and the daemon's CPU
    went to it: the SITL beside it, starved, sent a fix 0.3 s late. With the bucket empty the
    source is not read (``ready`` is False, so the loop does not wait on it either) and TCP
    slows the sender; a UDP flood is dropped by the kernel. Said once per source."""

    REFILL = BYTES_PER_S / 10     # run dry, it waits until a tenth of a second's worth is back

    def __init__(self, name: str) -> None:
        self.name = name
        self.tokens = float(BYTES_PER_S)
        self._at: float | None = None
        self._dry = False
        self.exhausted = 0            # times it ran dry

    def allowed(self, wall_s: float) -> int:
        if self._at is not None:
            self.tokens = min(float(BYTES_PER_S), self.tokens + max(0.0, wall_s - self._at) * BYTES_PER_S)
        self._at = wall_s
        if self._dry and self.tokens < self.REFILL:     # not a few bytes every pass: the loop would spin
            return 0
        self._dry = False
        return int(min(self.tokens, MAX_BYTES_PER_POLL))

    def spend(self, n: int) -> None:
        self.tokens -= n
        if self.tokens < 1.0 and not self._dry:
            self._dry = True
            self.exhausted += 1
            if self.exhausted in (1, 10, 100, 1000):
                log.warning("%s: more than %d kB/s of input: read at that rate, the rest waits or is dropped "
                            "(%d times so far)", self.name, BYTES_PER_S // 1024, self.exhausted)

    def ready(self, wall_s: float) -> bool:
        return self.allowed(wall_s) >= 1


class _Lines:
    """Bytes in, complete lines out (CR, LF or CRLF), none longer than ``MAX_LINE_BYTES``.

    A longer "line" is garbage (issue 31: a flood of 1 MB lines over TCP took 98 % of the
    daemon's CPU and 9 setpoints in 10 with it): it is dropped whole, up to its end, however
    many reads it spans, and counted in ``too_long``. The work is linear in the bytes pushed.
    """

    def __init__(self) -> None:
        self.buf = b""
        self._skipping = False       # inside a line already too long: drop up to its end
        self.too_long = 0

    def push(self, data: bytes) -> list[bytes]:
        out: list[bytes] = []
        start = 0
        n = len(data)
        while start < n:
            cr, lf = data.find(b"\r", start), data.find(b"\n", start)
            end = min(x for x in (cr, lf) if x >= 0) if cr >= 0 or lf >= 0 else -1
            if end < 0:                               # no end of line in what is left
                if not self._skipping:
                    if len(self.buf) + n - start > MAX_LINE_BYTES:
                        self.buf, self._skipping = b"", True
                        self.too_long += 1
                    else:
                        self.buf += data[start:]
                break
            if self._skipping:
                self._skipping = False
            else:
                line = self.buf + data[start:end]
                if len(line) > MAX_LINE_BYTES:
                    self.too_long += 1
                elif line:
                    out.append(line)
            self.buf = b""
            start = end + 1
        return out


class UdpAisSource:
    """NMEA datagrams from one receiver: the first sender is the receiver, and datagrams from
    any other address are dropped and counted (``foreign``) -- a stranger on the port cannot
    add ships to the picture. A receiver silent for ``RECEIVER_TIMEOUT_S`` may come back
    from another address (it restarted)."""

    RECEIVER_TIMEOUT_S = 30.0

    def __init__(self, spec: AisSourceSpec) -> None:
        self.spec = spec
        self.receiver: tuple[str, int] | None = None
        self._heard_s = -float("inf")
        self.foreign = 0
        self.too_long = 0
        self.budget = _Budget(f"{spec.label} {spec}")
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            self.sock.bind((spec.host, spec.port))
        except OSError as exc:
            raise LinkError(f"cannot listen on {spec}: {exc.strerror or exc}", field=spec.flag) from exc
        self.sock.setblocking(False)

    def poll(self, wall_s: float) -> list[bytes]:
        out = []
        allowed = self.budget.allowed(wall_s)
        taken = 0
        while taken < allowed:
            try:
                data, addr = self.sock.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:
                break
            taken += len(data)
            self.budget.spend(len(data))
            if self.receiver is None or wall_s - self._heard_s > self.RECEIVER_TIMEOUT_S:
                self.receiver = addr
            if addr != self.receiver:
                self.foreign += 1
                continue
            self._heard_s = wall_s
            lines = _Lines()
            out.extend(lines.push(data + b"\n"))
            self.too_long += lines.too_long
        return out

    def fileno(self) -> int:
        return self.sock.fileno()

    def close(self) -> None:
        self.sock.close()


class TcpAisSource:
    def __init__(self, spec: AisSourceSpec) -> None:
        self.spec = spec
        self.sock: socket.socket | None = None
        self.lines = _Lines()
        self._next_try = 0.0
        self.connected = False
        self.budget = _Budget(f"{spec.label} {spec}")

    def _connect(self, wall_s: float) -> None:
        self._next_try = wall_s + RECONNECT_S
        try:
            sock = socket.create_connection((self.spec.host, self.spec.port), timeout=0.5)
        except OSError as exc:
            log.warning("%s %s: cannot connect (%s); retrying in %.0f s", self.spec.label, self.spec, exc.strerror or exc, RECONNECT_S)
            return
        sock.setblocking(False)
        self.sock, self.connected = sock, True
        dropped, self.lines = self.lines.too_long, _Lines()
        self.lines.too_long = dropped
        log.info("%s %s: connected", self.spec.label, self.spec)

    def poll(self, wall_s: float) -> list[bytes]:
        if self.sock is None:
            if wall_s >= self._next_try:
                self._connect(wall_s)
            return []
        allowed = self.budget.allowed(wall_s)
        if allowed < 1:
            return []
        try:
            data = self.sock.recv(allowed)      # no more a pass (and a second): a flood waits in the kernel
        except (BlockingIOError, InterruptedError):
            return []
        except OSError:
            data = b""
        if not data:  # the peer went away
            log.warning("%s %s: connection lost; reconnecting", self.spec.label, self.spec)
            self.sock.close()
            self.sock, self.connected = None, False
            self._next_try = wall_s + RECONNECT_S
            return []
        self.budget.spend(len(data))
        return self.lines.push(data)

    @property
    def too_long(self) -> int:
        return self.lines.too_long

    def fileno(self) -> int:
        return self.sock.fileno() if self.sock is not None else -1

    def close(self) -> None:
        if self.sock is not None:
            self.sock.close()


TAG_TIME = re.compile(rb"^\\[^\\]*\bc:(\d+(?:\.\d+)?)")


class FileAisSource:
    def __init__(self, spec: AisSourceSpec, replay_speed: float = 1.0) -> None:
        self.spec = spec
        try:
            raw = Path(spec.path).read_bytes()
        except OSError as exc:
            raise LinkError(f"cannot read {spec.path}: {exc.strerror or exc}", field=spec.flag) from exc
        self.lines = [ln for ln in re.split(rb"\r\n|\r|\n", raw) if ln.strip()]
        self.speed = replay_speed if replay_speed > 0 else 1.0
        # when each line is due, in recorded seconds: its tag-block time, else 0.1 s after the previous
        self.times: list[float] = []
        t = 0.0
        for line in self.lines:
            m = TAG_TIME.match(line)
            t = float(m.group(1)) if m else t + FILE_LINE_INTERVAL_S
            self.times.append(t)
        self.k = 0
        self._t0_wall: float | None = None

    def poll(self, wall_s: float) -> list[bytes]:
        if self._t0_wall is None:
            self._t0_wall = wall_s
        out = []
        while self.k < len(self.lines) and self._t0_wall + (self.times[self.k] - self.times[0]) / self.speed <= wall_s:
            out.append(self.lines[self.k])
            self.k += 1
        return out

    @property
    def finished(self) -> bool:
        return self.k >= len(self.lines)

    def fileno(self) -> int:
        return -1

    def close(self) -> None:
        pass


class SerialAisSource:
    def __init__(self, spec: AisSourceSpec) -> None:
        import serial  # pyserial

        self.spec = spec
        try:
            self.port = serial.Serial(spec.path, spec.baud, timeout=0)
        except (serial.SerialException, OSError) as exc:
            raise LinkError(f"cannot open {spec.path}: {exc}", field=spec.flag) from exc
        self.lines = _Lines()
        self.budget = _Budget(f"{spec.label} {spec}")

    def poll(self, wall_s: float) -> list[bytes]:
        allowed = min(4096, self.budget.allowed(wall_s))
        if allowed < 1:
            return []
        try:
            data = self.port.read(allowed)
        except Exception as exc:
            log.warning("%s %s: read failed (%s)", self.spec.label, self.spec, exc)
            return []
        self.budget.spend(len(data))
        return self.lines.push(data) if data else []

    @property
    def too_long(self) -> int:
        return self.lines.too_long

    def fileno(self) -> int:
        return self.port.fileno()

    def close(self) -> None:
        self.port.close()


def open_ais_source(spec: AisSourceSpec, replay_speed: float = 1.0):
    if spec.kind == "udp":
        return UdpAisSource(spec)
    if spec.kind == "tcp":
        return TcpAisSource(spec)
    if spec.kind == "file":
        return FileAisSource(spec, replay_speed)
    return SerialAisSource(spec)
