"""usv-guidance: LSDA-APF collision-avoidance guidance for unmanned surface vessels.

Unit contract (holds for every public name in this package):

* distances and positions in metres, times in seconds, speeds in m/s;
* the local frame is ENU: ``east_m`` (x) and ``north_m`` (y) from a local origin;
* headings, courses and bearings in degrees, nautical convention: 0 = north,
  90 = east, clockwise, wrapped to [0, 360);
* grid indices ``(ix, iy)`` count cells along east and north from the grid's
  south-west corner; cell ``(ix, iy)`` spans ``[ix, ix+1) x [iy, iy+1)`` cells.

The potential-field equations of the paper (Eq. 4-12) are evaluated with
distances in *cells*, so that Table 2's parameters (xi 15.2, eta 4.5, rho0 2.0)
mean the same thing at any cell size; everything outside ``fields`` works in
metres.

The core (geometry, grid, fields, colregs, encounters, kinematics, planners,
guidance, scenario, sim) is pure Python + numpy/scipy: no sockets, no clocks.
"""

from usv_guidance.errors import ScenarioError, UsvGuidanceError
from usv_guidance.grid import OccupancyGrid
from usv_guidance.messages import Move, OwnShip, Target

__all__ = [
    "Move",
    "OccupancyGrid",
    "OwnShip",
    "ScenarioError",
    "Target",
    "UsvGuidanceError",
]
__version__ = "0.1.0"
