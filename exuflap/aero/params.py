"""Kernel inputs: aerodynamic parameters (radians) and model options (mst-spec section 0).

Pure Python/numpy; the config layer converts ``WingAero``/``AeroConfig`` (degrees, user-facing)
into these (``exuflap.aero_config.aero_inputs_from_config``). The kernel validates again because
it is also called directly (rig coupling, identification, tests) and must refuse nonsense.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from typing import Optional

MODELS = ("mst", "mst-stall")
LAGS = ("fixed-k", "filter")
DOWNWASHES = ("lag", "w0")
CROSS_FLOWS = ("impinging", "swapped")
FRICTIONS = ("constant", "reynolds")
INDUCED = ("uniform", "lifting-line")
KERNELS = ("numpy", "compiled")


def _finite(name, value):
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
        raise ValueError(f"AeroParams.{name} must be a finite number, got {value!r}")


@dataclass(frozen=True)
class AeroParams:
    """Section parameters of MST / MST-Stall, angles in radians (paper Eq. 19/21, mst-spec 4.4).

    The defaults are the paper's rectangular wing (Eq. 21). ``alpha_dynamic_max/min`` default
    to ``dynamic_band_factor`` x the stall limits (mst-spec 4.3, Scherer's "twice the steady
    maximum"); pass ``None`` (e.g. in ``dataclasses.replace``) to re-derive them from new stall
    limits.
    """

    eta_s: float = 0.04
    cd_friction: float = 0.014
    cd_cross_upper: float = 2.1
    cd_cross_lower: float = 2.9
    alpha0: float = 0.0
    alpha_stall_max: float = math.radians(7.2)
    alpha_stall_min: float = math.radians(-9.6)
    alpha_dynamic_max: Optional[float] = None
    alpha_dynamic_min: Optional[float] = None
    cm_ac: float = 0.0
    dynamic_band_factor: float = 2.0

    def __post_init__(self):
        for name in ("eta_s", "cd_friction", "cd_cross_upper", "cd_cross_lower", "alpha0",
                     "alpha_stall_max", "alpha_stall_min", "cm_ac", "dynamic_band_factor"):
            _finite(name, getattr(self, name))
        if self.dynamic_band_factor < 1.0:
            raise ValueError(f"AeroParams.dynamic_band_factor must be >= 1, got {self.dynamic_band_factor}")
        # Fill the dynamic band from the stall limits (frozen: object.__setattr__ is the
        # documented way to finish construction).
        if self.alpha_dynamic_max is None:
            object.__setattr__(self, "alpha_dynamic_max", self.dynamic_band_factor * self.alpha_stall_max)
        if self.alpha_dynamic_min is None:
            object.__setattr__(self, "alpha_dynamic_min", self.dynamic_band_factor * self.alpha_stall_min)
        _finite("alpha_dynamic_max", self.alpha_dynamic_max)
        _finite("alpha_dynamic_min", self.alpha_dynamic_min)
        if not 0.0 <= self.eta_s <= 1.0:
            raise ValueError(f"AeroParams.eta_s must be in [0, 1], got {self.eta_s}")
        for name in ("cd_friction", "cd_cross_upper", "cd_cross_lower"):
            if getattr(self, name) < 0.0:
                raise ValueError(f"AeroParams.{name} must be >= 0, got {getattr(self, name)}")
        half_pi = 0.5 * math.pi
        if not -half_pi < self.alpha_stall_min < self.alpha_stall_max < half_pi:
            raise ValueError(
                "AeroParams stall limits in the wrong order: need -pi/2 < alpha_stall_min "
                f"({self.alpha_stall_min:.6g} rad) < alpha_stall_max ({self.alpha_stall_max:.6g} rad) < pi/2")
        if not self.alpha_stall_min < self.alpha0 < self.alpha_stall_max:
            raise ValueError(
                f"AeroParams.alpha0 ({self.alpha0:.6g} rad) must lie between the stall limits "
                f"[{self.alpha_stall_min:.6g}, {self.alpha_stall_max:.6g}] rad")
        if self.alpha_dynamic_max < self.alpha_stall_max or self.alpha_dynamic_min > self.alpha_stall_min:
            raise ValueError(
                "AeroParams dynamic band must contain the attached range: need alpha_dynamic_min "
                f"({self.alpha_dynamic_min:.6g}) <= alpha_stall_min ({self.alpha_stall_min:.6g}) and "
                f"alpha_stall_max ({self.alpha_stall_max:.6g}) <= alpha_dynamic_max ({self.alpha_dynamic_max:.6g}) rad")

    @classmethod
    def from_degrees(cls, *, eta_s, cd_friction, cd_cross_upper, cd_cross_lower, alpha0_deg,
                     alpha_stall_max_deg, alpha_stall_min_deg, alpha_dynamic_max_deg=None,
                     alpha_dynamic_min_deg=None, cm_ac=0.0, dynamic_band_factor=2.0) -> "AeroParams":
        """Build from the wing-file form (degrees at the edge, interface.md key names)."""
        rad = lambda v: None if v is None else math.radians(v)  # noqa: E731
        return cls(eta_s=eta_s, cd_friction=cd_friction, cd_cross_upper=cd_cross_upper,
                   cd_cross_lower=cd_cross_lower, alpha0=rad(alpha0_deg),
                   alpha_stall_max=rad(alpha_stall_max_deg), alpha_stall_min=rad(alpha_stall_min_deg),
                   alpha_dynamic_max=rad(alpha_dynamic_max_deg), alpha_dynamic_min=rad(alpha_dynamic_min_deg),
                   cm_ac=cm_ac, dynamic_band_factor=dynamic_band_factor)

    def to_degrees(self) -> dict:
        """Wing-file ``aero`` table (degrees), e.g. to write fitted values back."""
        d = math.degrees
        return {"eta_s": self.eta_s, "cd_friction": self.cd_friction,
                "cd_cross_upper": self.cd_cross_upper, "cd_cross_lower": self.cd_cross_lower,
                "alpha0_deg": d(self.alpha0), "alpha_stall_max_deg": d(self.alpha_stall_max),
                "alpha_stall_min_deg": d(self.alpha_stall_min),
                "alpha_dynamic_max_deg": d(self.alpha_dynamic_max),
                "alpha_dynamic_min_deg": d(self.alpha_dynamic_min), "cm_ac": self.cm_ac}

    def with_stall(self, alpha_stall_max=None, alpha_stall_min=None) -> "AeroParams":
        """New stall limits, dynamic band re-derived (factor x stall)."""
        return replace(self,
                       alpha_stall_max=self.alpha_stall_max if alpha_stall_max is None else alpha_stall_max,
                       alpha_stall_min=self.alpha_stall_min if alpha_stall_min is None else alpha_stall_min,
                       alpha_dynamic_max=None, alpha_dynamic_min=None)


def _choice(name, value, allowed):
    if value not in allowed:
        raise ValueError(f"AeroOptions.{name} = {value!r} is not allowed; allowed values: "
                         + ", ".join(repr(a) for a in allowed))


@dataclass(frozen=True)
class AeroOptions:
    """Model choices of mst-spec section 0 (defaults = the project defaults, seed-faithful).

    model             'mst' (DeLaurier, Eq. 1-8) | 'mst-stall' (paper Eq. 13-18)
    lag               'fixed-k' (F', G' at the flapping frequency) | 'filter' (one-state indicial, mst-spec 5)
    downwash          w in Eq. 13: 'lag' = U(alpha - alpha') | 'w0' = mean-lift downwash only
    pitch_rate_factor factor of c theta_dot / U in Eq. 18 (0.75 as printed)
    cross_flow        'impinging' (lower-surface coefficient when Vn > 0) | 'swapped'
    friction          'constant' (Cd)f | 'reynolds' 0.89 / log10(Re)^2.58
    blend_rad         width of a smooth (tanh) blend of the regime switches; 0 = sharp (paper)
    induced           'uniform': one finite-wing factor AR/(2+AR), one mean downwash and Jones' lag
                      for every strip (mst-spec 3.1, the paper's) | 'lifting-line': horseshoes on
                      both wings' instantaneous strips, circulation per evaluation (mst-spec 10)
    kernel            'numpy' | 'compiled': the per-evaluation work in numpy, or in numba-compiled
                      loops (exuflap.aero.induced_compiled; the same results to round-off): the
                      lifting line, MST-Stall's strip loads (either induced option), the section
                      states and the ffrf and spar wings' load application; MST's strip loads
                      have numpy only
    """

    model: str = "mst-stall"
    lag: str = "fixed-k"
    downwash: str = "lag"
    pitch_rate_factor: float = 0.75
    cross_flow: str = "impinging"
    friction: str = "constant"
    blend_rad: float = 0.0
    induced: str = "uniform"
    kernel: str = "numpy"

    def __post_init__(self):
        _choice("model", self.model, MODELS)
        _choice("lag", self.lag, LAGS)
        _choice("downwash", self.downwash, DOWNWASHES)
        _choice("cross_flow", self.cross_flow, CROSS_FLOWS)
        _choice("friction", self.friction, FRICTIONS)
        _choice("induced", self.induced, INDUCED)
        _choice("kernel", self.kernel, KERNELS)
        for name in ("pitch_rate_factor", "blend_rad"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0.0:
                raise ValueError(f"AeroOptions.{name} must be a finite number >= 0, got {v!r}")

    def as_dict(self) -> dict:
        """Plain dict, recorded with results (interface.md: summary.json ``options``)."""
        return asdict(self)
