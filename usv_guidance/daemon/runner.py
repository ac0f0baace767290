"""Connect a ``GuidanceDaemon`` to real links and run it until stopped."""

from __future__ import annotations

import logging
import select
import threading
import time

from usv_guidance.daemon.core import GuidanceDaemon
from usv_guidance.daemon.endpoints import Endpoint
from usv_guidance.daemon.transport import open_transport

log = logging.getLogger("usv_guidance.daemon")


def run(endpoints: list[Endpoint], daemon: GuidanceDaemon, *, stop: threading.Event | None = None,
        max_wall_s: float | None = None) -> int:
    transports = [open_transport(ep) for ep in endpoints]
    log.info("listening on %s", ", ".join(str(ep) for ep in endpoints))
    stop = stop or threading.Event()
    t0 = time.monotonic()
    try:
        while not stop.is_set():
            now = time.monotonic()
            if max_wall_s is not None and now - t0 > max_wall_s:
                break
            for i, tr in enumerate(transports):
                for msg in tr.recv():
                    daemon.on_message(msg, i, now)
            for i, msg in daemon.tick(time.monotonic()):
                try:
                    data = msg.pack(daemon.mav)
                except Exception:
                    daemon.counters["pack-error"] += 1
                    continue
                transports[i].send(data)
            fds = [tr.fileno() for tr in transports if tr.fileno() >= 0]
            if fds:
                select.select(fds, [], [], 0.005)
            else:
                time.sleep(0.005)
    except KeyboardInterrupt:
        pass
    finally:
        for tr in transports:
            tr.close()
        if daemon.counters:
            log.info("ignored or counted: %s", dict(daemon.counters))
    return 0
