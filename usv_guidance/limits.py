"""What a file may ask of the machine, checked before anything is allocated or run.

A scenario, mission or chart that asks for more is refused with one line that names the
field and says what it would have cost, not left to end in a MemoryError, an endless loop
or an overflow deep inside the planner:

* ``MAX_GRID_CELLS``: 4,000,000 cells (2000 x 2000, 10 km at 5 m), the largest chart the
  benchmarks cover. A simulation needs about ``BYTES_PER_CELL`` (41 bytes, measured with
  ``usv-guidance simulate`` at 1000^2 and 2000^2 cells: 106 and 229 MB) a cell; a trap escape
  field needs more.
* ``MAX_STEPS``: 1,000,000 simulation steps (max_time_s / dt_s): 11.6 days at 1 s, or
  about half an hour of computing at a millisecond a step.
* Physical ranges, well beyond any surface vessel, so that a typo or a 1e300 is caught:
  ``MAX_SPEED_MPS`` (100 m/s, 194 kn), ``MAX_TURN_RATE_DEG_S`` (3600 deg/s),
  ``MAX_ACCEL_MPS2`` (100 m/s^2), ``MAX_DISTANCE_M`` (20,000 km, half the Earth's
  circumference: any coordinate, radius or distance).
* And below: ``MIN_TURN_RATE_DEG_S`` (0.05 deg/s, a full circle in two hours: a laden VLCC
  turns several times faster) and ``MIN_ACCEL_MPS2`` (1e-4 m/s^2, 1 m/s gained in 2.8
  hours): a hull slower than these cannot be steered round anything, and a 1e-300 was
  once taken silently. ``MAX_HEADINGS`` (360, one a degree) bounds the planner's candidate
  ring: 1e7 headings took 1 GB and 43 s a step.
"""

from __future__ import annotations

MAX_GRID_CELLS = 4_000_000
BYTES_PER_CELL = 41
MAX_STEPS = 1_000_000
MAX_SPEED_MPS = 100.0
MAX_TURN_RATE_DEG_S = 3600.0
MAX_ACCEL_MPS2 = 100.0
MIN_TURN_RATE_DEG_S = 0.05
MIN_ACCEL_MPS2 = 1e-4
MAX_HEADINGS = 360
MAX_DISTANCE_M = 2.0e7


def grid_problem(width: int, height: int, cell_size_m: float) -> str | None:
    """Why a grid of ``width`` x ``height`` cells is refused, or None when it is not."""
    cells = width * height
    if cells <= MAX_GRID_CELLS:
        return None
    need_gb = cells * BYTES_PER_CELL / 1e9
    return (f"{width} x {height} cells of {cell_size_m:g} m = {cells:,} cells would need about {need_gb:,.1f} GB; "
            f"the limit is {MAX_GRID_CELLS:,} cells (2000 x 2000): use larger cells")


def steps_problem(max_time_s: float, dt_s: float) -> str | None:
    """Why a run of ``max_time_s`` in steps of ``dt_s`` is refused, or None when it is not."""
    steps = max_time_s / dt_s
    if steps <= MAX_STEPS:
        return None
    return (f"max_time_s / dt_s = {max_time_s:g} / {dt_s:g} = {steps:.3g} steps; the limit is {MAX_STEPS:,}: "
            "a longer step or a shorter run")
