"""Ball flight: the aerodynamic model, table and net contacts, and aiming shots at targets.

* :mod:`.flight` — drag and Magnus constants, the acceleration, RK4 integration of free flights;
* :mod:`.contact` — the table's and the net's contact constants and the rigid-ball bounce;
* :mod:`.tables` — the launch table, integrated once on a grid and kept in a checked disk cache;
* :mod:`.aiming` — the launch that lands a ball on a target and where a launched ball lands;
* :mod:`.grid` — the multilinear grid interpolator they read the table with.

The public names are re-exported here (``from pingpong_irl.ballistics import launch``).
"""

from .aiming import Launch, landing, launch, launch_between
from .contact import (
                      MOMENT_OF_INERTIA_FACTOR,
                      NET_FRICTION,
                      NET_RESTITUTION,
                      TABLE_FRICTION,
                      TABLE_RESTITUTION,
                      table_bounce,
)
from .flight import (
                      AIR_DENSITY,
                      CROSS_SECTION,
                      DRAG_COEFFICIENT,
                      DRAG_FACTOR,
                      LIFT_SLOPE,
                      MAGNUS_FACTOR,
                      acceleration,
                      integrate,
                      topspin_vector,
)
from .grid import GridLookup
from .tables import TABLE_VERSION, LaunchTable, launch_table, launch_table_problem, load_launch_table

__all__ = [
    "AIR_DENSITY", "DRAG_COEFFICIENT", "LIFT_SLOPE", "CROSS_SECTION", "DRAG_FACTOR", "MAGNUS_FACTOR",
    "acceleration", "topspin_vector", "integrate",
    "MOMENT_OF_INERTIA_FACTOR", "TABLE_RESTITUTION", "TABLE_FRICTION", "NET_RESTITUTION", "NET_FRICTION",
    "table_bounce",
    "Launch", "launch", "launch_between", "landing",
    "TABLE_VERSION", "LaunchTable", "launch_table", "load_launch_table", "launch_table_problem",
    "GridLookup",
]
