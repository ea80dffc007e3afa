"""The compiled twin of MST-Stall's strip loads (``aero.kernel = "compiled"``): the shared flow
terms (:func:`.attached.flow_terms`, Eq. 1-5, 7-8, 13) and :func:`.mst_stall.section_loads`
(Eq. 14-18) strip by strip in one loop, for the uniform finite wing (fixed-k or filter lag) and
for the lifting line's state (mst-spec 10.4). The same arithmetic as the numpy path, which stays
the reference (tests/test_compiled_adapter.py holds them together). Module level, so that numba's
on-disk cache keeps it; imported only through ``induced_compiled.kernels()``.

Per-strip constants ``S`` (rows, :data:`ROWS`) and scalars ``P`` (:data:`SCALARS`) are packed once
per strip set (``StripSet``); ``lag_mode``: 0 fixed-k, 1 filter with the state y given, 2 the
filter stepped exactly from (y_n, a_n) over dt (:func:`.lag.filter_step`), 3 the lifting line
(its state gives the lagged angle), 4 the filter's steady start (y = alpha_tot).
"""
from __future__ import annotations

import math

import numba
import numpy as np

njit = numba.njit(cache=True, nogil=True, error_model="numpy")

ROWS = ("c", "tb", "lin", "Fp", "gk_c", "filter_rate", "cdy", "na_coef", "ma_coef", "ma_td", "ma_tdd",
        "df_coef", "qc4", "qc2", "w0")
SCALARS = ("U", "rho", "inv_U", "c1", "alpha0", "factor", "cd_lower", "cd_upper", "eta_s", "cm_ac",
           "stall_min", "stall_max", "dyn_min", "dyn_max", "pitch_rate_factor", "blend")
TWO_PI = 2.0 * math.pi


@njit
def _window(x, lo, hi, blend):
    return 0.25 * (1.0 + math.tanh((x - lo) / blend)) * (1.0 + math.tanh((hi - x) / blend))


