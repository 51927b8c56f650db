"""pathmpc: Model Predictive Control for car-like vehicles.

Path tracking and obstacle avoidance in road-aligned coordinates, longitudinal control, a
closed-loop simulator, scenario files (as ``pathmpc-sim``), the Monte Carlo tool and the dense
QP solver. Double precision; SI units and radians. See docs/python.md.
"""

from ._core import *  # noqa: F401,F403
from ._core import __version__  # noqa: F401
