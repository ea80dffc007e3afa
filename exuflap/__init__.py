"""exuflap: loads of a flexible flapping wing on its wind-tunnel rig.

MST / MST-Stall strip aerodynamics (``exuflap.aero``, pure numpy) coupled to an Exudyn
multibody model of the crank-rocker rig and its load cells (``exuflap.rig``).
"""
__version__ = "0.1.0"

import os as _os

# One BLAS/OpenMP thread unless the user chose otherwise: the thread count changes the summation
# order of the plate model's linear algebra, so runs would differ in the last digits between a
# plain run and a sweep worker (which also forces 1); parallelism is by process (sweep --jobs).
# Effective when exuflap is imported before numpy (the CLI, and scripts that import it first).
for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_v, "1")

from .config import RunConfig, load_run, load_wing  # noqa: E402,F401
from .errors import SimulationError, UserError  # noqa: E402,F401
from .cli import info, run  # noqa: E402,F401  (Python API = the CLI commands)
from . import compare, sweep  # noqa: E402,F401  (callable modules: exuflap.sweep(...), exuflap.compare(...))


def __getattr__(name):
    # exuflap.identify(...) and exuflap.plot(DIR), the other two commands, load on first use
    # (they pull in the fitting and the result machinery that `exuflap --help` does not need)
    if name == "identify":
        import importlib

        return importlib.import_module(__name__ + ".identify")   # a callable module, as exuflap.sweep
    if name == "plot":
        from .plots import plot_dir
        return plot_dir
    raise AttributeError(f"module 'exuflap' has no attribute {name!r}")
