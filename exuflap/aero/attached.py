"""The flow terms MST and MST-Stall share (paper Eq. 1-5, 7-8, 13; mst-spec 3, 4.1, 5), all strips at once.

Angles (radians):
  alpha_tot  total 3/4-chord angle (v_n,LE + 3/4 c theta_dot)/U + (theta_bar - sin theta_bar)
             The last term is DeLaurier's linearisation: he writes U theta_bar where the
             section frame gives U sin(theta_bar); with it a static strip at theta_bar gets
             alpha_tot = theta_bar exactly (mst-spec 6.1). Pass theta_bar = 0 for the plain
             section-frame angle (the filter needs no theta_bar otherwise, mst-spec 5).
  alpha_eff  alpha' + theta_bar = AR/(2+AR) (alpha_lag,tot + alpha0) - alpha0 (mst-spec 3.1
             identity), where alpha_lag,tot is the lagged total angle (fixed-k or filter) and
             AR/(2+AR) is the finite-wing factor (:mod:`exuflap.aero.finite_wing`).
  gamma      MST-Stall 1/4-chord relative angle, Eq. 13 with atan2. With downwash 'lag'
             (w = U(alpha - alpha')) its numerator is U alpha_eff - c theta_dot/2, i.e. gamma
             is exactly the angle of DeLaurier's velocity V to the chord (mst-spec 4.1).
The separated cross-flow terms (Eq. 7-8) are shared as well: both models fall back on them.
"""
from __future__ import annotations

import math
from typing import NamedTuple, Optional

import numpy as np

from . import lag as _lag

TWO_PI = 2.0 * math.pi


def constants(c, dy, speed_m_s, density, viscosity, aspect_ratio, frequency_hz, tb, params, options) -> dict:
    """Everything of the shared terms that depends on the strips' fixed inputs only (chord,
    width, flow, aspect ratio, frequency, theta_bar, parameters), not on the motion."""
    U = float(speed_m_s)
    rho = float(density)
    inv_U = 1.0 / U
    ar = float(aspect_ratio)
    c1 = float(_lag.scherer_c1(ar))
    c2 = float(_lag.scherer_c2(ar))
    k = {"U": U, "rho": rho, "inv_U": inv_U, "ar": ar, "c1": c1, "c2": c2,
         "lin": tb - np.sin(tb)}                    # DeLaurier's U theta_bar vs U sin(theta_bar)
    if options.lag == "fixed-k":
        kk = (math.pi * frequency_hz * inv_U) * c   # reduced frequency omega c / (2U)
        k2 = kk * kk
        denom = 1.0 / (k2 + c2 * c2)
        k["Fp"] = 1.0 - c1 * k2 * denom
        Gk = -c1 * c2 * denom                       # G'/k, finite at k = 0
        k["gk_c"] = (0.5 * inv_U) * c * Gk          # (c/2U) G'/k
    else:
        k["filter_rate"] = _lag.filter_rate(U, c, ar)
    cdy = c * dy
    c2dy = c * cdy
    k["cdy"] = cdy
    k["na_coef"] = (0.25 * rho * math.pi) * c2dy
    k["ma_coef"] = -(rho * math.pi) * c2dy
    k["ma_td"] = c / 16.0 * U
    k["ma_tdd"] = c * c / 128.0
    if options.friction == "constant":
        cdf = params.cd_friction
    else:
        # DeLaurier's two-sided turbulent flat-plate value with the free-stream Reynolds number
        # (mst-spec 3.2, "or U c / nu"): constant per strip, so no switch with the local flow.
        re = np.maximum(rho * U * c / float(viscosity), 10.0)
        cdf = 0.89 / np.log10(re) ** 2.58
    k["df_coef"] = (0.5 * rho) * cdf
    k["qc4"] = 0.25 * c
    k["qc2"] = 0.5 * c
    return k


