"""A UDP proxy that injects link faults between the SITL and the daemon (127.0.0.1 only).

    SITL --udpout--> proxy port --> daemon port (udpin)
    SITL <---------- proxy port <-- daemon

Each datagram, in either direction, may be dropped (``drop``), sent twice (``duplicate``),
held back behind the next one (``reorder``) or delayed (``delay_s``, wall time, plus up to
``jitter_s``); ``cut`` drops everything. ``inject(datagram)`` sends bytes to the daemon from
the proxy's own address -- the address the daemon knows as its autopilot's, so a fuzzer
reaches the parser instead of the transport's sender filter. The faults are drawn from a
seeded generator: a run is repeatable up to process scheduling.
"""

from __future__ import annotations

import heapq
import random
import socket
import threading
import time
from dataclasses import dataclass


@dataclass
class Faults:
    drop: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0
    delay_s: float = 0.0
    jitter_s: float = 0.0
    cut: bool = False


class FaultProxy(threading.Thread):
    def __init__(self, listen_port: int, daemon_port: int, faults: Faults | None = None, seed: int = 1) -> None:
        super().__init__(daemon=True)
        self.faults = faults or Faults()
        self.rng = random.Random(seed)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", listen_port))
        self.sock.settimeout(0.002)
        self.daemon_addr = ("127.0.0.1", daemon_port)
        self.sitl_addr: tuple[str, int] | None = None
        self.running = True
        self._queue: list[tuple[float, int, bytes, tuple[str, int]]] = []
        self._held: dict[tuple[str, int], bytes] = {}
        self._n = 0
        self._lock = threading.Lock()
        self.counts = {"in": 0, "dropped": 0, "duplicated": 0, "reordered": 0, "sent": 0, "injected": 0}

    def _schedule(self, data: bytes, to: tuple[str, int]) -> None:
        f = self.faults
        due = time.monotonic() + f.delay_s + (self.rng.uniform(0.0, f.jitter_s) if f.jitter_s else 0.0)
        self._n += 1
        heapq.heappush(self._queue, (due, self._n, data, to))

    def _forward(self, data: bytes, to: tuple[str, int]) -> None:
        f = self.faults
        self.counts["in"] += 1
        if f.cut or self.rng.random() < f.drop:
            self.counts["dropped"] += 1
            return
        copies = 2 if self.rng.random() < f.duplicate else 1
        self.counts["duplicated"] += copies - 1
        if to in self._held:                 # the one held back goes after this one
            batch = [data] * copies + [self._held.pop(to)]
        elif self.rng.random() < f.reorder:
            self._held[to] = data
            self.counts["reordered"] += 1
            batch = [data] * (copies - 1)
        else:
            batch = [data] * copies
        for d in batch:
            self._schedule(d, to)

    def inject(self, data: bytes) -> None:
        with self._lock:
            self.counts["injected"] += 1
            self._schedule(data, self.daemon_addr)

    def run(self) -> None:
        while self.running:
            try:
                data, addr = self.sock.recvfrom(65535)
            except (socket.timeout, BlockingIOError):
                data = None
            except OSError:
                data = None
            with self._lock:
                if data is not None:
                    if addr == self.daemon_addr:
                        if self.sitl_addr is not None:
                            self._forward(data, self.sitl_addr)
                    else:
                        self.sitl_addr = addr
                        self._forward(data, self.daemon_addr)
                now = time.monotonic()
                while self._queue and self._queue[0][0] <= now:
                    _, _, d, to = heapq.heappop(self._queue)
                    try:
                        self.sock.sendto(d, to)
                        self.counts["sent"] += 1
                    except OSError:
                        pass

    def stop(self) -> None:
        self.running = False
        self.join(2)
        self.sock.close()
