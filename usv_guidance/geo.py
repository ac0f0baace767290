"""LocalFrame: geodetic latitude/longitude <-> local east/north metres (pyproj).

The local frame is an azimuthal equidistant projection centred on the origin
(home or the first waypoint): distances and bearings *from the origin* are exact,
and within the few kilometres of a USV mission the scale error elsewhere is below
1e-6 (a millimetre per kilometre), far under GNSS noise. It is the frame the
planner's grid lives in: x = east, y = north, metres.
"""

from __future__ import annotations

import math

import numpy as np
from pyproj import CRS, Transformer

from usv_guidance.errors import UsvGuidanceError


class LocalFrame:
    def __init__(self, lat0_deg: float, lon0_deg: float) -> None:
        if not (math.isfinite(lat0_deg) and math.isfinite(lon0_deg) and -90 <= lat0_deg <= 90 and -180 <= lon0_deg <= 180):
            raise UsvGuidanceError(f"local frame origin must be a valid lat, lon, not ({lat0_deg}, {lon0_deg})")
        self.lat0_deg = float(lat0_deg)
        self.lon0_deg = float(lon0_deg)
        aeqd = CRS.from_proj4(f"+proj=aeqd +lat_0={lat0_deg} +lon_0={lon0_deg} +x_0=0 +y_0=0 +ellps=WGS84 +units=m")
        self._fwd = Transformer.from_crs(CRS.from_epsg(4326), aeqd, always_xy=True)
        self._inv = Transformer.from_crs(aeqd, CRS.from_epsg(4326), always_xy=True)

    def geodetic2enu(self, lat_deg, lon_deg):
        """(east_m, north_m) of a geodetic point (scalars or arrays)."""
        e, n = self._fwd.transform(lon_deg, lat_deg)
        if np.ndim(e) == 0:
            return float(e), float(n)
        return np.asarray(e), np.asarray(n)

    def enu2geodetic(self, east_m, north_m):
        """(lat_deg, lon_deg) of a local point (scalars or arrays)."""
        lon, lat = self._inv.transform(east_m, north_m)
        if np.ndim(lat) == 0:
            return float(lat), float(lon)
        return np.asarray(lat), np.asarray(lon)

    def __repr__(self) -> str:
        return f"LocalFrame(lat0_deg={self.lat0_deg:.7f}, lon0_deg={self.lon0_deg:.7f})"
