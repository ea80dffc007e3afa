"""DeLaurier's modified strip theory (paper Eq. 1-8, mst-spec 3): attached or separated.

One model behind the kernel's small interface (:mod:`exuflap.aero.strips`):
``section_loads(t, K, c, params, options, hold, n) -> (normal, chordwise, moment, regime, switch)``
from the shared flow terms ``t`` (:func:`exuflap.aero.attached.flow_terms`).
"""
from __future__ import annotations

import numpy as np

from .attached import TWO_PI, attached_loads, attached_regime, regime_window, turned_circulatory

NAME = "mst"


def section_loads(t, K, c, params, options, hold, n):
    """Loads of every strip: normal force along e_n, chordwise toward the LE, moment about the
    LE (nose-up), the regime (0 attached, 2 separated) and the switch angles (stall_x, None)."""
    if options.induced == "lifting-line":
        # the Kutta-Joukowski components of the bound vortex in the flow it feels (mst-spec
        # 10.4): Eq. 14-16's forms, in place of DeLaurier's rho U V / 2 on both (10.0)
        n_c, t_s, d_cam = turned_circulatory(t, params)
    else:
        q_c = t.q_c
        n_c = t.cn_circ * q_c                        # Eq. 1
        t_s = (params.eta_s * TWO_PI) * t.suction_angle * t.suction_angle * q_c   # squared (mst-spec 3.2)
        d_cam = (-TWO_PI * params.alpha0) * t.alpha_eff * q_c   # Eq. 3
    stall_x = switch_angles(t, K, options)[0]
    att_N, att_F, att_M = attached_loads(t, K, c, params, n_c, t_s, d_cam)
    att, w_att, regime = attached_regime(stall_x, hold, params, options, n)
    if options.blend_rad > 0.0:
        w_sep = 1.0 - w_att
        normal = w_att * att_N + w_sep * t.sep_N
        chordwise = w_att * att_F
        moment = w_att * att_M + w_sep * t.sep_M
    else:
        normal = np.where(att, att_N, t.sep_N)
        chordwise = np.where(att, att_F, 0.0)
        moment = np.where(att, att_M, t.sep_M)
    return normal, chordwise, moment, regime, (stall_x, None)


def switch_angles(t, K, options):
    """The regime-test angles of these flow terms: (Eq. 6 bracket, None)."""
    return t.alpha_eff - 0.75 * t.ctd * K["inv_U"], None


def circulation_weight(switch, params, options):
    """Weight of each strip's bound circulation in what it sheds (mst-spec 10.5): 1 attached,
    0 separated (a blended switch in between), from the switch angles."""
    return regime_window(switch[0], params.alpha_stall_min, params.alpha_stall_max, options.blend_rad)


def regimes(switch, params, options):
    """Regime codes that the switch angles select (sharp test of Eq. 6)."""
    stall_x, _ = switch
    att = (stall_x >= params.alpha_stall_min) & (stall_x <= params.alpha_stall_max)
    return np.where(att, np.int8(0), np.int8(2))
