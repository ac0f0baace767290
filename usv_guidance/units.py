"""Nautical units in SI, defined once: the nautical mile and the knot."""

NM_M = 1852.0
KNOT_MPS = NM_M / 3600.0
