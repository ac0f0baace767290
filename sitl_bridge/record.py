"""The SITL's record in memory (``--record FILE.json``), bounded: a soak must not grow it
without end (issue 31: 8.7 MB a minute).

``Thinned`` is a list that, past ``max_rows``, keeps every second row of its older half:
the recent past at full resolution, the distant past at half, a quarter, ... and never more
than ``max_rows`` rows. Closest approaches in the far past are then measured on rows a few
seconds apart instead of half a second; the first and the last row are always kept.
"""

from __future__ import annotations

#: rows per list: a track at 2 Hz keeps 7 hours at full resolution, in about 12 MB (250 bytes a
#: row of 5 numbers); setpoint times and texts are smaller a row
MAX_ROWS = 50_000


class Thinned(list):
    """A list for appending, bounded to ``max_rows`` by thinning its older half."""

    def __init__(self, max_rows: int | None = None) -> None:
        super().__init__()
        self.max_rows = MAX_ROWS if max_rows is None else max_rows
        self.thinned = 0            # rows given up

    def append(self, row) -> None:
        super().append(row)
        if len(self) > self.max_rows:
            half = len(self) // 2
            kept = self[0:half:2]
            self.thinned += half - len(kept)
            self[:half] = kept