class FlowTerms(NamedTuple):
    """Shared per-strip terms of one evaluation ((n,) arrays)."""

    Vx: np.ndarray             # tangential relative flow V_x (+ w_i.e_c with the lifting line)
    ctd: np.ndarray            # c theta_dot
    alpha_tot: np.ndarray
    lag_y: Optional[np.ndarray]
    alpha_eff: np.ndarray
    q_c: np.ndarray            # rho U V / 2 c dy
    cn_circ: np.ndarray        # 2 pi (alpha' + theta_bar + alpha0)
    suction_angle: np.ndarray  # Eq. 4 / 15 bracket
    n_a: np.ndarray            # apparent-mass normal force at mid-chord (Eq. 2)
    m_a: np.ndarray            # apparent-mass couple (mst-spec 3.5)
    d_f: np.ndarray            # friction drag (Eq. 5)
    gamma: np.ndarray          # Eq. 13
    num: np.ndarray            # gamma's numerator (normal flow at 1/4 chord)
    hyp: np.ndarray            # sqrt(V_x^2 + num^2)
    sep_N: np.ndarray          # separated normal force (Eq. 7-8), at mid-chord
    sep_M: np.ndarray          # separated moment about the LE


def kinematic_angle(kin, c, K):
    """The total 3/4-chord angle alpha_tot and its rate alpha_dot (mst-spec 2, 3.1)."""
    inv_U = K["inv_U"]
    ctd = c * kin.theta_dot
    alpha_tot = (kin.v_n_le + 0.75 * ctd) * inv_U + K["lin"]   # lin = theta_bar - sin(theta_bar)
    alpha_dot = (kin.v_n_le_dot + 0.75 * c * kin.theta_ddot) * inv_U
    return alpha_tot, alpha_dot


