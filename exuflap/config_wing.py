"""The wing's tables of the configuration (``wing.*``: a wing file's keys) and the wing models'
own tables under ``structure.`` (``structure.ancf``), with the field helpers every table uses.

Split from :mod:`exuflap.config` by topic; that module re-exports these classes, so
``exuflap.config.WingConfig`` and the others stay where users find them. Validation is the
generic one of :func:`exuflap.config.from_dict` (types and the bounds in each field's metadata).
"""
from __future__ import annotations

import typing
from dataclasses import dataclass, field, is_dataclass

from . import planform_file

# --------------------------------------------------------------------------------------------
# Field helpers: the metadata carries allowed values / bounds (validation and messages from it).


def setting(default, *, choices=None, gt=None, ge=None, le=None, lt=None, doc=""):
    """A leaf key: its default and what validation allows (choices, bounds), with a doc line."""
    meta = {"choices": choices, "gt": gt, "ge": ge, "le": le, "lt": lt, "doc": doc}
    if isinstance(default, (list, dict)) or is_dataclass(default):
        return field(default_factory=lambda: default, metadata=meta)
    return field(default=default, metadata=meta)


def table(cls):
    """A sub-table of type ``cls`` (its docstring is the table's doc line)."""
    return field(default_factory=cls, metadata={"doc": cls.__doc__ or ""})


_f, _sub = setting, table
# --------------------------------------------------------------------------------------------
# Wing file (wings/*.toml)


@dataclass(frozen=True)
class WingAero:
    """Aerodynamic parameters of the wing section (paper Eq. 19/21, mst-spec 4.4)."""

    eta_s: float = _f(0.04, ge=0.0, le=1.0, doc="leading-edge suction efficiency")
    cd_friction: float = _f(0.014, ge=0.0, doc="chordwise friction-drag coefficient (Cd)f")
    cd_cross_upper: float = _f(2.1, ge=0.0, doc="post-stall cross-flow drag, upper surface (Cd)c1")
    cd_cross_lower: float = _f(2.9, ge=0.0, doc="post-stall cross-flow drag, lower surface (Cd)c2")
    alpha0_deg: float = _f(0.0, gt=-30.0, lt=30.0, doc="zero-lift angle")
    alpha_stall_max_deg: float = _f(7.2, gt=0.0, lt=90.0, doc="attached-flow upper limit")
    alpha_stall_min_deg: float = _f(-9.6, gt=-90.0, lt=0.0, doc="attached-flow lower limit")
    alpha_dynamic_max_deg: typing.Optional[float] = _f(
        None, gt=0.0, lt=90.0, doc="dynamic-stall band upper limit (default: aero.dynamic_band_factor x stall)")
    alpha_dynamic_min_deg: typing.Optional[float] = _f(
        None, gt=-90.0, lt=0.0, doc="dynamic-stall band lower limit (default: aero.dynamic_band_factor x stall)")
    cm_ac: float = _f(0.0, doc="section moment coefficient about the aerodynamic centre")


@dataclass(frozen=True)
class Plate:
    """Uniform plate of the wing skin (isotropic unless shear_modulus_pa is given)."""

    thickness_m: float = _f(0.006, gt=0.0)
    youngs_modulus_pa: float = _f(2.8e9, gt=0.0, doc="equivalent isotropic modulus (wings/rect-ar558.toml explains the choice)")
    poisson_ratio: float = _f(0.3, ge=0.0, lt=0.5)
    density_kg_m3: float = _f(160.0, gt=0.0)
    shear_modulus_pa: typing.Optional[float] = _f(
        None, gt=0.0, doc="twisting / in-plane shear modulus; default isotropic E/(2(1+nu))")


@dataclass(frozen=True)
class Spar:
    """Optional leading-edge spar (round tube); ``outer_diameter_m = 0`` means no spar."""

    outer_diameter_m: float = _f(0.0, ge=0.0)
    wall_thickness_m: float = _f(0.0, ge=0.0)
    youngs_modulus_pa: float = _f(70.0e9, gt=0.0)
    shear_modulus_pa: float = _f(5.0e9, gt=0.0)
    density_kg_m3: float = _f(1600.0, gt=0.0)


@dataclass(frozen=True)
class WingStructure:
    """Structure of one wing: a uniform plate plus an optional leading-edge spar."""

    plate: Plate = _sub(Plate)
    spar: Spar = _sub(Spar)


PLANFORM_KINDS = ("rectangular", "elliptic", "tapered", "table")
_FLOATS = typing.Optional[typing.Tuple[float, ...]]


@dataclass(frozen=True)
class PlanformConfig:
    """Planform of one wing (interface.md; geometry and checks: exuflap.planform). ``half_span_m``
    and ``chord_m`` (the root chord) are the wing's keys; a table gives both itself."""

    kind: str = _f("rectangular", choices=PLANFORM_KINDS)
    tip_chord_m: typing.Optional[float] = _f(None, doc="tapered: tip chord (>= 0)")
    tip_le_offset_m: typing.Optional[float] = _f(None, doc="tapered: tip leading edge, downstream positive")
    file: typing.Optional[str] = _f(None, doc="table: CSV with columns y_m, x_le_m, x_te_m, relative to the wing file")
    y_m: _FLOATS = _f(None, doc="table: stations from the root, 0 first, the tip last")
    x_le_m: _FLOATS = _f(None, doc="table: leading edge per station, from the root leading edge")
    x_te_m: _FLOATS = _f(None, doc="table: trailing edge per station")


@dataclass(frozen=True)
class WingConfig:
    """One wing (the right one; the left is its mirror image)."""

    file: typing.Optional[str] = _f(None, doc="wing file, relative to the run file; empty = built-in")
    name: str = _f("rect-ar558")
    half_span_m: float = _f(0.54, gt=0.0, doc="span of one wing, root to tip")
    chord_m: float = _f(2 * 0.54 / 5.58, gt=0.0, doc="chord (AR = 2 half_span / chord)")
    root_offset_m: float = _f(0.0, ge=0.0, doc="distance from the flapping hinge to the wing root")
    planform: PlanformConfig = _sub(PlanformConfig)
    aero: WingAero = _sub(WingAero)
    structure: WingStructure = _sub(WingStructure)

    @property
    def shape(self):
        """The planform's geometry (:class:`exuflap.planform.Planform`)."""
        return planform_file.planform_of(self)

    @property
    def area_m2(self) -> float:
        """Area of both wings (interface.md coefficients), from the planform."""
        return self.shape.area_m2

    @property
    def aspect_ratio(self) -> float:
        """(2 b)^2 / S of the whole wing: the MST's finite-wing factors take it (mst-spec 3.1)."""
        return self.shape.aspect_ratio

    @property
    def mean_chord_m(self) -> float:
        return self.shape.mean_chord_m


# --------------------------------------------------------------------------------------------
# The wing models' own tables (structure.<model>)


@dataclass(frozen=True)
class AncfConfig:
    """The ANCF plate wing (structure.model = "ancf"): ObjectANCFThinPlate mesh and integration."""

    span_elements: int = _f(8, ge=1, le=100, doc="ANCF plate elements along the span (ancf)")
    chord_elements: int = _f(2, ge=1, le=20, doc="ANCF plate elements along the chord (ancf)")
    integration: str = _f("reduced", choices=("reduced", "full"),
                          doc="reduced: Lobatto 3x3 membrane / Gauss 2x2 bending (no membrane locking); full: Gauss 5x5")
