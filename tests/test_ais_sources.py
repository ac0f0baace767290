"""AIS sources: file replay with its timing, UDP datagrams, TCP that reconnects."""

import socket
import threading
import time

import pytest

from usv_guidance.daemon.ais_sources import (
    FileAisSource,
    LinkError,
    TcpAisSource,
    UdpAisSource,
    parse_ais_source,
)
from usv_guidance.demo import free_udp_port


def test_source_strings():
    assert str(parse_ais_source("udp://0.0.0.0:10110")) == "udp://0.0.0.0:10110"
    assert parse_ais_source("serial:///dev/ttyUSB0?baud=4800").baud == 4800
    assert parse_ais_source("file:///tmp/x.nmea").path == "/tmp/x.nmea"
    for bad in ("udp://host", "http://x:1", "serial://", "udp://h:70000"):
        with pytest.raises(LinkError):
            parse_ais_source(bad)


def test_file_replay_keeps_the_recorded_timing(tmp_path):
    p = tmp_path / "rec.nmea"
    p.write_text("\\c:1000*00\\!A\n\\c:1002*00\\!B\n\\c:1010*00\\!C\n!D\n")
    src = FileAisSource(parse_ais_source(f"file://{p}"), replay_speed=2.0)
    assert src.poll(100.0) == [b"\\c:1000*00\\!A"]
    assert src.poll(100.9) == []
    assert src.poll(101.0) == [b"\\c:1002*00\\!B"]          # 2 s recorded = 1 s at x2
    assert src.poll(105.0) == [b"\\c:1010*00\\!C"]
    assert src.poll(105.06) == [b"!D"]                    # untagged: 0.1 s after the previous
    assert src.finished


def test_udp_source_splits_datagrams_into_lines():
    port = free_udp_port()
    src = UdpAisSource(parse_ais_source(f"udp://127.0.0.1:{port}"))
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.sendto(b"!AIVDM,1\r\n!AIVDM,2\r\n", ("127.0.0.1", port))
        s.sendto(b"!AIVDM,3", ("127.0.0.1", port))
    time.sleep(0.05)
    assert src.poll(0.0) == [b"!AIVDM,1", b"!AIVDM,2", b"!AIVDM,3"]
    src.close()


def test_udp_source_listens_to_its_receiver_only_until_it_falls_silent():
    """Issue 12: the NMEA UDP input accepted any sender, so anyone on the port could add ships."""
    port = free_udp_port()
    src = UdpAisSource(parse_ais_source(f"udp://127.0.0.1:{port}"))
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as rx, socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as x:
        rx.sendto(b"!AIVDM,receiver\r\n", ("127.0.0.1", port))
        time.sleep(0.05)
        assert src.poll(0.0) == [b"!AIVDM,receiver"]
        x.sendto(b"!AIVDM,stranger\r\n", ("127.0.0.1", port))
        rx.sendto(b"!AIVDM,receiver again\r\n", ("127.0.0.1", port))
        time.sleep(0.05)
        assert src.poll(1.0) == [b"!AIVDM,receiver again"] and src.foreign == 1
        x.sendto(b"!AIVDM,new receiver\r\n", ("127.0.0.1", port))     # the old one silent for 31 s
        time.sleep(0.05)
        assert src.poll(32.0) == [b"!AIVDM,new receiver"]
    src.close()


def test_tcp_source_reconnects_when_the_peer_goes_away():
    server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    server.bind(("127.0.0.1", 0))
    server.listen(2)
    port = server.getsockname()[1]
    served = []

    def serve():
        for k in range(2):
            conn, _ = server.accept()
            conn.sendall(f"!AIVDM,line{k}\r\n".encode())
            time.sleep(0.1)
            conn.close()
            served.append(k)

    th = threading.Thread(target=serve, daemon=True)
    th.start()
    src = TcpAisSource(parse_ais_source(f"tcp://127.0.0.1:{port}"))
    got = []
    t = 0.0
    deadline = time.monotonic() + 10
    while len(got) < 2 and time.monotonic() < deadline:
        got += src.poll(t)
        t += 0.5
        time.sleep(0.05)
    assert got == [b"!AIVDM,line0", b"!AIVDM,line1"]
    src.close()
    server.close()


