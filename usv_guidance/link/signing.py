"""MAVLink 2 message signing (pymavlink's implementation; the MAVLink signing spec).

A key file holds either the 32-byte secret as 64 hexadecimal digits, or a passphrase,
whose SHA-256 is the secret -- what MAVProxy's ``signing setup PASSPHRASE`` and
ArduPilot's SETUP_SIGNING store, so one passphrase serves the daemon, the SITL, MAVProxy
and the autopilot alike.

With signing on, a parser accepts only frames signed with the key (and never one whose
timestamp goes back on its stream: a replay); an unsigned or wrongly signed frame becomes
pymavlink's BAD_DATA with the reason "Invalid signature" (``is_signature_reject``), which
the daemon counts and drops. Outgoing frames are signed, timestamped from the wall
clock in the spec's 10 us units since 2015-01-01.
"""

from __future__ import annotations

import hashlib
import hmac
import os
import secrets
import string
import time
import types
from pathlib import Path

from usv_guidance.link.endpoints import LinkError

EPOCH_2015_S = 1420070400.0


def load_key(path: str | Path) -> bytes:
    """The 32-byte secret from a key file (64 hex digits, or a passphrase); a LinkError
    naming the file when it cannot be read or is empty."""
    try:
        text = Path(path).read_text(encoding="utf-8").strip()
    except FileNotFoundError:
        raise LinkError("signing key file not found", source=str(path)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise LinkError(f"cannot read the signing key: {exc}", source=str(path)) from None
    if not text:
        raise LinkError("the signing key file is empty", source=str(path))
    if len(text) == 64 and all(c in string.hexdigits for c in text):
        return bytes.fromhex(text)
    return hashlib.sha256(text.encode("utf-8")).digest()


def new_key_file(path: str | Path) -> bytes:
    """A fresh random passphrase (24 bytes from the OS's CSPRNG, URL-safe base64: 32
    characters) written to ``path``, readable by its owner only; the key it makes. A
    passphrase rather than hex digits, so that MAVProxy joins with ``signing key
    PASSPHRASE`` (it hashes what it is given, as ``load_key`` does)."""
    phrase = secrets.token_urlsafe(24)
    path = Path(path)
    path.unlink(missing_ok=True)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "w") as f:
        f.write(phrase + "\n")
    return load_key(path)


def enable(mav, key: bytes, *, sign_outgoing: bool, link_id: int = 0) -> None:
    """Turn signing on for one pymavlink ``MAVLink`` object: it checks what it parses, and
    with ``sign_outgoing`` signs what it packs."""
    s = mav.signing
    s.secret_key = key
    s.sign_outgoing = sign_outgoing
    s.link_id = link_id
    s.allow_unsigned_callback = None
    s.timestamp = max(s.timestamp, int((time.time() - EPOCH_2015_S) * 100_000))
    mav.check_signature = types.MethodType(check_signature, mav)


def check_signature(mav, msgbuf, src_system: int, src_component: int) -> bool:
    """The spec's check of one signed frame, in the spec's order: the signature first, and
    only a frame that carries a good one may move its stream's timestamp on.

    pymavlink's own ``MAVLink.check_signature`` stores the timestamp before it compares the
    signature, so one forged frame with a timestamp far ahead makes every genuine frame
    after it look like a replay: anyone on the link, without the key, could silence the
    autopilot. ``enable`` puts this check in its place."""
    digest = hashlib.sha256(mav.signing.secret_key + bytes(msgbuf[:-6])).digest()[:6]
    if not hmac.compare_digest(digest, bytes(msgbuf[-6:])):
        return False
    timestamp = int.from_bytes(bytes(msgbuf[-12:-6]), "little")
    stream = (msgbuf[-13], src_system, src_component)
    last = mav.signing.stream_timestamps.get(stream)
    if last is not None and timestamp <= last:
        return False                                        # a replay
    if last is None and timestamp + 6000 * 1000 < mav.signing.timestamp:
        return False                                        # a new stream over a minute old
    mav.signing.stream_timestamps[stream] = timestamp
    mav.signing.timestamp = max(mav.signing.timestamp, timestamp)
    return True


def is_signature_reject(msg) -> bool:
    """A BAD_DATA that a signing parser made of an unsigned or wrongly signed frame."""
    return msg.get_type() == "BAD_DATA" and "signature" in str(getattr(msg, "reason", "")).lower()
