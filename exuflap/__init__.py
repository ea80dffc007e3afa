"""exuflap: loads of a flexible flapping wing on its wind-tunnel rig.

MST / MST-Stall strip aerodynamics (``exuflap.aero``, pure numpy) coupled to an Exudyn
multibody model of the crank-rocker rig and its load cells (``exuflap.rig``).
"""
__version__ = "0.1.0"

from .config import RunConfig, load_run, load_wing  # noqa: E402,F401
from .errors import SimulationError, UserError  # noqa: E402,F401
from .cli import info, run  # noqa: E402,F401  (Python API = the CLI commands)
from . import compare, sweep  # noqa: E402,F401  (callable modules: exuflap.sweep(...), exuflap.compare(...))
