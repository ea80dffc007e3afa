"""MST / MST-Stall strip aerodynamics: pure numpy, imports neither exudyn nor exuflap.config."""
from .params import AeroOptions, AeroParams  # noqa: F401
from .kinematics import StripKinematics, section_kinematics  # noqa: F401
from .strips import StripLoads, evaluate, loads_to_point_forces  # noqa: F401
from .geometry import mean_incidence, strip_layout  # noqa: F401
from .lag import FilterState, filter_step  # noqa: F401
