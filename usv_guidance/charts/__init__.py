"""Nautical charts (IHO S-57 ENC) as the static world: cells read with pyogrio (``enc``), the
features a vessel must keep off for her draft (``rules``), a vector store in the local
frame that answers point and leg queries and rasterises windows for the planner
(``store``, ``raster``), and an S-52-like plot (``plot``)."""

from usv_guidance.charts.enc import ChartError, read_cells
from usv_guidance.charts.rules import HAZARD, LAND, SHALLOW, UNCHARTED, WATER, ChartVessel, read_chart
from usv_guidance.charts.store import ChartStore, chart_store

__all__ = ["HAZARD", "LAND", "SHALLOW", "UNCHARTED", "WATER", "ChartError", "ChartStore", "ChartVessel",
           "chart_store", "read_cells", "read_chart"]