def flow_terms(kin, c, tb, K, params, options, lag_state, n, finite, induced=None, cross=None) -> FlowTerms:
    """The shared terms of MST and MST-Stall at one instant.

    ``finite``: the evaluation's :class:`~exuflap.aero.finite_wing.FiniteWingTerms` (the
    finite-wing factor on the lagged angle, and w0 for MST-Stall's ``downwash = "w0"``).
    ``induced``: with the lifting line (mst-spec 10.4), its
    :class:`~exuflap.aero.lifting_line.LiftingLineState` of this instant: the lagged
    circulation angle, the flow the bound vortex feels on top of it and the induced chordwise
    velocity replace the lag, the finite-wing factor and w0 here (``finite`` is then unused).
    ``cross``: :func:`cross_flow` of this instant when the caller has it already."""
    U, rho, inv_U, c1 = K["U"], K["rho"], K["inv_U"], K["c1"]
    a0 = params.alpha0

    Vx = kin.V_x
    vn = kin.v_n_le
    td = kin.theta_dot
    tdd = kin.theta_ddot
    ctd = c * td                                   # c theta_dot, used by every angle

    # --- 3/4-chord total angle and wake lag (mst-spec 3.1, 5)
    alpha_tot = (vn + 0.75 * ctd) * inv_U + K["lin"]   # lin = theta_bar - sin(theta_bar)
    lag_y = None
    if induced is not None:
        alpha_eff = induced.alpha_eff                  # L[alpha_tot + alpha_i] (Eq. 10.6)
        lag_y = induced.lag_y
    elif options.lag == "fixed-k":
        # F'(k), (c/2U) G'(k)/k at k = omega c / 2U: constants of the run
        alpha_dot = (kin.v_n_le_dot + 0.75 * c * tdd) * inv_U
        # F' alpha + (c/2U)(G'/k) alpha_dot + theta_bar, alpha = alpha_tot - theta_bar
        lag_tot = K["Fp"] * (alpha_tot - tb) + K["gk_c"] * alpha_dot + tb
    else:
        if lag_state is None:
            y = alpha_tot                          # steady start (mst-spec 5)
        elif isinstance(lag_state, (_lag.FilterState, tuple)):
            y_n, a_n, dt = ((lag_state.y, lag_state.alpha, lag_state.dt)
                            if isinstance(lag_state, _lag.FilterState) else lag_state)
            y = _lag.filter_step(y_n, a_n, alpha_tot, float(dt), K["filter_rate"])
        else:
            y = as_strip_array("lag_state", lag_state, n)
        lag_y = np.array(y, dtype=float, copy=True)
        lag_tot = (1.0 - c1) * alpha_tot + c1 * y
    if induced is None:
        # the finite-wing factor: AR/(2+AR) for the uniform model (finite_wing)
        alpha_eff = finite.factor * (lag_tot + a0) - a0   # alpha' + theta_bar
        Vx_c = Vx
        w_n = U * alpha_eff - 0.5 * ctd            # normal flow at 1/4 chord (DeLaurier's V)
    else:
        # the flow the bound vortex feels (Eq. 10.11): chordwise V_x + w_i.e_c, normal the
        # circulation angle's less the lifting-surface part it does not feel
        Vx_c = Vx + induced.dvx
        w_n = U * (alpha_eff + induced.vortex_shift) - 0.5 * ctd

    # --- speeds and common factors
    V = np.sqrt(Vx_c * Vx_c + w_n * w_n)
    cdy = K["cdy"]
    q_c = (0.5 * rho * U) * V * cdy                # rho U V / 2 c dy
    cn_circ = TWO_PI * (alpha_eff + a0)
    suction_angle = alpha_eff - 0.25 * ctd * inv_U  # Eq. 4 / 15 bracket
    v2dot = kin.v_n_le_dot + 0.5 * c * tdd         # U alpha_dot_tot - c theta_ddot / 4
    n_a = K["na_coef"] * v2dot                     # Eq. 2, (rho pi c^2 dy / 4) at mid-chord
    # mst-spec 3.5: -rho pi c^2 dy (c U theta_dot / 16 + c^2 theta_ddot / 128)
    m_a = K["ma_coef"] * (K["ma_td"] * td + K["ma_tdd"] * tdd)
    # Eq. 5 (rho/2 Cd_f c dy, Cd_f constant or DeLaurier's flat-plate value); |V_x| keeps it a
    # drag in reverse flow
    d_f = K["df_coef"] * Vx * np.abs(Vx) * cdy

    # --- gamma (Eq. 13); the mean downwash w0 is a finite-wing term too (finite_wing)
    if induced is not None and options.model == "mst-stall" and options.downwash == "w0":
        # w of Eq. 13 is then the instantaneous induced normal velocity at the bound vortex
        num = vn + U * (induced.alpha_ind + induced.vortex_shift) + 0.25 * ctd
        hyp = np.sqrt(Vx_c * Vx_c + num * num)
    elif induced is None and finite.w0 is not None:
        num = vn - finite.w0 + 0.25 * ctd
        hyp = np.sqrt(Vx * Vx + num * num)
    else:
        num = w_n
        hyp = V
    gamma = np.arctan2(num, Vx_c)

    # --- separated (Eq. 7-8): cross-flow drag of the surface the flow strikes
    cd_c, V_n, V_hat = cross_flow(kin, ctd, params, options) if cross is None else cross
    sep_N = cd_c * (0.5 * rho) * V_hat * V_n * cdy + 0.5 * n_a
    sep_M = m_a - K["qc2"] * sep_N
    return FlowTerms(Vx_c, ctd, alpha_tot, lag_y, alpha_eff, q_c, cn_circ, suction_angle, n_a, m_a, d_f,
                     gamma, num, hyp, sep_N, sep_M)


class SwitchTerms(NamedTuple):
    """What the regime tests read (``switch_angles`` of the models): a lighter FlowTerms."""

    alpha_eff: np.ndarray
    ctd: np.ndarray
    gamma: np.ndarray


