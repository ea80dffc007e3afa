"""Run and wing configuration: typed, frozen dataclasses, loaded from TOML and validated once.

Every key of a run file (and of a wing file, under ``wing.``) is a dotted path into
:class:`RunConfig`, usable in files and with ``--set KEY=VALUE`` (interface.md). Keys that a
file leaves out take the built-in default case's values: the paper's rectangular wing on its
crank-rocker rig at pitch 20 deg, 6 m/s, 4 Hz, MST-Stall, reduced floating-frame wing.
SI units throughout; angles are degrees at this edge (``_deg``) and radians everywhere inside.
"""
from __future__ import annotations

import difflib
import math
import sys
import typing
from dataclasses import dataclass, field, fields, is_dataclass, replace
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from .aero.params import INDUCED as _KERNEL_INDUCED, KERNELS as _KERNELS, MODELS as _KERNEL_MODELS
from . import config_checks, planform_file
from .config_wing import (PLANFORM_KINDS, AncfConfig, Plate, PlanformConfig, Spar, WingAero,  # noqa: F401
                          WingConfig, WingStructure, setting as _f, table as _sub)
from .errors import UserError

_FLOATS = typing.Optional[typing.Tuple[float, ...]]
AERO_MODELS = tuple(_KERNEL_MODELS) + ("none",)   # the kernel's models (aero.params.MODELS) + wind off
# --------------------------------------------------------------------------------------------
# Run file (runs/*.toml)


@dataclass(frozen=True)
class FlowConfig:
    """Free stream."""

    speed_m_s: float = _f(6.0, gt=0.0)
    density_kg_m3: float = _f(1.225, gt=0.0)
    viscosity_pa_s: float = _f(1.81e-5, gt=0.0)


MOTION_KINDS = ("flap", "plunge")
DRIVES = ("crank-rocker", "sinusoid")


@dataclass(frozen=True)
class MotionConfig:
    """Prescribed motion: root flapping by Eq. 20 or spanwise-uniform heave."""

    kind: str = _f("flap", choices=MOTION_KINDS)
    drive: str = _f("crank-rocker", choices=DRIVES)
    frequency_hz: float = _f(4.0, gt=0.0)
    pitch_deg: float = _f(20.0, ge=-90.0, le=90.0, doc="mean pitch of the flapping axis, theta_bar_a")
    wing_pitch_deg: float = _f(0.0, ge=-90.0, le=90.0, doc="chord pitch against the flapping axis, theta_bar_w")
    flap_mean_deg: float = _f(3.16, gt=-90.0, lt=90.0, doc="theta_0 of Eq. 20")
    flap_amplitude_deg: float = _f(33.13, ge=0.0, lt=90.0, doc="theta_1 of Eq. 20")
    flap_fourier_deg: _FLOATS = _f(None, doc="[a0, a1, b1, a2, b2, ...]: the flap angle as a Fourier series "
                                   "instead of Eq. 20 (flap_mean/amplitude_deg then follow from it)")
    plunge_amplitude_m: float = _f(0.0, ge=0.0, doc="heave amplitude for kind = plunge")


@dataclass(frozen=True)
class AeroConfig:
    """Aerodynamic model and the options of mst-spec section 0."""

    model: str = _f("mst-stall", choices=AERO_MODELS)
    lag: str = _f("fixed-k", choices=("fixed-k", "filter"))
    strips: int = _f(20, ge=1, le=2000, doc="strips per wing")
    downwash: str = _f("lag", choices=("lag", "w0"), doc="w in Eq. 13: U(alpha - alpha') or w0")
    dynamic_band_factor: float = _f(2.0, ge=1.0, doc="dynamic band = factor x stall limits")
    pitch_rate_factor: float = _f(0.75, ge=0.0, doc="pitch-rate factor of Eq. 18")
    cross_flow: str = _f("impinging", choices=("impinging", "swapped"))
    friction: str = _f("constant", choices=("constant", "reynolds"))
    blend_deg: float = _f(0.0, ge=0.0, le=10.0, doc="width of the smooth regime blend; 0 = sharp")
    kinematics: str = _f("section-frame", choices=("section-frame", "scalar"))
    induced: str = _f("uniform", choices=_KERNEL_INDUCED, doc="one finite-wing factor, or the lifting line (mst-spec 10)")
    kernel: str = _f("numpy", choices=_KERNELS, doc="the per-evaluation work (the lifting line, MST-Stall's strip "
                     "loads, the section states, the ffrf and spar wings' load application) in numpy, or "
                     "compiled by numba (pip install "
                     "'exuflap[fast]'): the same loads to round-off, faster per evaluation, about 0.5 s more "
                     "start-up per process")


