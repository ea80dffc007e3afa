"""Compiled twins of the ffrf wing's residual-path arithmetic (``aero.kernel = "compiled"``):
the strip rows from the frame and modal state (:meth:`.ffrf.FFRFWing.strip_rows`) and the strip
loads as the frame's force and torque and the modal forces (:meth:`.ffrf.FFRFWing.apply_strip_loads`).

The same equations as the numpy path, as loops (numba, module level so that numba's on-disk cache
keeps them). Imported by the ffrf wing only after ``exuflap.aero.induced_compiled.kernels()``
has loaded numba; importing this module imports numba.
"""
from __future__ import annotations

import numba
import numpy as np

njit = numba.njit(cache=True, nogil=True, error_model="numpy")


@njit
def strip_rows(p0, v0, a0, R, om_l, al_g, Q, Psi_s, x_s, w_sum, out, B):
    """Fill out (3n, 9) with the strip rows [P, V, A] and B (9, 9) with the row map of
    ffrf.strip_rows: local x = x_s + Psi_s q, u_t = Psi_s q_t, u_tt = Psi_s q_tt (Q = [q, q_t,
    q_tt] as columns), om / al frame-local (al_g global, turned by R^T), S(w) v = w x v:
    P = p0 + R x, V = v0 + R (S(om) x + u_t), A = a0 + R ((S(al) + S(om)^2) x + 2 S(om) u_t + u_tt);
    p0, v0, a0 weighted by w_sum (1 for point rows, 0 for tangent rows)."""
    nm = Q.shape[0]
    nr = x_s.shape[0]
    al = R.T @ al_g
    Sw = np.zeros((3, 3))
    Sa = np.zeros((3, 3))
    Sw[0, 1], Sw[0, 2], Sw[1, 0], Sw[1, 2], Sw[2, 0], Sw[2, 1] = -om_l[2], om_l[1], om_l[2], -om_l[0], -om_l[1], om_l[0]
    Sa[0, 1], Sa[0, 2], Sa[1, 0], Sa[1, 2], Sa[2, 0], Sa[2, 1] = -al[2], al[1], al[2], -al[0], -al[1], al[0]
    RSw = R @ Sw
    RA = R @ (Sa + Sw @ Sw)
    B[:, :] = 0.0
    for i in range(3):
        for k in range(3):
            B[k, i] = B[3 + k, 3 + i] = B[6 + k, 6 + i] = R[i, k]
            B[k, 3 + i] = RSw[i, k]
            B[k, 6 + i] = RA[i, k]
            B[3 + k, 6 + i] = 2.0 * RSw[i, k]
    X = np.empty(9)
    for r in range(nr):
        for c in range(3):
            row = 3 * r + c
            s0 = s1 = s2 = 0.0
            for m in range(nm):
                p = Psi_s[row, m]
                s0 += p * Q[m, 0]
                s1 += p * Q[m, 1]
                s2 += p * Q[m, 2]
            X[c] = s0 + x_s[r, c]
            X[3 + c] = s1
            X[6 + c] = s2
        w = w_sum[r, 0]
        for j in range(9):
            acc = 0.0
            for k in range(9):
                acc += X[k] * B[k, j]
            out[r, j] = acc
        for c in range(3):
            out[r, c] += w * p0[c]
            out[r, 3 + c] += w * v0[c]
            out[r, 6 + c] += w * a0[c]


@njit
def strip_loads(f_le, f_te, R, q, x_pts, Psi_pts, nf, force, torque, Qg):
    """The strip point forces f_le, f_te (n, 3, global) at the strip points x_i = x_pts,i +
    Psi_pts,i q of the frame: their resultant (force), its moment about the frame's origin,
    global (torque = R sum x_i x R^T f_i), and Qg[nf:] = sum Psi_pts,i^T R^T f_i (modal forces;
    Qg[:nf] = 0)."""
    n = f_le.shape[0]
    nm = q.shape[0]
    for k in range(Qg.shape[0]):
        Qg[k] = 0.0
    force[:] = 0.0
    ml = np.zeros(3)
    fl = np.empty(3)
    x = np.empty(3)
    for i in range(2 * n):
        f = f_le[i] if i < n else f_te[i - n]
        for c in range(3):
            force[c] += f[c]
            fl[c] = R[0, c] * f[0] + R[1, c] * f[1] + R[2, c] * f[2]
        for c in range(3):
            row = 3 * i + c
            s = x_pts[i, c]
            for m in range(nm):
                s += Psi_pts[row, m] * q[m]
            x[c] = s
            for m in range(nm):
                Qg[nf + m] += Psi_pts[row, m] * fl[c]
        ml[0] += x[1] * fl[2] - x[2] * fl[1]
        ml[1] += x[2] * fl[0] - x[0] * fl[2]
        ml[2] += x[0] * fl[1] - x[1] * fl[0]
    for c in range(3):
        torque[c] = R[c, 0] * ml[0] + R[c, 1] * ml[1] + R[c, 2] * ml[2]
