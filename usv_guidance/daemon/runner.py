"""Connect a ``GuidanceDaemon`` to real links and run it until stopped."""

from __future__ import annotations

import gc
import logging
import os
import select
import signal
import threading
import time
from collections import deque

from usv_guidance.warm import warm
from usv_guidance.daemon.core import GuidanceDaemon
from usv_guidance.link.endpoints import Endpoint
from usv_guidance.link.mav import LinkSequencer
from usv_guidance.link.tlog import TlogWriter
from usv_guidance.link.transport import open_transport

log = logging.getLogger("usv_guidance.daemon")

LATENCY_KEPT = 10_000   # position-to-setpoint latencies kept for the report at stop


def run(endpoints: list[Endpoint], daemon: GuidanceDaemon, *, stop: threading.Event | None = None,
        max_wall_s: float | None = None, ais_sources=(), tlog: TlogWriter | None = None) -> int:
    """Until ``stop`` (or ``max_wall_s``); ``tlog`` records every frame received and sent.

    SIGTERM (systemd's stop) and SIGINT (Ctrl-C) set ``stop`` (in the main thread): the loop
    ends between two steps and the report at stop is written. Python's default SIGTERM kills
    at once, with no report. A SIGINT that was ignored when the process started (a job put
    in the background by a shell) stays ignored, as Unix has it.
    """
    # the compiled kernels (the escape's Dijkstra, the planner's inner loops) are first used inside
    # the loop: compile or load them now, so that no control step waits for it (seconds on a
    # machine's first run, 12 s here; 0.9 s from numba's cache, with its import)
    t0 = time.monotonic()
    compiled = warm(jobs=min(2, os.cpu_count() or 1))
    took_s = time.monotonic() - t0
    if compiled:
        log.info("compiled %d of the planner's kernels in %.1f s (a first run: numba caches them)", compiled, took_s)
    else:
        log.debug("loaded the planner's kernels from numba's cache in %.1f s", took_s)
    # a UDP link takes its peer's address from the heartbeats of the autopilot the daemon serves
    transports = [open_transport(ep, daemon.signing_key, pinned=lambda: daemon.link.system_id) for ep in endpoints]
    sequencer = LinkSequencer(len(transports))
    stop = stop or threading.Event()
    previous = _stop_on_signals(stop)   # before "listening on": a signal from then on is handled
    log.info("listening on %s%s", ", ".join(str(ep) for ep in endpoints),
             "" if daemon.signing_key is not None else
             " (unauthenticated: no --signing-key, so anyone on these links is heard)")
    t0 = time.monotonic()
    # a position received -> its setpoint sent, inside this process: the last LATENCY_KEPT of
    # them (a list of every one grew the daemon by 0.7 MB per hour at 5 Hz: tools/soak.py)
    latencies_ms: deque[float] = deque(maxlen=LATENCY_KEPT)
    measured = 0
    frozen = False
    tlog_failed = False
    moved_said = 0
    # the AIS input's longest pass in this thread's CPU time: the work a flood can put into one
    # control step, which a busy machine's scheduler does not inflate (wall time is in "slow step")
    ais_cpu_max_s = 0.0
    try:
        while not stop.is_set():
            if not frozen and daemon.guidance is not None:
                # everything built so far lives for the whole run: keep it out of the garbage
                # collector's full scans, which would otherwise stall a control step now and then
                gc.collect()
                gc.freeze()
                frozen = True
            now = time.monotonic()
            if max_wall_s is not None and now - t0 > max_wall_s:
                break
            got_position = None
            for i, tr in enumerate(transports):
                for msg in tr.recv():
                    if tlog is not None:
                        tlog.write(msg.get_msgbuf())
                    if got_position is None and msg.get_type() == "GLOBAL_POSITION_INT":
                        got_position = time.monotonic()
                    daemon.on_message(msg, i, now)
            t_ais, cpu_ais = time.monotonic(), time.thread_time()
            for src in ais_sources:       # each poll reads a bounded amount (ais_sources.MAX_BYTES_PER_POLL)
                try:
                    lines = src.poll(now)
                except Exception:
                    daemon.counters["ais-source-error"] += 1
                    lines = []
                for line in lines:
                    daemon.on_ais_line(line, now)
            ais_cpu_max_s = max(ais_cpu_max_s, time.thread_time() - cpu_ais)
            t_tick = time.monotonic()
            outgoing = daemon.tick(t_tick)
            took = time.monotonic() - t_tick
            ais_s = t_tick - t_ais
            if took + ais_s > 0.05:       # the AIS input is timed with the step: a flood shows here
                log.warning("slow step: %.0f ms (AIS input %.0f ms, planner mode %s)", (took + ais_s) * 1000,
                            ais_s * 1000, daemon.last_mode or "not yet planning")
            for i, msg in outgoing:
                try:
                    data = sequencer.pack(daemon.mav, msg, i)
                except Exception:
                    daemon.counters["pack-error"] += 1
                    continue
                transports[i].send(data)
                if tlog is not None:
                    tlog.write(data)
                if got_position is not None and msg.get_type() == "SET_POSITION_TARGET_GLOBAL_INT":
                    latencies_ms.append((time.monotonic() - got_position) * 1000.0)
                    measured += 1
                    got_position = None
            if daemon.view is not None:   # after the setpoint is sent: a viewer never delays it
                daemon.view.flush()
            moved = sum(getattr(x, "moved_unsigned", 0) for x in transports)
            if moved in (1, 10, 100, 1000) and moved != moved_said:
                moved_said = moved
                daemon.say(f"autopilot system {daemon.link.system_id} heard from a new address after a silence "
                           f"({moved} heartbeats): not followed on an unsigned link; use --signing-key, or "
                           "restart the daemon to take it", "critical")
            if tlog is not None and tlog.error and not tlog_failed:
                tlog_failed = True       # said once; the boat sails on without a record
                daemon.counters["tlog-write-error"] += 1
                daemon.say(f"tlog: {tlog.error}: recording stopped", "warning")
            fds = [x.fileno() for x in (*transports, *ais_sources) if x.fileno() >= 0
                   and (not hasattr(x, "budget") or x.budget.ready(time.monotonic()))]   # a spent source waits
            if fds:
                select.select(fds, [], [], 0.005)
            else:
                time.sleep(0.005)
    except KeyboardInterrupt:
        pass
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        for tr in (*transports, *ais_sources):
            tr.close()
        if tlog is not None:
            tlog.close()
            if tlog.dropped:
                daemon.counters["tlog-frames-dropped"] += tlog.dropped
        # what the links counted, into the report at stop
        for key, sources, count in (
                ("udp:foreign-sender", transports, lambda x: getattr(x, "foreign", 0)),
                ("nmea-udp:foreign-sender", ais_sources, lambda x: getattr(x, "foreign", 0)),
                ("udp:autopilot-new-address-unsigned", transports, lambda x: getattr(x, "moved_unsigned", 0)),
                ("nmea:input-over-budget", ais_sources, lambda x: x.budget.exhausted if hasattr(x, "budget") else 0),
                ("nmea:line-too-long", ais_sources, lambda x: getattr(x, "too_long", 0))):
            total = sum(count(x) for x in sources)
            if total:
                daemon.counters[key] += total
        if daemon.out.suppressed:        # rate-limited, logged all the same
            daemon.counters["statustext-suppressed"] += daemon.out.suppressed
        evicted = daemon.traffic.tracker.stats.evicted
        if evicted:      # made room for nearer vessels (TrackerParams.max_tracks)
            daemon.counters["tracks-evicted"] += evicted
        if daemon.ais.dropped:
            log.info("AIS NMEA dropped: %s", dict(daemon.ais.dropped))
        radar = daemon.traffic.radar
        if radar.counts or radar.dropped:
            fusion = daemon.traffic.fusion
            log.info("radar NMEA: decoded %s, dropped %s; %d radar target%s paired with AIS, %d parted",
                     dict(radar.counts), dict(radar.dropped) or "none", fusion.stats["associated"],
                     "" if fusion.stats["associated"] == 1 else "s", fusion.stats["separated"])
        if daemon.counters:
            log.info("ignored or counted: %s", dict(daemon.counters))
        log.info("stopped after %.0f s", time.monotonic() - t0)
        if ais_sources:
            log.info("AIS input: the longest pass took %.1f ms of CPU", ais_cpu_max_s * 1000.0)
        if latencies_ms:
            a = sorted(latencies_ms)
            log.info("position-to-setpoint inside the daemon: p50 %.2f ms, p99 %.2f ms, max %.2f ms over the last %d "
                     "of %d", a[len(a) // 2], a[min(len(a) - 1, int(0.99 * len(a)))], a[-1], len(a), measured)
    return 0


def _stop_on_signals(stop: threading.Event) -> dict:
    """SIGINT and SIGTERM, unless ignored, set ``stop``; the handlers they replace, to put back
    (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        return {}
    previous = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        if signal.getsignal(sig) is not signal.SIG_IGN:
            previous[sig] = signal.signal(sig, lambda _signum, _frame: stop.set())
    return previous