STRUCTURE_MODELS = ("none", "rigid", "ffrf", "beam", "spar", "ancf")


@dataclass(frozen=True)
class StructureConfig:
    """Structural model of the wings."""

    model: str = _f("ffrf", choices=STRUCTURE_MODELS)
    modes: int = _f(8, ge=1, le=60, doc="Craig-Bampton eigenmodes of the ffrf wing")
    span_elements: int = _f(12, ge=1, le=200, doc="plate elements along the span (ffrf)")
    chord_elements: int = _f(4, ge=1, le=50, doc="plate elements along the chord (ffrf)")
    beam_elements: int = _f(10, ge=1, le=200, doc="geometrically exact beam elements (beam)")
    spar_elements: int = _f(10, ge=1, le=200, doc="geometrically exact leading-edge spar elements, one rib per node (spar)")
    ancf: AncfConfig = _sub(AncfConfig)
    damping_ratio: float = _f(0.02, ge=0.0, lt=1.0, doc="stiffness-proportional damping, matched at mode 1")
    gravity_m_s2: float = _f(9.81, ge=0.0)


@dataclass(frozen=True)
class RigConfig:
    """Crank-rocker mechanism and test stand (link lengths are synthesized from Eq. 20)."""

    layout: str = _f("full", choices=("full", "half"), doc="both wings, or one wing using the symmetry")
    synthesis: str = _f("harmonic", choices=("extremes", "harmonic"), doc="theta_0/theta_1 = the time mean and first harmonic (Eq. 20's 'mean value and amplitude'), or the extremes' mid/half range")
    ground_length_m: float = _f(0.06, gt=0.0, doc="distance crank pivot - rocker pivot")
    rocker_length_m: float = _f(0.03, gt=0.0, doc="rocker arm from the flapping hinge to the coupler pin")
    link_density_kg_m3: float = _f(2700.0, gt=0.0)
    link_section_m: float = _f(0.006, gt=0.0, doc="square cross-section side of the links")
    ramp_cycles: float = _f(0.5, ge=0.0, doc="crank start-up ramp, in flap cycles")


@dataclass(frozen=True)
class SolverConfig:
    """Time integration (Exudyn generalized-alpha / Newmark) and coupling."""

    cycles: float = _f(3.0, gt=0.0)
    # 1/256 s (64 steps per 4 Hz cycle, exact in binary) and a Newton tolerance of 1e-4 keep the
    # default case's mean load-cell forces within 0.1 % of a 0.25 ms / 1e-6 reference and run it
    # in real time (benchmarks/rig_cycle.py, docs/validation.md); stiffer wings, or a resolved
    # high-frequency response (torsion ringing), want a smaller step.
    step_s: float = _f(0.00390625, gt=0.0)
    coupling: str = _f("implicit", choices=("implicit", "explicit", "iterative"))
    integrator: str = _f("generalized-alpha", choices=("generalized-alpha", "newmark"))
    spectral_radius: float = _f(0.7, ge=0.0, le=1.0)
    newton: str = _f("modified", choices=("modified", "full"))
    jacobian_iterations: int = _f(8, ge=1, le=100, doc="modified Newton: iterations on one Jacobian before a fresh one (Exudyn's maxModifiedNewtonIterations)")
    jacobian_contractivity: float = _f(0.5, gt=0.0, lt=1.0, doc="modified Newton: a fresh Jacobian when an iteration shrinks the residual by less (Exudyn's modifiedNewtonContractivity)")
    jacobian_update: str = _f("auto", choices=("auto", "every-step", "on-demand"), doc="modified Newton: a fresh Jacobian at every step's start (Exudyn's modifiedNewtonJacUpdatePerStep), or only when the iterations ask; auto: every step where the implicit coupling evaluates the strip loads in each residual, unless the wing model's own solver defaults say otherwise")
    relative_tolerance: float = _f(1.0e-4, gt=0.0, lt=1.0)
    iteration_tolerance: float = _f(1.0e-4, gt=0.0, doc="iterative coupling: elastic-deformation change")
    max_iterations: int = _f(20, ge=1)
    evaluate_cycles: float = _f(1.0, gt=0.0, doc="last cycles over which summary statistics are taken")