def switch_terms(kin, c, K, options, induced) -> SwitchTerms:
    """The regime-test inputs of a lifting-line solution (mst-spec 10.5), without the loads:
    the circulation angle and gamma of Eq. 13 in the flow the bound vortex feels (Eq. 10.11)."""
    U = K["U"]
    ctd = c * kin.theta_dot
    vx = kin.V_x + induced.dvx
    if options.model == "mst-stall" and options.downwash == "w0":
        num = kin.v_n_le + U * (induced.alpha_ind + induced.vortex_shift) + 0.25 * ctd
    else:
        num = U * (induced.alpha_eff + induced.vortex_shift) - 0.5 * ctd
    return SwitchTerms(induced.alpha_eff, ctd, np.arctan2(num, vx))


def cross_flow(kin, ctd, params, options):
    """(cd_c, V_n, V_hat) of Eq. 7: the cross-flow coefficient of the surface the flow strikes
    (lower when the mid-chord normal flow V_n > 0, mst-spec section 0), V_n, and the mid-chord
    resultant speed."""
    V_n = kin.v_n_le + 0.5 * ctd
    Vx = kin.V_x
    V_hat = np.sqrt(Vx * Vx + V_n * V_n)
    hit_lower = V_n > 0.0
    if options.cross_flow == "swapped":
        hit_lower = ~hit_lower
    return np.where(hit_lower, params.cd_cross_lower, params.cd_cross_upper), V_n, V_hat


def as_strip_array(name, value, n):
    """``value`` as an (n,) float array (a scalar is broadcast); ValueError naming ``name``."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        return np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(f"strips: {name} must be a scalar or have shape ({n},), got {arr.shape}")
    return arr


def regime_window(x, lo, hi, blend):
    """Weight of 'inside [lo, hi]': sharp indicator, or a tanh blend of width ``blend``."""
    if blend > 0.0:
        return 0.25 * (1.0 + np.tanh((x - lo) / blend)) * (1.0 + np.tanh((hi - x) / blend))
    return ((x >= lo) & (x <= hi)).astype(float)


def attached_regime(stall_x, hold, params, options, n):
    """(att (bool), w_att, regime int8 array 0/2, the test angles used) of Eq. 6 / 17: the
    attached-range test on ``stall_x`` or, with ``hold``, on the held angles."""
    if hold is not None:
        stall_x = as_strip_array("hold", hold[0], n)
    blend = options.blend_rad
    att = (stall_x >= params.alpha_stall_min) & (stall_x <= params.alpha_stall_max)
    w_att = regime_window(stall_x, params.alpha_stall_min, params.alpha_stall_max, blend) if blend > 0.0 else att
    regime = np.where(att, np.int8(0), np.int8(2))
    return att, w_att, regime


def turned_circulatory(t, params):
    """(n_c, t_s, d_cam): the circulatory normal force, the leading-edge suction and the camber
    term in the relative flow's direction gamma (Eq. 14-16), per strip."""
    # cos/sin of gamma without trig; hyp = 0 only when V_x = num = 0, where q_c = 0 anyway
    safe = np.maximum(t.hyp, 1e-300)
    cos_g = t.Vx / safe
    q_c = t.q_c
    n_c = t.cn_circ * cos_g * q_c                                                  # Eq. 14
    t_s = (params.eta_s * TWO_PI) * t.suction_angle * (t.num / safe) * q_c        # Eq. 15
    d_cam = (-TWO_PI * params.alpha0) * t.alpha_eff * cos_g * q_c                  # Eq. 16
    return n_c, t_s, d_cam


def attached_loads(t, K, c, params, n_c, t_s, d_cam):
    """(normal, chordwise, moment about the LE) of an attached strip from its circulatory part
    (Eq. 1 / 14), suction (Eq. 2 / 15) and camber term (Eq. 3 / 16): the apparent-mass force
    at mid-chord, friction drag and the section's own moment added (Eq. 4-5, mst-spec 3)."""
    m_ac = params.cm_ac * t.q_c * c
    n_a = t.n_a
    normal = n_c + n_a
    chordwise = t_s - d_cam - t.d_f
    moment = m_ac + t.m_a - K["qc4"] * n_c - K["qc2"] * n_a
    return normal, chordwise, moment
