"""The numbers the compiled kernels and the domain modules share (no numba here: importing
them costs nothing)."""

import math

# A square of a range, de * de + dn * dn, is within 3 ulp of the true square, and hypot (the C
# library's or Python's) within 1 ulp of the true range: a square above SURELY x another proves
# the range hypot gives is larger too, so a square can rule a range out before hypot runs.
SURELY = 1.0 + 1e-6

FAR_OVERESTIMATE_CELLS = 1.5 * math.sqrt(2.0)   # the most the far-field distance can overestimate

TINY_RHO = 1e-9            # keeps 1/rho finite on an obstacle's boundary (Eq. (6), (12))

REVERSAL_TOL_DEG = 1e-6    # a turn within this of -180 deg is a reversal, taken to starboard

# a turn of the hull of at least this is a turn: each half of a reversal the evaluation counts
# (sim.metrics.reversals), and the least course change the steadiness behaviour holds (an
# alteration) and the least it counts as turning back from one
MIN_TURN_DEG = 10.0