@dataclass(frozen=True)
class OutputConfig:
    """What a run writes."""

    plots: bool = _f(True)
    every: int = _f(1, ge=1, doc="write every N-th step to timeseries.csv")
    stations_m: _FLOATS = _f(None, doc="span stations of the right wing, from the root: section outputs")
    states: bool = _f(True, doc="store the states at each output step (states.npz: what 'exuflap animate' draws)")
    solution: bool = _f(False, doc="write Exudyn's solution file (solution.sol, large) for 'exuflap view'")


@dataclass(frozen=True)
class RunConfig:
    """A complete case. ``RunConfig()`` is the built-in default case."""

    wing: WingConfig = _sub(WingConfig)
    flow: FlowConfig = _sub(FlowConfig)
    motion: MotionConfig = _sub(MotionConfig)
    aero: AeroConfig = _sub(AeroConfig)
    structure: StructureConfig = _sub(StructureConfig)
    rig: RigConfig = _sub(RigConfig)
    solver: SolverConfig = _sub(SolverConfig)
    output: OutputConfig = _sub(OutputConfig)
    # The dotted keys a file, --set, a sweep or with_overrides gave explicitly. Not part of the
    # case (not compared, hashed or written): exuflap.case.resolve applies a wing model's own
    # solver defaults only to the solver keys outside it.
    given_keys: frozenset = field(default=frozenset(), compare=False, repr=False, metadata={"internal": True})

    # Derived values used throughout; kept as properties so they cannot drift from the inputs.
    @property
    def period_s(self) -> float:
        return 1.0 / self.motion.frequency_hz

    @property
    def end_time_s(self) -> float:
        return self.solver.cycles * self.period_s

    @property
    def dynamic_pressure_pa(self) -> float:
        return 0.5 * self.flow.density_kg_m3 * self.flow.speed_m_s ** 2

    def to_dict(self) -> dict:
        return to_dict(self)

    def with_overrides(self, overrides: dict, *, source="--set", base_dir=None) -> "RunConfig":
        """This case with dotted-key overrides, validated. ``wing.file`` loads that wing file
        (relative to ``base_dir``, default the current folder) in place of the wing; the other
        keys then apply on top of it."""
        d = self.to_dict()
        overrides = dict(overrides)
        given = set(self.given_keys) | set(overrides)
        base_dir = Path(base_dir) if base_dir is not None else Path.cwd()
        if "wing.file" in overrides:
            d["wing"] = {"file": overrides.pop("wing.file")}
            d = _resolve_wing(d, base_dir, source)
            given |= {"wing." + k for k in leaf_keys(d["wing"])}
        d = config_checks.apply_override_rules(d, overrides, base_dir, source)
        for key, value in overrides.items():
            _set_dotted(d, key, value, RunConfig, source)
        return replace(from_dict(RunConfig, d, source=source), given_keys=frozenset(given))


# --------------------------------------------------------------------------------------------
# Generic conversion and validation


def _schema_fields(cls):
    """The settable fields of a config dataclass (internal bookkeeping fields excluded)."""
    return [f for f in fields(cls) if not f.metadata.get("internal")]


def _hints(cls):
    names = {f.name for f in _schema_fields(cls)}
    return {k: v for k, v in typing.get_type_hints(cls).items() if k in names}


def leaf_keys(table: dict, prefix="") -> list:
    """Dotted keys of the values in a nested dict (``{"a": {"b": 1}}`` -> ``["a.b"]``)."""
    out = []
    for k, v in table.items():
        if isinstance(v, dict):
            out += leaf_keys(v, prefix + k + ".")
        else:
            out.append(prefix + k)
    return out


def _is_optional(tp):
    return typing.get_origin(tp) is typing.Union and type(None) in typing.get_args(tp)


def _base_type(tp):
    if _is_optional(tp):
        return next(a for a in typing.get_args(tp) if a is not type(None))
    return tp


def to_dict(obj) -> dict:
    """Nested plain dict of a config dataclass (None values are dropped: TOML has no null)."""
    out = {}
    derived = config_checks.derived_keys(obj)
    for f in _schema_fields(obj):
        v = getattr(obj, f.name)
        if f.name in derived:
            continue
        if is_dataclass(v):
            out[f.name] = to_dict(v)
        elif v is not None:
            out[f.name] = v
    return out


