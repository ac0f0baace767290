"""Traffic: the other vessels of one instant as arrays, and as a sequence of ``Target``.

Every step the planner screens every target against Eq. (14)'s trigger range, and only the
few inside it are looked at closely. With 200 AIS tracks, making 200 ``Target`` objects a
step and reading their fields back into arrays costs more than the screening itself. A
``Traffic`` holds the fields as float64 arrays, made once by whoever knows the traffic (the
tracker, the simulator), and makes a ``Target`` only for a vessel someone asks for
(``traffic[i]``, iteration). ``Traffic.of`` turns any sequence of targets into one: a
``Traffic`` is returned as it is; a list keeps its own ``Target`` objects and adds the arrays.

The values are the same floats either way, so a decision does not depend on which one the
planner was given.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterator, Sequence

import numpy as np

from usv_guidance.kernels import maybe_within
from usv_guidance.messages import Target


class Traffic(Sequence):
    """Targets as arrays [N]: ``ids``, ``east_m``, ``north_m``, ``cog_deg``, ``sog_mps``,
    ``radius_m`` (float64), ``mmsi`` (a tuple, None where unknown) and ``fixed_s`` (float64, when
    each one's latest report was made; None for a picture of the vessels as they are now: the
    simulator's perfect world)."""

    __slots__ = ("ids", "east_m", "north_m", "cog_deg", "sog_mps", "radius_m", "mmsi", "fixed_s", "_objects")

    def __init__(self, ids: Sequence[str], east_m, north_m, cog_deg, sog_mps, radius_m=None,
                 mmsi: Sequence[int | None] | None = None, fixed_s=None) -> None:
        self.ids = tuple(ids)
        n = len(self.ids)
        self.east_m = _column(east_m, n, "east_m")
        self.north_m = _column(north_m, n, "north_m")
        self.cog_deg = _column(cog_deg, n, "cog_deg")
        self.sog_mps = _column(sog_mps, n, "sog_mps")
        self.radius_m = _column(np.zeros(n) if radius_m is None else radius_m, n, "radius_m")
        self.mmsi = tuple(mmsi) if mmsi is not None else (None,) * n
        if len(self.mmsi) != n:
            raise ValueError(f"mmsi has {len(self.mmsi)} entries for {n} targets")
        self.fixed_s = None if fixed_s is None else _column(fixed_s, n, "fixed_s")
        self._objects = [None] * n

    @classmethod
    def of(cls, targets: Sequence[Target]) -> Traffic:
        """``targets`` as a Traffic: itself if it is one, else its arrays beside its own objects."""
        if isinstance(targets, Traffic):
            return targets
        objects = list(targets)
        n = len(objects)
        if n == 0:
            return _NONE
        fixed = None
        if any(t.fixed_s is not None for t in objects):   # a now-seen one counts as fixed now: never stale
            fixed = np.fromiter((math.inf if t.fixed_s is None else t.fixed_s for t in objects), float, n)
        return cls._made(tuple([t.target_id for t in objects]),
                         np.fromiter((t.east_m for t in objects), float, n),
                         np.fromiter((t.north_m for t in objects), float, n),
                         np.fromiter((t.cog_deg for t in objects), float, n),
                         np.fromiter((t.sog_mps for t in objects), float, n),
                         np.fromiter((t.radius_m for t in objects), float, n),
                         tuple([t.mmsi for t in objects]), objects, fixed)

    @classmethod
    def _made(cls, ids, east, north, cog, sog, radius, mmsi, objects, fixed=None) -> Traffic:
        """From columns already checked (float64 arrays [N], tuples and a list of N): no copies."""
        tr = cls.__new__(cls)
        tr.ids, tr.east_m, tr.north_m, tr.cog_deg, tr.sog_mps, tr.radius_m = ids, east, north, cog, sog, radius
        tr.mmsi, tr._objects, tr.fixed_s = mmsi, objects, fixed
        return tr

    def __len__(self) -> int:
        return len(self.ids)

    def __getitem__(self, index):
        if isinstance(index, slice):
            return self.take(range(len(self))[index])
        obj = self._objects[index]
        if obj is None:
            i = index % len(self.ids) if index < 0 else index
            fixed = None if self.fixed_s is None or self.fixed_s[i] == math.inf else float(self.fixed_s[i])
            obj = Target(self.ids[i], float(self.east_m[i]), float(self.north_m[i]), float(self.cog_deg[i]),
                         float(self.sog_mps[i]), self.mmsi[i], float(self.radius_m[i]), fixed)
            self._objects[i] = obj
        return obj

    def __iter__(self) -> Iterator[Target]:
        for i in range(len(self.ids)):
            yield self[i]

    def __repr__(self) -> str:
        return f"Traffic({len(self)} targets: {', '.join(self.ids[:5])}{', ...' if len(self) > 5 else ''})"

    def within(self, east_m: float, north_m: float, reach_m) -> list[int]:
        """Indices of the targets whose range from (``east_m``, ``north_m``) is less than ``reach_m``
        (one for all, or one per target) -- the range as ``math.hypot`` gives it, which a loop
        over the targets would compute; the squares first rule out those provably beyond
        (``kernels.SURELY``), so hypot runs only for the few that may be inside."""
        reach = np.asarray(reach_m, dtype=np.float64).reshape(-1)
        if reach.shape[0] != 1 and reach.shape[0] != len(self.ids):
            raise ValueError(f"reach_m has {reach.shape[0]} values for {len(self.ids)} targets")
        maybe = maybe_within(self.east_m, self.north_m, east_m, north_m, reach).tolist()
        one = reach.shape[0] == 1
        e, n = self.east_m, self.north_m
        return [i for i in maybe if math.hypot(e[i] - east_m, n[i] - north_m) < reach[0 if one else i]]

    def take(self, indices) -> Traffic:
        """The targets at ``indices`` (in that order), as a Traffic (itself when that is all of
        them in order: most steps near a meeting keep every target; and the one empty traffic
        for none: most steps at sea keep none)."""
        idx = np.asarray(indices, dtype=np.int64).reshape(-1)
        keep = idx.tolist()
        if not keep:
            return _NONE
        if len(keep) == len(self.ids) and keep == list(range(len(keep))):
            return self
        return self._made(tuple([self.ids[i] for i in keep]), self.east_m[idx], self.north_m[idx], self.cog_deg[idx],
                          self.sog_mps[idx], self.radius_m[idx], tuple([self.mmsi[i] for i in keep]),
                          [self._objects[i] for i in keep], None if self.fixed_s is None else self.fixed_s[idx])

    def without(self, index: int) -> Traffic:
        """Every target but the one at ``index`` (a vessel does not see herself): ``take`` of the
        others in order, by slices (the simulator asks it of every guided vessel, every step)."""
        n = len(self.ids)
        if not 0 <= index < n:
            return self
        if n == 1:
            return _NONE
        keep = _others(n, index)
        return self._made(self.ids[:index] + self.ids[index + 1:], self.east_m[keep], self.north_m[keep],
                          self.cog_deg[keep], self.sog_mps[keep], self.radius_m[keep],
                          self.mmsi[:index] + self.mmsi[index + 1:], self._objects[:index] + self._objects[index + 1:],
                          None if self.fixed_s is None else self.fixed_s[keep])


@functools.lru_cache(maxsize=4096)
def _others(n: int, index: int) -> np.ndarray:
    """The indices 0..n-1 but ``index`` (read-only: shared by every call)."""
    keep = np.delete(np.arange(n, dtype=np.int64), index)
    keep.flags.writeable = False
    return keep


def _column(values, n: int, name: str) -> np.ndarray:
    a = np.ascontiguousarray(values, dtype=np.float64).reshape(-1)
    if a.shape[0] != n:
        raise ValueError(f"{name} has {a.shape[0]} values for {n} targets")
    return a


_NONE = Traffic((), (), (), (), ())   # no targets (its lists are never written: nothing to make)