def test_lines_longer_than_an_nmea_sentence_are_dropped_whole_across_reads():
    """Issue 31: a 1 MB "line" is garbage; it is dropped to its end however many reads it spans,
    counted, and the sentences around it come through whole."""
    from usv_guidance.daemon.ais_sources import MAX_LINE_BYTES, _Lines

    lines = _Lines()
    good = b"!AIVDM,1,1,,A,15M67FC000G?ufbE`FepT@3n00Sa,0*5C"
    got = lines.push(good + b"\r\n" + b"x" * 100_000)
    for _ in range(10):                                   # 1 MB more of it, in reads of 100 kB
        got += lines.push(b"y" * 100_000)
    got += lines.push(b"z" * 10 + b"\n" + good[:20])      # its end, and the start of a sentence
    got += lines.push(good[20:] + b"\r" + b"w" * (MAX_LINE_BYTES + 1) + b"\n" + good + b"\n")
    assert got == [good, good, good]
    assert lines.too_long == 2
    assert len(lines.buf) == 0


def _tcp_feed(*chunks: bytes, hold_s: float):
    """A receiver on 127.0.0.1 that sends ``chunks`` to the first client, then holds the
    connection ``hold_s``: (its server socket, its port)."""
    server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    server.bind(("127.0.0.1", 0))
    server.listen(1)

    def serve():
        conn, _ = server.accept()
        try:
            for chunk in chunks:
                conn.sendall(chunk)
        except OSError:
            pass
        time.sleep(hold_s)
        conn.close()

    threading.Thread(target=serve, daemon=True).start()
    return server, server.getsockname()[1]


def test_a_tcp_flood_of_1_mb_lines_is_read_a_bounded_amount_a_poll_and_the_sentences_still_come():
    """Issue 31: 1 MB lines over the AIS TCP input (3.1 GB in 40 s) took the daemon's CPU: each
    poll read up to 16 MB. Now a poll reads at most MAX_BYTES_PER_POLL, the rest waits in the
    kernel (TCP slows the sender), and a sentence sent after the flood is read."""
    from usv_guidance.daemon.ais_sources import MAX_BYTES_PER_POLL

    good = b"!AIVDM,1,1,,A,15M67FC000G?ufbE`FepT@3n00Sa,0*5C"
    blob = b"x" * 1_000_000 + b"\r\n"
    server, port = _tcp_feed(*[blob] * 8, good + b"\r\n", hold_s=2.0)
    src = TcpAisSource(parse_ais_source(f"tcp://127.0.0.1:{port}"))
    got, polls, read_most = [], 0, 0
    deadline = time.monotonic() + 30
    try:
        while not got and time.monotonic() < deadline:
            before = src.lines.too_long
            lines = src.poll(float(polls))
            polls += 1
            got += lines
            assert all(len(x) < 600 for x in lines)
            read_most = max(read_most, src.lines.too_long - before)
            time.sleep(0.001)
    finally:
        src.close()
        server.close()
    assert got == [good]
    assert src.too_long == 8
    assert polls >= 8_000_000 // MAX_BYTES_PER_POLL        # the flood took many bounded reads
    assert read_most <= 1


def test_a_source_reads_at_most_its_budget_a_second_and_is_not_waited_on_while_it_is_spent():
    """Issue 31: a flood read as fast as it came took the daemon's CPU. Within one second of
    local time a source reads at most BYTES_PER_S; spent, it is not ready (the loop does not
    wait on its socket) until the bucket refills."""
    from usv_guidance.daemon.ais_sources import BYTES_PER_S

    sentence = b"!AIVDM,1,1,,A,15M67FC000G?ufbE`FepT@3n00Sa,0*5C\r\n"
    size = len(sentence)
    server, port = _tcp_feed(sentence * 20000, hold_s=3.0)        # 1 MB of sentences
    src = TcpAisSource(parse_ais_source(f"tcp://127.0.0.1:{port}"))
    try:
        src.poll(0.0)                                  # connects
        time.sleep(0.3)
        got = []
        for _ in range(200):                           # all within the same instant of local time
            got += src.poll(0.5)
        taken = len(got) * size
        assert BYTES_PER_S - size <= taken <= BYTES_PER_S, taken
        assert not src.budget.ready(0.5) and src.budget.exhausted == 1
        assert not src.budget.ready(0.55)              # run dry, it waits for a tenth of a second's worth
        assert src.budget.ready(0.61)
        more = src.poll(0.61)
        assert 0 < len(more) * size <= 0.11 * BYTES_PER_S + size
    finally:
        src.close()
        server.close()