def _did_you_mean(name, options):
    close = difflib.get_close_matches(name, options, n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


def _convert(value, tp, key, source):
    base = _base_type(tp)
    if value is None and _is_optional(tp):
        return None
    if base is bool:
        if isinstance(value, bool):
            return value
        raise UserError(f"expected true or false, got {value!r}", file=source, key=key)
    if base is int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                return int(value)
            raise UserError(f"expected a whole number, got {value!r}", file=source, key=key)
        return value
    if base is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise UserError(f"expected a number, got {value!r}", file=source, key=key)
        value = float(value)
        if not math.isfinite(value):
            raise UserError(f"expected a finite number, got {value!r}", file=source, key=key)
        return value
    if base is str:
        if not isinstance(value, str):
            raise UserError(f"expected a string, got {value!r}", file=source, key=key)
        return value
    if typing.get_origin(base) is tuple:
        if not isinstance(value, (list, tuple)):
            raise UserError(f"expected a list of numbers, got {value!r}", file=source, key=key)
        return tuple(_convert(v, float, f"{key}[{i}]", source) for i, v in enumerate(value))
    raise TypeError(f"unsupported field type {tp} for {key}")  # pragma: no cover


def _check_bounds(value, meta, key, source):
    if value is None:
        return
    choices = meta.get("choices")
    if choices and value not in choices:
        allowed = ", ".join(f"'{c}'" for c in choices)
        raise UserError(f"'{value}' is not allowed; allowed values: {allowed}"
                        + _did_you_mean(str(value), choices), file=source, key=key)
    for name, op, text in (("gt", float.__gt__, ">"), ("ge", float.__ge__, ">="),
                           ("lt", float.__lt__, "<"), ("le", float.__le__, "<=")):
        bound = meta.get(name)
        if bound is not None and not op(float(value), float(bound)):
            raise UserError(f"must be {text} {bound}, got {value}", file=source, key=key)


def from_dict(cls, data: dict, *, source=None, prefix=""):
    """Build dataclass ``cls`` from a nested dict, defaults for what is missing.

    Unknown keys are user errors with a did-you-mean; types and bounds are checked here, once.
    """
    if not isinstance(data, dict):
        raise UserError(f"expected a table, got {data!r}", file=source, key=prefix.rstrip(".") or None)
    pre = config_checks.PRE.get(cls.__name__)
    if pre:
        data = pre(data, source, prefix)
    hints = _hints(cls)
    names = [f.name for f in _schema_fields(cls)]
    for k in data:
        if k not in names:
            raise UserError(f"unknown key{_did_you_mean(k, names)}; known keys here: {', '.join(names)}",
                            file=source, key=prefix + k)
    kwargs = {}
    if any(f.name == "given_keys" for f in fields(cls)):
        kwargs["given_keys"] = frozenset(leaf_keys(data))
    for f in _schema_fields(cls):
        if f.name not in data:
            continue
        key = prefix + f.name
        tp = hints[f.name]
        if is_dataclass(tp):
            kwargs[f.name] = from_dict(tp, data[f.name], source=source, prefix=key + ".")
        else:
            v = _convert(data[f.name], tp, key, source)
            _check_bounds(v, f.metadata, key, source)
            kwargs[f.name] = v
    obj = cls(**kwargs)
    check = config_checks.CHECKS.get(cls.__name__)
    if check:
        check(obj, source, prefix)
    return obj


def field_type_at(cls, parts, key, source):
    """The schema type of the dotted key ``parts`` (a list of names) under ``cls``; UserError
    naming ``key`` and ``source`` (with a did-you-mean) for a name that is not there."""
    tp = cls
    for i, p in enumerate(parts):
        if not is_dataclass(tp):
            raise UserError(f"'{'.'.join(parts[:i])}' is a value, not a table", file=source, key=key)
        hints = _hints(tp)
        if p not in hints:
            names = list(hints)
            raise UserError(f"unknown key{_did_you_mean(p, names)}; known keys here: {', '.join(names)}",
                            file=source, key=key)
        tp = hints[p]
    return tp


def _set_dotted(d: dict, key: str, value, root_cls, source):
    parts = key.split(".")
    field_type_at(root_cls, parts, key, source)
    node = d
    for p in parts[:-1]:
        node = node.setdefault(p, {})
        if not isinstance(node, dict):  # pragma: no cover - guarded by field_type_at
            raise UserError("not a table", file=source, key=key)
    node[parts[-1]] = value


def parse_value(text: str, key: str, root_cls=None, source="--set"):
    """Parse a ``--set`` value, typed from the schema: TOML literal, or a bare string."""
    root_cls = root_cls or RunConfig
    tp = field_type_at(root_cls, key.split("."), key, source)
    if is_dataclass(tp):
        raise UserError("is a table; set one of its keys", file=source, key=key)
    base = _base_type(tp)
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        if base is str:
            return text
        raise UserError(f"cannot read {text!r} as a value", file=source, key=key) from None
    if base is str and not isinstance(value, str):
        return text  # e.g. a name that happens to look like a number
    return value


def parse_set_options(items) -> dict:
    """``["a.b=1", ...]`` -> ``{"a.b": 1}`` (values typed from the schema)."""
    out = {}
    for item in items or ():
        if "=" not in item:
            raise UserError(f"--set takes KEY=VALUE, got {item!r}", key=None)
        k, v = item.split("=", 1)
        k = k.strip()
        out[k] = parse_value(v.strip(), k)
    return out


# --------------------------------------------------------------------------------------------
# Files


def read_toml(path) -> dict:
    path = Path(path)
    if not path.is_file():
        raise UserError("file not found" if not path.exists() else "not a file", file=path)
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise UserError(f"TOML syntax error: {exc}", file=path) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise UserError(f"cannot read: {exc}", file=path) from None


def _merge(base: dict, top: dict) -> dict:
    out = dict(base)
    for k, v in top.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def _resolve_wing(data: dict, base_dir: Path, source) -> dict:
    """Replace ``wing.file`` by the wing file's contents, with the run's wing keys on top."""
    wing = data.get("wing")
    if wing is None:
        return data
    if not isinstance(wing, dict):
        raise UserError("expected a table", file=source, key="wing")
    wing = planform_file.resolve_file(wing, base_dir, source, "wing.")   # a run's own [wing.planform] file
    file = wing.get("file")
    if file:
        if not isinstance(file, str):
            raise UserError(f"expected a path string, got {file!r}", file=source, key="wing.file")
        wpath = (base_dir / file).resolve()
        wdata = planform_file.resolve_file(read_toml(wpath), wpath.parent, wpath)
        # Check the wing file alone first, so errors name the wing file and its key.
        from_dict(WingConfig, wdata, source=wpath, prefix="")
        top = {k: v for k, v in wing.items() if k != "file"}
        wing = _merge(config_checks.merge_wing_tables(wdata, top), top)
        wing["file"] = str(wpath)
    return {**data, "wing": wing}


def load_wing(path) -> WingConfig:
    """A wing file alone (``exuflap info WING_FILE``)."""
    path = Path(path)
    data = planform_file.resolve_file(read_toml(path), path.resolve().parent, path)
    data = {**data, "file": str(path.resolve())}
    return from_dict(WingConfig, data, source=path)


SWEEP_KEY = "sweep"


def load_run(path=None, overrides=None, *, allow_sweep=False):
    """Load a run file (or the built-in default case when ``path`` is None), apply ``--set``.

    Returns ``RunConfig``; with ``allow_sweep`` returns ``(RunConfig, sweep_table)``.
    """
    data, source, base_dir = {}, None, Path.cwd()
    if path is not None:
        source = Path(path)
        data = read_toml(source)
        base_dir = source.resolve().parent
        if is_wing_file(data):
            raise UserError("this is a wing file; a run file has tables wing, flow, motion, ...",
                            file=source)
    sweep = data.pop(SWEEP_KEY, None)
    if sweep is not None and not allow_sweep:
        raise UserError("a sweep file goes to 'exuflap sweep', not 'exuflap run'", file=source, key="sweep")
    data = _resolve_wing(data, base_dir, source)
    cfg = from_dict(RunConfig, data, source=source)
    if overrides:
        cfg = cfg.with_overrides(overrides)
    if allow_sweep:
        return cfg, sweep
    return cfg


def is_wing_file(data: dict) -> bool:
    return "half_span_m" in data or "chord_m" in data or "planform" in data


def all_keys(cls=RunConfig, prefix="") -> list:
    """Every settable dotted key (for help texts and did-you-mean)."""
    out = []
    for name, tp in _hints(cls).items():
        if is_dataclass(tp):
            out += all_keys(tp, prefix + name + ".")
        else:
            out.append(prefix + name)
    return out
