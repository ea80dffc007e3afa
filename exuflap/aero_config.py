"""Config -> kernel inputs: the only place where ``exuflap.config`` meets ``exuflap.aero``.

``aero/`` must not import config (DESIGN.md import direction), so the conversion of the
user-facing, degree-valued ``WingAero`` / ``AeroConfig`` into the kernel's radian-valued
``AeroParams`` / ``AeroOptions`` lives here, shared by the prescribed analysis and the rig
coupling.
"""
from __future__ import annotations

import math

from .aero.flap import FlapSeries
from .aero import induced_compiled
from .aero.geometry import mean_incidence
from .aero.params import AeroOptions, AeroParams
from .aero.strips import Flow, StripSet
from .errors import UserError


def aero_inputs_from_config(cfg):
    """(AeroParams, AeroOptions) of a RunConfig.

    The dynamic band defaults to ``aero.dynamic_band_factor`` x the stall limits when the wing
    file gives no explicit ``alpha_dynamic_*_deg`` (mst-spec 4.3). For ``aero.model = 'none'``
    the options carry the default model name (the kernel is then not called at all); record
    ``cfg.aero.model`` itself with the results.
    """
    a = cfg.wing.aero
    try:
        params = AeroParams.from_degrees(
            eta_s=a.eta_s, cd_friction=a.cd_friction, cd_cross_upper=a.cd_cross_upper,
            cd_cross_lower=a.cd_cross_lower, alpha0_deg=a.alpha0_deg,
            alpha_stall_max_deg=a.alpha_stall_max_deg, alpha_stall_min_deg=a.alpha_stall_min_deg,
            alpha_dynamic_max_deg=a.alpha_dynamic_max_deg, alpha_dynamic_min_deg=a.alpha_dynamic_min_deg,
            cm_ac=a.cm_ac, dynamic_band_factor=cfg.aero.dynamic_band_factor)
    except ValueError as exc:
        raise UserError(str(exc), file=cfg.wing.file, key="wing.aero") from None
    ac = cfg.aero
    try:
        options = AeroOptions(
            model=ac.model if ac.model != "none" else AeroOptions().model,
            lag=ac.lag, downwash=ac.downwash, pitch_rate_factor=ac.pitch_rate_factor,
            cross_flow=ac.cross_flow, friction=ac.friction, blend_rad=math.radians(ac.blend_deg),
            induced=ac.induced, kernel=ac.kernel)
    except ValueError as exc:
        raise UserError(str(exc), key="aero") from None
    if options.kernel == "compiled" and ac.model != "none":
        # imported here, once per process: a numba that is installed but refuses this numpy
        # is told like a missing one
        if not induced_compiled.available() or induced_compiled.kernels() is None:
            why = induced_compiled.unavailable_reason()
            state = f"which cannot be imported ({why})" if why else "which is not installed"
            raise UserError(f"aero.kernel = 'compiled' needs numba, {state}: pip install 'exuflap[fast]' "
                            "(or numba), or set aero.kernel = 'numpy'", key="aero.kernel")
    return params, options


def strip_set_from_config(cfg, chord, width, wings=None, mirror=False) -> StripSet:
    """The kernel's input object for strips of these chords and widths (all strips of both
    wings, in the caller's order) with the run's flow, aspect ratio, frequency, theta_bar,
    parameters and options; ``wings`` ((start, stop) of each wing's strips, root to tip) and
    ``mirror`` (the half rig's image wing) lay out the lifting line (mst-spec 10.2)."""
    params, options = aero_inputs_from_config(cfg)
    f = cfg.flow
    return StripSet(chord, width, Flow(f.speed_m_s, f.density_kg_m3, f.viscosity_pa_s), cfg.wing.aspect_ratio,
                    cfg.motion.frequency_hz, theta_bar_from_config(cfg), params, options,
                    wings=wings, mirror=mirror)


def options_record(cfg) -> dict:
    """The aerodynamic choices to store with results (interface.md ``options``)."""
    _, options = aero_inputs_from_config(cfg)
    d = options.as_dict()
    d["model"] = cfg.aero.model
    d["kinematics"] = cfg.aero.kinematics
    d["dynamic_band_factor"] = cfg.aero.dynamic_band_factor
    return d


def theta_bar_from_config(cfg) -> float:
    """Mean section incidence theta_bar (rad) of the rigid motion, for fixed-k (mst-spec 0).

    Root flapping: cycle mean of atan(cos(beta) tan(theta)) generalised to a wing pitch
    (``geometry.mean_incidence``) over the flap angle of :func:`flap_series` (Eq. 20 or the
    Fourier series); heave: pitch + wing pitch.
    """
    m = cfg.motion
    p, pw = math.radians(m.pitch_deg), math.radians(m.wing_pitch_deg)
    if m.kind == "plunge":
        return p + pw
    return mean_incidence(p, pw, math.radians(m.flap_mean_deg), math.radians(m.flap_amplitude_deg),
                          kinematics=cfg.aero.kinematics, beta_of_phase=flap_series(cfg).at_phase)


def flap_series(cfg) -> FlapSeries:
    """The prescribed flap angle (rad) of a RunConfig: ``motion.flap_fourier_deg`` as a Fourier
    series, else Eq. 20's theta_0 + theta_1 sin(2 pi f t) as the one-harmonic series (which
    gives the sinusoid's own numbers, bit for bit)."""
    m = cfg.motion
    omega = 2.0 * math.pi * m.frequency_hz
    if m.flap_fourier_deg is not None:
        return FlapSeries.from_coefficients([math.radians(v) for v in m.flap_fourier_deg], omega)
    return FlapSeries.sinusoid(math.radians(m.flap_mean_deg), math.radians(m.flap_amplitude_deg), omega)