@njit
def mst_stall(V_x, v_n_le, v_n_le_dot, theta_dot, theta_ddot, S, P, lag_mode, lag_a, lag_b, dt, w0_mode,
              swapped, ind, hold_x, hold_dyn, has_hold, out, regime):
    """Loads of every strip: out (9, n) = normal, chordwise, moment about the LE, alpha_tot,
    alpha_eff, gamma, stall_x (gamma, Eq. 17), x_dyn (Eq. 18), lag_y; regime (n,) int8.

    lag_a, lag_b: the filter's y (lag_mode 1) or y_n, a_n (lag_mode 2); ind (4, n) = the lifting
    line's alpha_eff, vortex_shift, dvx, alpha_ind (lag_mode 3; lag_y is then nan: the lifting
    line's state carries it). w0_mode: Eq. 13's w is
    the uniform w0 (S row w0) or, with the lifting line, the induced normal velocity. hold_x,
    hold_dyn: the held regimes' test angles when has_hold."""
    n = V_x.shape[0]
    U, rho, inv_U, c1, a0, factor = P[0], P[1], P[2], P[3], P[4], P[5]
    cd_lower, cd_upper, eta_s, cm_ac = P[6], P[7], P[8], P[9]
    s_min, s_max, d_min, d_max, prf, blend = P[10], P[11], P[12], P[13], P[14], P[15]
    for i in range(n):
        c = S[0, i]
        Vx = V_x[i]
        vn = v_n_le[i]
        td = theta_dot[i]
        tdd = theta_ddot[i]
        ctd = c * td
        alpha_tot = (vn + 0.75 * ctd) * inv_U + S[2, i]
        lag_y = math.nan
        if lag_mode == 3:
            alpha_eff = ind[0, i]
            Vx_c = Vx + ind[2, i]
            w_n = U * (alpha_eff + ind[1, i]) - 0.5 * ctd
        else:
            tb = S[1, i]
            if lag_mode == 0:
                alpha_dot = (v_n_le_dot[i] + 0.75 * c * tdd) * inv_U
                lag_tot = S[3, i] * (alpha_tot - tb) + S[4, i] * alpha_dot + tb
            else:
                if lag_mode == 1:
                    y = lag_a[i]
                elif lag_mode == 4:                # steady start (mst-spec 5)
                    y = alpha_tot
                elif dt == 0.0:
                    y = lag_a[i] + 0.0 * alpha_tot
                else:
                    x = S[5, i] * dt
                    one_minus_e = -math.expm1(-x)
                    e = 1.0 - one_minus_e
                    y = alpha_tot + (lag_a[i] - lag_b[i]) * e - (alpha_tot - lag_b[i]) * (one_minus_e / x)
                lag_y = y
                lag_tot = (1.0 - c1) * alpha_tot + c1 * y
            alpha_eff = factor * (lag_tot + a0) - a0
            Vx_c = Vx
            w_n = U * alpha_eff - 0.5 * ctd
        V = math.sqrt(Vx_c * Vx_c + w_n * w_n)
        cdy = S[6, i]
        q_c = (0.5 * rho * U) * V * cdy
        cn_circ = TWO_PI * (alpha_eff + a0)
        suction_angle = alpha_eff - 0.25 * ctd * inv_U
        n_a = S[7, i] * (v_n_le_dot[i] + 0.5 * c * tdd)
        m_a = S[8, i] * (S[9, i] * td + S[10, i] * tdd)
        d_f = S[11, i] * Vx * abs(Vx) * cdy
        if w0_mode and lag_mode == 3:
            num = vn + U * (ind[3, i] + ind[1, i]) + 0.25 * ctd
            hyp = math.sqrt(Vx_c * Vx_c + num * num)
        elif w0_mode:
            num = vn - S[14, i] + 0.25 * ctd
            hyp = math.sqrt(Vx * Vx + num * num)
        else:
            num = w_n
            hyp = V
        gamma = math.atan2(num, Vx_c)
        # Eq. 7-8: cross-flow drag of the surface the flow strikes
        V_n = vn + 0.5 * ctd
        V_hat = math.sqrt(Vx * Vx + V_n * V_n)
        hit_lower = V_n > 0.0
        if swapped:
            hit_lower = not hit_lower
        cd_c = cd_lower if hit_lower else cd_upper
        qc4, qc2 = S[12, i], S[13, i]
        sep_N = cd_c * (0.5 * rho) * V_hat * V_n * cdy + 0.5 * n_a
        sep_M = m_a - qc2 * sep_N
        # Eq. 14-16, then the attached loads (Eq. 1-5)
        safe = max(hyp, 1e-300)
        cos_g = Vx_c / safe
        n_c = cn_circ * cos_g * q_c
        t_s = (eta_s * TWO_PI) * suction_angle * (num / safe) * q_c
        d_cam = (-TWO_PI * a0) * alpha_eff * cos_g * q_c
        att_N = n_c + n_a
        att_F = t_s - d_cam - d_f
        att_M = cm_ac * q_c * c + m_a - qc4 * n_c - qc2 * n_a
        # Eq. 17-18: the regimes (from the held angles when held)
        x_dyn_own = gamma - prf * ctd * inv_U
        sx = hold_x[i] if has_hold else gamma
        xd = hold_dyn[i] if has_hold else x_dyn_own
        att = sx >= s_min and sx <= s_max
        in_band = xd >= d_min and xd <= d_max
        regime[i] = 0 if att else (1 if in_band else 2)
        ts_n = math.copysign(abs(t_s), gamma)
        dyn_N = att_N + ts_n
        dyn_F = -d_cam - d_f
        dyn_M = att_M - qc4 * ts_n
        if blend > 0.0:
            w_att = _window(sx, s_min, s_max, blend)
            w_band = _window(xd, d_min, d_max, blend)
            w_not = 1.0 - w_att
            w_dyn = w_not * w_band
            w_sep = w_not - w_dyn
            normal = w_att * att_N + w_dyn * dyn_N + w_sep * sep_N
            chordwise = w_att * att_F + w_dyn * dyn_F
            moment = w_att * att_M + w_dyn * dyn_M + w_sep * sep_M
        elif att:
            normal, chordwise, moment = att_N, att_F, att_M
        elif in_band:
            normal, chordwise, moment = dyn_N, dyn_F, dyn_M
        else:
            normal, chordwise, moment = sep_N, 0.0, sep_M
        out[0, i] = normal
        out[1, i] = chordwise
        out[2, i] = moment
        out[3, i] = alpha_tot
        out[4, i] = alpha_eff
        out[5, i] = gamma
        out[6, i] = gamma
        out[7, i] = x_dyn_own
        out[8, i] = lag_y


def pack(K, chord, theta_bar, finite, params, options):
    """(S, P, w0_mode, swapped) of a strip set: its run constants ``K`` (attached.constants),
    chords, theta_bar, uniform finite-wing terms, parameters and options, in the kernel's layout."""
    n = chord.shape[0]
    rows = {"c": chord, "tb": theta_bar, "lin": K["lin"], "Fp": K.get("Fp", 0.0), "gk_c": K.get("gk_c", 0.0),
            "filter_rate": K.get("filter_rate", 0.0), "w0": 0.0 if finite.w0 is None else finite.w0}
    S = np.empty((len(ROWS), n))
    for r, name in enumerate(ROWS):
        S[r] = np.broadcast_to(np.asarray(rows[name] if name in rows else K[name], dtype=float), (n,))
    scalars = {"U": K["U"], "rho": K["rho"], "inv_U": K["inv_U"], "c1": K["c1"], "alpha0": params.alpha0,
               "factor": float(finite.factor), "cd_lower": params.cd_cross_lower, "cd_upper": params.cd_cross_upper,
               "eta_s": params.eta_s, "cm_ac": params.cm_ac, "stall_min": params.alpha_stall_min,
               "stall_max": params.alpha_stall_max, "dyn_min": params.alpha_dynamic_min,
               "dyn_max": params.alpha_dynamic_max, "pitch_rate_factor": options.pitch_rate_factor,
               "blend": options.blend_rad}
    P = np.array([float(scalars[name]) for name in SCALARS])
    return S, P, options.downwash == "w0", options.cross_flow == "swapped"
