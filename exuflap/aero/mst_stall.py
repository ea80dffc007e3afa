"""The paper's MST-Stall (Eq. 13-18, mst-spec 4): attached, dynamic-stall band, or separated.

Same interface as :mod:`exuflap.aero.mst`, from the same shared flow terms. In the dynamic
band (Eq. 18) the leading-edge suction is turned to the chord normal with sgn(gamma) and acts
with N_c at c/4; the chordwise force keeps camber and friction (mst-spec 4.3). Note: Eq. 18
has no plunge-rate term, so in steady flow strips between the stall limit and the
dynamic-band limit are in the dynamic band (regime 1), not separated.
"""
from __future__ import annotations

import numpy as np

from .attached import as_strip_array, attached_loads, attached_regime, regime_window, turned_circulatory

NAME = "mst-stall"


def section_loads(t, K, c, params, options, hold, n):
    """Loads of every strip and its regime (0 attached, 1 dynamic stall, 2 separated); switch
    angles (gamma of Eq. 17, x_dyn of Eq. 18)."""
    gamma = t.gamma
    n_c, t_s, d_cam = turned_circulatory(t, params)  # Eq. 14-16
    stall_x = gamma                                  # Eq. 17 (switch_angles)
    att_N, att_F, att_M = attached_loads(t, K, c, params, n_c, t_s, d_cam)
    att, w_att, regime = attached_regime(stall_x, hold, params, options, n)
    # Eq. 18: dynamic band
    x_dyn = gamma - options.pitch_rate_factor * t.ctd * K["inv_U"]
    switch_dyn = x_dyn
    if hold is not None:
        x_dyn = as_strip_array("hold", hold[1], n)
    in_band = (x_dyn >= params.alpha_dynamic_min) & (x_dyn <= params.alpha_dynamic_max)
    regime[~att & in_band] = 1
    ts_n = np.copysign(np.abs(t_s), gamma)
    dyn_N = att_N + ts_n
    dyn_F = -d_cam - t.d_f
    dyn_M = att_M - K["qc4"] * ts_n
    blend = options.blend_rad
    if blend > 0.0:
        w_band = regime_window(x_dyn, params.alpha_dynamic_min, params.alpha_dynamic_max, blend)
        w_not = 1.0 - w_att
        w_dyn = w_not * w_band
        w_sep = w_not - w_dyn
        normal = w_att * att_N + w_dyn * dyn_N + w_sep * t.sep_N
        chordwise = w_att * att_F + w_dyn * dyn_F
        moment = w_att * att_M + w_dyn * dyn_M + w_sep * t.sep_M
    else:
        normal = np.where(att, att_N, np.where(in_band, dyn_N, t.sep_N))
        chordwise = np.where(att, att_F, np.where(in_band, dyn_F, 0.0))
        moment = np.where(att, att_M, np.where(in_band, dyn_M, t.sep_M))
    return normal, chordwise, moment, regime, (stall_x, switch_dyn)


def switch_angles(t, K, options):
    """The regime-test angles of these flow terms: (gamma of Eq. 17, x_dyn of Eq. 18)."""
    return t.gamma, t.gamma - options.pitch_rate_factor * t.ctd * K["inv_U"]


def circulation_weight(switch, params, options):
    """Weight of each strip's bound circulation in what it sheds (mst-spec 10.5): 1 attached or
    in the dynamic band, 0 separated (blended switches in between), from the switch angles."""
    stall_x, x_dyn = switch
    blend = options.blend_rad
    w_att = regime_window(stall_x, params.alpha_stall_min, params.alpha_stall_max, blend)
    w_band = regime_window(x_dyn, params.alpha_dynamic_min, params.alpha_dynamic_max, blend)
    return w_att + (1.0 - w_att) * w_band


def regimes(switch, params, options):
    """Regime codes that the switch angles select (sharp tests of Eq. 17 and Eq. 18)."""
    stall_x, x_dyn = switch
    att = (stall_x >= params.alpha_stall_min) & (stall_x <= params.alpha_stall_max)
    regime = np.where(att, np.int8(0), np.int8(2))
    if x_dyn is not None:
        in_band = (x_dyn >= params.alpha_dynamic_min) & (x_dyn <= params.alpha_dynamic_max)
        regime[~att & in_band] = 1
    return regime
