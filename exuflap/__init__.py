"""exuflap: loads of a flexible flapping wing on its wind-tunnel rig.

MST / MST-Stall strip aerodynamics (``exuflap.aero``, pure numpy) coupled to an Exudyn
multibody model of the crank-rocker rig and its load cells (``exuflap.rig``).

The Python API is the command line's: :func:`run`, :func:`sweep`, :func:`info`,
:func:`identify`, :func:`compare`, :func:`plot`, :func:`animate`, :func:`view`, :func:`versions` (``--version``) (:mod:`exuflap.api`).
"""
from .version import __version__  # noqa: F401
from .config import RunConfig, load_run, load_wing  # noqa: F401
from .errors import SimulationError, UserError  # noqa: F401
from .api import animate, compare, identify, info, plot, run, sweep, versions, view  # noqa: F401
