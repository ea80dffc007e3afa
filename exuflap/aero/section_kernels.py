"""The compiled twin of :func:`exuflap.aero.sections.sections_from_rows` (numba, module level so
that numba's on-disk cache keeps it). Imported only through ``induced_compiled.kernels()``:
importing this module imports numba.
"""
from __future__ import annotations

import math

import numba

njit = numba.njit(cache=True, nogil=True, error_model="numpy")


@njit
def sections(rows, sides, vec, rate):
    """Section frames of the strips of ``rows`` (nw, 3n, 9) [P, V, A] of wing w's LE points,
    TE points and span tangents (sections.sections_from_rows), sides (nw,) +-1.

    Fills vec (8, nw n, 3) = p_le, v_le, a_le, e_c, e_n, p_te, v_te, a_te and rate (2, nw n) =
    theta_dot, theta_ddot: e_c along TE - LE, e_n = side e_c x tangent normalised, their rates
    from the velocities, theta_dot = -(v_TE - v_LE) . e_n / c and theta_ddot its rate with the
    chord-length rate neglected (the numpy path's arithmetic, strip by strip)."""
    nw = rows.shape[0]
    n = rows.shape[1] // 3
    for w in range(nw):
        s = sides[w]
        for i in range(n):
            le = rows[w, i]
            te = rows[w, n + i]
            tn = rows[w, 2 * n + i]
            j = w * n + i
            d0, d1, d2 = te[0] - le[0], te[1] - le[1], te[2] - le[2]
            ic = 1.0 / math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            c0, c1, c2 = d0 * ic, d1 * ic, d2 * ic
            v0, v1, v2 = te[3] - le[3], te[4] - le[4], te[5] - le[5]
            cv = c0 * v0 + c1 * v1 + c2 * v2
            t0, t1, t2 = (v0 - c0 * cv) * ic, (v1 - c1 * cv) * ic, (v2 - c2 * cv) * ic   # de_c/dt
            a0, a1, a2 = tn[0], tn[1], tn[2]
            b0, b1, b2 = tn[3], tn[4], tn[5]
            n0 = s * (c1 * a2 - c2 * a1)
            n1 = s * (c2 * a0 - c0 * a2)
            n2 = s * (c0 * a1 - c1 * a0)
            m0 = s * ((t1 * a2 - t2 * a1) + (c1 * b2 - c2 * b1))
            m1 = s * ((t2 * a0 - t0 * a2) + (c2 * b0 - c0 * b2))
            m2 = s * ((t0 * a1 - t1 * a0) + (c0 * b1 - c1 * b0))
            inn = 1.0 / math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
            e0, e1, e2 = n0 * inn, n1 * inn, n2 * inn
            em = e0 * m0 + e1 * m1 + e2 * m2
            f0, f1, f2 = (m0 - e0 * em) * inn, (m1 - e1 * em) * inn, (m2 - e2 * em) * inn   # de_n/dt
            for k in range(3):
                vec[0, j, k] = le[k]
                vec[1, j, k] = le[3 + k]
                vec[2, j, k] = le[6 + k]
                vec[5, j, k] = te[k]
                vec[6, j, k] = te[3 + k]
                vec[7, j, k] = te[6 + k]
            vec[3, j, 0], vec[3, j, 1], vec[3, j, 2] = c0, c1, c2
            vec[4, j, 0], vec[4, j, 1], vec[4, j, 2] = e0, e1, e2
            rate[0, j] = -(v0 * e0 + v1 * e1 + v2 * e2) * ic
            rate[1, j] = -((te[6] - le[6]) * e0 + (te[7] - le[7]) * e1 + (te[8] - le[8]) * e2
                           + v0 * f0 + v1 * f1 + v2 * f2) * ic
