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
def strip_loads(f_le, f_te, R, Qr, x_pts, Psi_pts, nf, M, D, qt_f, qtt_f, force, torque, Qg):
    """The strip point forces f_le, f_te (n, 3, global) at the strip points x_i = x_pts,i +
    Psi_pts,i q of the frame (q = Qr[:, 0]): their resultant (force), its moment about the
    frame's origin, global (torque = R sum x_i x R^T f_i), and the object's force vector Qg
    (nf frame coordinates, then the modal forces sum Psi_pts,i^T R^T f_i); with the aero
    matrices M, D (or None) Qg gains M [qtt_f, q_tt] + D [qt_f, q_t] (ffrf.apply_strip_loads)."""
    n = f_le.shape[0]
    nm = Qr.shape[0]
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
                s += Psi_pts[row, m] * Qr[m, 0]
            x[c] = s
            for m in range(nm):
                Qg[nf + m] += Psi_pts[row, m] * fl[c]
        ml[0] += x[1] * fl[2] - x[2] * fl[1]
        ml[1] += x[2] * fl[0] - x[0] * fl[2]
        ml[2] += x[0] * fl[1] - x[1] * fl[0]
    for c in range(3):
        torque[c] = R[c, 0] * ml[0] + R[c, 1] * ml[1] + R[c, 2] * ml[2]
    if M is not None:
        for k in range(nf + nm):
            s = 0.0
            for j in range(nf):
                s += M[k, j] * qtt_f[j] + D[k, j] * qt_f[j]
            for m in range(nm):
                s += M[k, nf + m] * Qr[m, 2] + D[k, nf + m] * Qr[m, 1]
            Qg[k] += s


@njit
def frame_state(q, qt, qtt, i_frame, i_modal, ref, frame, R, Q):
    """The floating frame's state from the system's coordinate vectors q, qt, qtt (ODE2, current
    iterate): frame node with Euler parameters (its coordinates from i_frame: displacement 3,
    parameters 4; reference ``ref`` (7,) added), modal coordinates from i_modal (Q.shape[0]).
    Fills frame (5, 3) = origin p0, velocity v0, acceleration a0, frame-local angular velocity,
    global angular acceleration; R (3, 3); Q (nm, 3) = [q, q_t, q_tt].

    What Exudyn's node outputs give (GetNodeOutput), in its arithmetic (CNodeRigidBodyEP,
    RigidBodyMath: EP2RotationMatrix, EP2Glocal, EP2G; alpha = G ep_tt, as G_t ep_t = 0 for
    Euler parameters): one read of the system's coordinates instead of eleven node outputs."""
    for c in range(3):
        frame[0, c] = ref[c] + q[i_frame + c]
        frame[1, c] = qt[i_frame + c]
        frame[2, c] = qtt[i_frame + c]
    e0 = ref[3] + q[i_frame + 3]
    e1 = ref[4] + q[i_frame + 4]
    e2 = ref[5] + q[i_frame + 5]
    e3 = ref[6] + q[i_frame + 6]
    R[0, 0] = -2.0 * e3 * e3 - 2.0 * e2 * e2 + 1.0
    R[0, 1] = -2.0 * e3 * e0 + 2.0 * e2 * e1
    R[0, 2] = 2.0 * e3 * e1 + 2.0 * e2 * e0
    R[1, 0] = 2.0 * e3 * e0 + 2.0 * e2 * e1
    R[1, 1] = -2.0 * e3 * e3 - 2.0 * e1 * e1 + 1.0
    R[1, 2] = 2.0 * e3 * e2 - 2.0 * e1 * e0
    R[2, 0] = -2.0 * e2 * e0 + 2.0 * e3 * e1
    R[2, 1] = 2.0 * e3 * e2 + 2.0 * e1 * e0
    R[2, 2] = -2.0 * e2 * e2 - 2.0 * e1 * e1 + 1.0
    d0, d1, d2, d3 = qt[i_frame + 3], qt[i_frame + 4], qt[i_frame + 5], qt[i_frame + 6]
    frame[3, 0] = -2.0 * e1 * d0 + 2.0 * e0 * d1 + 2.0 * e3 * d2 - 2.0 * e2 * d3
    frame[3, 1] = -2.0 * e2 * d0 - 2.0 * e3 * d1 + 2.0 * e0 * d2 + 2.0 * e1 * d3
    frame[3, 2] = -2.0 * e3 * d0 + 2.0 * e2 * d1 - 2.0 * e1 * d2 + 2.0 * e0 * d3
    a0, a1, a2, a3 = qtt[i_frame + 3], qtt[i_frame + 4], qtt[i_frame + 5], qtt[i_frame + 6]
    frame[4, 0] = -2.0 * e1 * a0 + 2.0 * e0 * a1 - 2.0 * e3 * a2 + 2.0 * e2 * a3
    frame[4, 1] = -2.0 * e2 * a0 + 2.0 * e3 * a1 + 2.0 * e0 * a2 - 2.0 * e1 * a3
    frame[4, 2] = -2.0 * e3 * a0 - 2.0 * e2 * a1 + 2.0 * e1 * a2 + 2.0 * e0 * a3
    for m in range(Q.shape[0]):
        Q[m, 0] = q[i_modal + m]
        Q[m, 1] = qt[i_modal + m]
        Q[m, 2] = qtt[i_modal + m]


@njit
def rows_from_coordinates(q, qt, qtt, i_frame, i_modal, ref, Psi_s, x_s, w_sum, frame, R, Q, out, B):
    """frame_state, then strip_rows of that state: the ffrf wing's strip rows from the system's
    coordinate vectors in one call."""
    frame_state(q, qt, qtt, i_frame, i_modal, ref, frame, R, Q)
    strip_rows(frame[0], frame[1], frame[2], R, frame[3], frame[4], Q, Psi_s, x_s, w_sum, out, B)
