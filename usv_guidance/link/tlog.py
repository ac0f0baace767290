"""Telemetry logs (``.tlog``), as MAVProxy and QGroundControl write them: each MAVLink frame
preceded by its time as 8 bytes of big-endian microseconds since 1970. pymavlink's tools
(``mavlogdump.py``, ``mavmission.py``, ``mavloss.py``) and MAVExplorer read them."""

from __future__ import annotations

import struct
import time
from pathlib import Path

_STAMP = struct.Struct(">Q")


class TlogWriter:
    """Appends frames to a ``.tlog``: what a link received and what it sent, in order.

    A log must never stop the boat (issue 31: on a full disk the daemon exited mid-mission
    with "error: : No space left on device"). The first write that fails (disk full, the
    file's disk removed, a permission taken away) closes the file and is kept in ``error``
    ("FILE: reason"); every later ``write`` is dropped and counted in ``dropped``. The
    caller says it once (the daemon: a STATUSTEXT and the ``tlog-write-error`` counter).
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._f = open(self.path, "wb")
        self.error: str | None = None
        self.dropped = 0

    def write(self, frame: bytes, wall_s: float | None = None) -> None:
        if self._f is None:
            self.dropped += 1
            return
        try:
            self._f.write(_STAMP.pack(int((time.time() if wall_s is None else wall_s) * 1e6)) + bytes(frame))
        except (OSError, ValueError) as exc:     # ValueError: the file was closed under us
            self._fail(exc)
            self.dropped += 1

    def _fail(self, exc: Exception) -> None:
        self.error = f"{self.path}: {getattr(exc, 'strerror', None) or exc}"
        f, self._f = self._f, None
        try:
            f.close()
        except OSError:
            pass            # what was buffered is lost with the disk

    def close(self) -> None:
        if self._f is None:
            return
        try:
            self._f.close()
        except OSError as exc:
            self._f = None
            self.error = self.error or f"{self.path}: {exc.strerror or exc}"
        self._f = None


def frame_size(data: bytes, start: int) -> int:
    """The length of the MAVLink frame at ``start`` (v2: 0xFD, with its signature if flagged; v1: 0xFE)."""
    if data[start] == 0xFD:
        return 12 + data[start + 1] + (13 if data[start + 2] & 1 else 0)
    return 8 + data[start + 1]


def source(frame: bytes) -> tuple[int, int]:
    """(system, component) that sent a frame."""
    return (frame[5], frame[6]) if frame[0] == 0xFD else (frame[3], frame[4])


def read(path: str | Path) -> list[tuple[int, bytes]]:
    """(microseconds, frame) of every record of a ``.tlog``."""
    data = Path(path).read_bytes()
    out: list[tuple[int, bytes]] = []
    k = 0
    while k + _STAMP.size + 2 <= len(data):
        (usec,) = _STAMP.unpack_from(data, k)
        start = k + _STAMP.size
        end = start + frame_size(data, start)
        if end > len(data):
            break
        out.append((usec, data[start:end]))
        k = end
    return out


def write(path: str | Path, records: list[tuple[int, bytes]]) -> None:
    """A ``.tlog`` of these records, in time order."""
    with open(path, "wb") as f:
        for usec, frame in sorted(records, key=lambda r: r[0]):
            f.write(_STAMP.pack(usec) + frame)
