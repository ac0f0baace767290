"""Who the links listen to (issue 12): MAVLink 2 signing (with a key, only frames signed with it get
through) and the pinned UDP peer."""

import hashlib
import socket
import time

import pytest

from usv_guidance.link import signing
from usv_guidance.link.endpoints import Endpoint, LinkError
from usv_guidance.link.mav import encoder
from usv_guidance.link.transport import UdpTransport
from usv_guidance.demo import free_udp_port


def test_a_key_file_holds_hex_or_a_passphrase_as_mavproxy_hashes_it(tmp_path):
    hexed = tmp_path / "hex.key"
    hexed.write_text("ab" * 32 + "\n")
    assert signing.load_key(hexed) == bytes([0xAB]) * 32
    phrase = tmp_path / "phrase.key"
    phrase.write_text("correct horse battery staple\n")
    assert signing.load_key(phrase) == hashlib.sha256(b"correct horse battery staple").digest()
    empty = tmp_path / "empty.key"
    empty.write_text("  \n")
    with pytest.raises(LinkError, match="empty.key: the signing key file is empty"):
        signing.load_key(empty)
    with pytest.raises(LinkError, match="nope.key: signing key file not found"):
        signing.load_key(tmp_path / "nope.key")


def frames(key: bytes | None, n: int = 1):
    mav = encoder(1, 1)
    if key is not None:
        signing.enable(mav, key, sign_outgoing=True)
    return [mav.heartbeat_encode(11, 3, 0, 0, 0).pack(mav) for _ in range(n)]


def test_the_udp_transport_accepts_only_frames_signed_with_its_key():
    key, wrong = b"k" * 32, b"w" * 32
    port = free_udp_port()
    tr = UdpTransport(Endpoint("udpin", "127.0.0.1", port), signing_key=key)
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        good = frames(key, 2)
        for data in [good[0], frames(None)[0], frames(wrong)[0], good[0], good[1]]:  # good, unsigned, wrong, replay, good
            tx.sendto(data, ("127.0.0.1", port))
        time.sleep(0.1)
        got = tr.recv()
        kinds = ["reject" if signing.is_signature_reject(m) else m.get_type() for m in got]
        assert kinds == ["HEARTBEAT", "reject", "reject", "reject", "HEARTBEAT"], kinds
    finally:
        tx.close()
        tr.close()


def test_without_a_key_signed_and_unsigned_frames_are_both_read():
    port = free_udp_port()
    tr = UdpTransport(Endpoint("udpin", "127.0.0.1", port))
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        for data in frames(b"k" * 32) + frames(None):
            tx.sendto(data, ("127.0.0.1", port))
        time.sleep(0.1)
        assert [m.get_type() for m in tr.recv()] == ["HEARTBEAT", "HEARTBEAT"]
    finally:
        tx.close()
        tr.close()


def test_a_bad_signing_key_file_is_one_line_and_exit_2(tmp_path, capsys):
    from usv_guidance.cli import main

    assert main(["run", "--connect", "udpin:127.0.0.1:14999", "--signing-key", str(tmp_path / "missing.key"),
                 "--max-time-s", "0.1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"usv-guidance: error: {tmp_path / 'missing.key'}: signing key file not found"]


@pytest.mark.parametrize("signed", [False, True])
def test_after_the_autopilots_silence_a_new_address_takes_the_link_only_when_signed(monkeypatch, signed):
    """Issue 12: after 3 s of silence the UDP peer went to any address with a vehicle heartbeat;
    then (issue 31) to any address with our autopilot's system and component -- an impostor
    took the link while the real autopilot was frozen for 4 s. Now a stranger never takes it,
    and our own ids from a new address only with signing on (unsigned, counted and refused)."""
    from usv_guidance.link import transport

    monkeypatch.setattr(transport, "PEER_TIMEOUT_S", 0.05)
    key = b"k" * 32 if signed else None
    port = free_udp_port()
    tr = UdpTransport(Endpoint("udpin", "127.0.0.1", port), signing_key=key)
    ap, stranger, restarted = (socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(3))
    try:
        ap.sendto(frames(key)[0], ("127.0.0.1", port))            # system 1 component 1
        time.sleep(0.05)
        tr.recv()
        peer = tr.peer
        time.sleep(0.1)                                            # the autopilot falls silent
        other = encoder(9, 1)
        if key is not None:
            signing.enable(other, key, sign_outgoing=True)
        stranger.sendto(other.heartbeat_encode(11, 3, 0, 0, 0).pack(other), ("127.0.0.1", port))
        time.sleep(0.05)
        assert tr.recv() == [] and tr.peer == peer and tr.foreign == 1
        restarted.sendto(frames(key)[0], ("127.0.0.1", port))      # ours, from a new port
        time.sleep(0.05)
        got = [m.get_type() for m in tr.recv()]
        if signed:
            assert got == ["HEARTBEAT"] and tr.peer == ("127.0.0.1", restarted.getsockname()[1])
        else:
            assert got == [] and tr.peer == peer and tr.moved_unsigned == 1
            ap.sendto(frames(key)[0], ("127.0.0.1", port))        # the old address speaks again: kept
            time.sleep(0.05)
            assert [m.get_type() for m in tr.recv()] == ["HEARTBEAT"] and tr.peer == peer
    finally:
        for s in (ap, stranger, restarted):
            s.close()
        tr.close()


def test_a_pinned_udp_link_takes_its_peer_only_from_the_pinned_autopilot():
    """Issue 31: with --autopilot-sysid 1, a fake boat (system 2) heard first from another
    address took the UDP link; the real autopilot's frames were then dropped as foreign. Now
    the peer comes only from system 1's heartbeat, and without a pin only from a surface
    boat's (a ground station's or a plane's heartbeat never takes it)."""
    port = free_udp_port()
    pin = {"system": 1}
    tr = UdpTransport(Endpoint("udpin", "127.0.0.1", port), pinned=lambda: pin["system"])
    fake, real = (socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(2))
    rogue = encoder(2, 1)
    try:
        fake.sendto(rogue.heartbeat_encode(11, 3, 0, 0, 0).pack(rogue), ("127.0.0.1", port))
        camera = encoder(1, 100)          # our own system's camera: it has no autopilot, and no say
        fake.sendto(camera.heartbeat_encode(30, 8, 0, 0, 0).pack(camera), ("127.0.0.1", port))
        time.sleep(0.05)
        assert [m.get_srcSystem() for m in tr.recv()] == [2, 1] and tr.peer is None   # read (the daemon says it), not followed
        real.sendto(frames(None)[0], ("127.0.0.1", port))
        time.sleep(0.05)
        assert [m.get_srcSystem() for m in tr.recv()] == [1] and tr.peer == ("127.0.0.1", real.getsockname()[1])
        fake.sendto(rogue.heartbeat_encode(11, 3, 0, 0, 0).pack(rogue), ("127.0.0.1", port))
        time.sleep(0.05)
        assert tr.recv() == [] and tr.foreign == 1
    finally:
        fake.close()
        real.close()
        tr.close()
    pin["system"] = None                       # unpinned: a plane's heartbeat is no boat's
    port = free_udp_port()
    tr = UdpTransport(Endpoint("udpin", "127.0.0.1", port), pinned=lambda: pin["system"])
    plane = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        p = encoder(3, 1)
        plane.sendto(p.heartbeat_encode(1, 3, 0, 0, 0).pack(p), ("127.0.0.1", port))
        time.sleep(0.05)
        tr.recv()
        assert tr.peer is None
    finally:
        plane.close()
        tr.close()


def test_a_new_key_file_is_a_random_passphrase_for_its_owner_alone_that_mavproxy_can_join_with(tmp_path):
    """The demo's key (issue 31: signing by default where we control both ends): a passphrase,
    so that MAVProxy's `signing key PASSPHRASE` (which hashes it) makes the same key."""
    path = tmp_path / "demo.key"
    key = signing.new_key_file(path)
    phrase = path.read_text().strip()
    assert path.stat().st_mode & 0o777 == 0o600 and len(phrase) == 32
    assert key == hashlib.sha256(phrase.encode()).digest() == signing.load_key(path)
    assert signing.new_key_file(path) != key          # a new one each time, over the old file


def run_sitl(cwd, *extra: str, port: int, max_time_s: float = 3.0):
    """usv-sitl started as a user would in ``cwd`` (its default key lands there); its exit."""
    import subprocess
    import sys

    from e2e import LONG_RUN

    scenario = cwd / "long.toml"
    scenario.write_text(LONG_RUN)
    return subprocess.run([sys.executable, "-m", "sitl_bridge.cli", "--scenario", str(scenario), "--speedup", "10",
                           "--max-time-s", str(max_time_s), "--out", f"udpout:127.0.0.1:{port}", *extra],
                          cwd=cwd, capture_output=True, text=True, timeout=120)


def signed_frame(m) -> bool:
    """The frame carries a signature: MAVLink 2's incompatibility flag 0x01 (MAVLINK_IFLAG_SIGNED)."""
    buf = m.get_msgbuf()
    return buf[0] == 0xFD and bool(buf[2] & 0x01)


def test_usv_sitl_signs_by_default_with_a_key_it_makes_once_and_says_where(tmp_path):
    """Issue 31: the SITL signs unless told otherwise. Started bare, it makes usv-sitl.key (a
    passphrase for its owner alone), says where and how to join, and every frame it sends is
    signed with that key; started again it keeps the key (a daemon started with it still
    hears it); --no-signing opens the link; a --signing-key file that is missing is refused."""
    port = free_udp_port()
    listener = UdpTransport(Endpoint("udpin", "127.0.0.1", port))       # no key: reads signed and unsigned
    try:
        first = run_sitl(tmp_path, port=port)
        assert first.returncode == 0, first.stderr
        key_file = tmp_path / "usv-sitl.key"
        assert key_file.stat().st_mode & 0o777 == 0o600
        said = [ln for ln in first.stderr.splitlines() if "signed with the key" in ln]
        assert said == [f"WARNING sitl: MAVLink signed with the key in {key_file} (made now, a fresh passphrase): "
                        f"start the daemon with --signing-key {key_file}, and MAVProxy with 'signing key' and the "
                        "file's line; --no-signing for an open link"]
        heard = listener.recv()
        assert heard and all(signed_frame(m) for m in heard), [m.get_type() for m in heard]
        key = signing.load_key(key_file)

        keyed = UdpTransport(Endpoint("udpin", "127.0.0.1", port), key)      # as a daemon with --signing-key
        listener.close()
        try:
            again = run_sitl(tmp_path, port=port)
            assert "(kept from an earlier start)" in again.stderr and signing.load_key(key_file) == key
            assert any(m.get_type() == "HEARTBEAT" for m in keyed.recv())
        finally:
            keyed.close()
        listener = UdpTransport(Endpoint("udpin", "127.0.0.1", port))
        opened = run_sitl(tmp_path, "--no-signing", port=port)
        assert "MAVLink unauthenticated (--no-signing)" in opened.stderr
        heard = listener.recv()
        assert heard and not any(signed_frame(m) for m in heard)
        missing = run_sitl(tmp_path, "--signing-key", str(tmp_path / "typo.key"), port=port)
        assert missing.returncode == 2
        assert missing.stderr.strip().splitlines() == [f"usv-sitl: error: {tmp_path / 'typo.key'}: signing key file not found"]
    finally:
        listener.close()


def test_usv_sitl_that_cannot_write_its_default_key_says_so_in_one_line(tmp_path, monkeypatch):
    from sitl_bridge import cli

    def full(path):
        raise OSError(28, "No space left on device")

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(cli.signing, "new_key_file", full)
    with pytest.raises(LinkError) as exc:
        cli.signing_key(None)
    assert str(exc.value) == (f"{tmp_path / 'usv-sitl.key'}: cannot write the signing key: No space left on device "
                              "(give --signing-key FILE, or --no-signing)")
