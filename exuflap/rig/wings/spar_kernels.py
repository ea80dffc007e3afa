"""Compiled twins of the spar wing's residual-path arithmetic (``aero.kernel = "compiled"``):
node states to strip section states (:func:`.spar_kinematics.rotation_matrices` and
:func:`.spar_kinematics.sections` over all wings' nodes) and strip loads to node forces
(:meth:`.spar.SparWing._generalized_forces`).

The same equations as the numpy path, as loops (numba, module level so that numba's on-disk cache
keeps them). Imported by the spar wing only after ``exuflap.aero.induced_compiled.kernels()`` has
loaded numba; importing this module imports numba.
"""
from __future__ import annotations

import math

import numba
import numpy as np

njit = numba.njit(cache=True, nogil=True, error_model="numpy")


@njit
def sections(q, qt, qtt, idx, ref, W, side, chord, vec, rate, R, frame):
    """Section states of the strips from the system's coordinate vectors (RotVecLG nodes: ODE2
    coordinates at idx (N, 6) = displacement and rotation vector, added to ref (N, 6); velocity
    coordinates = body-fixed angular velocity). W (n, N) interpolates the nodes' position,
    velocity, acceleration, global angular velocity and acceleration, and rotation columns 1, 2;
    then e_c = unit(-side R_1), e_n = R_2 made normal to e_c, TE = LE + c e_c, rates about
    e_p = e_n x e_c (spar_kinematics.sections). Fills vec (8, n, 3) = p_le, v_le, a_le, e_c, e_n,
    p_te, v_te, a_te; rate (2, n) = theta_dot, theta_ddot; R (N, 3, 3) the node rotations
    (Rodrigues, as spar_kinematics.rotation_matrices); frame (4, n, 3) = e_c, e_n, e_p, omega."""
    N = idx.shape[0]
    n = W.shape[0]
    Y = np.empty((N, 21))
    for k in range(N):
        r0 = ref[k, 3] + q[idx[k, 3]]
        r1 = ref[k, 4] + q[idx[k, 4]]
        r2 = ref[k, 5] + q[idx[k, 5]]
        th2 = r0 * r0 + r1 * r1 + r2 * r2
        if th2 < 1e-12:
            a = 1.0 - th2 / 6.0
            b = 0.5 - th2 / 24.0
        else:
            th = math.sqrt(th2)
            a = math.sin(th) / th
            b = (1.0 - math.cos(th)) / (th * th)
        rv = (r0, r1, r2)
        d = 1.0 - b * th2
        for i in range(3):
            bi = b * rv[i]
            for j in range(3):
                R[k, i, j] = bi * rv[j]
            R[k, i, i] += d
        R[k, 0, 1] -= a * r2
        R[k, 0, 2] += a * r1
        R[k, 1, 0] += a * r2
        R[k, 1, 2] -= a * r0
        R[k, 2, 0] -= a * r1
        R[k, 2, 1] += a * r0
        for c in range(3):
            Y[k, c] = ref[k, c] + q[idx[k, c]]
            Y[k, 3 + c] = qt[idx[k, c]]
            Y[k, 6 + c] = qtt[idx[k, c]]
            Y[k, 9 + c] = (R[k, c, 0] * qt[idx[k, 3]] + R[k, c, 1] * qt[idx[k, 4]] + R[k, c, 2] * qt[idx[k, 5]])
            Y[k, 12 + c] = (R[k, c, 0] * qtt[idx[k, 3]] + R[k, c, 1] * qtt[idx[k, 4]]
                            + R[k, c, 2] * qtt[idx[k, 5]])
            Y[k, 15 + c] = R[k, c, 1]
            Y[k, 18 + c] = R[k, c, 2]
    X = np.zeros(21)
    for s in range(n):
        X[:] = 0.0
        for k in range(N):
            w = W[s, k]
            if w != 0.0:
                for j in range(21):
                    X[j] += w * Y[k, j]
        sd, c = side[s], chord[s]
        e0, e1, e2 = -sd * X[15], -sd * X[16], -sd * X[17]
        inv = 1.0 / math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
        e0, e1, e2 = e0 * inv, e1 * inv, e2 * inv
        m0, m1, m2 = X[18], X[19], X[20]
        dn = m0 * e0 + m1 * e1 + m2 * e2
        m0, m1, m2 = m0 - dn * e0, m1 - dn * e1, m2 - dn * e2
        inv = 1.0 / math.sqrt(m0 * m0 + m1 * m1 + m2 * m2)
        m0, m1, m2 = m0 * inv, m1 * inv, m2 * inv
        o0, o1, o2 = X[9], X[10], X[11]
        l0, l1, l2 = X[12], X[13], X[14]
        # omega x e_c, alpha x e_c, e_n x e_c
        w0, w1, w2 = o1 * e2 - o2 * e1, o2 * e0 - o0 * e2, o0 * e1 - o1 * e0
        a0, a1, a2 = l1 * e2 - l2 * e1, l2 * e0 - l0 * e2, l0 * e1 - l1 * e0
        p0, p1, p2 = m1 * e2 - m2 * e1, m2 * e0 - m0 * e2, m0 * e1 - m1 * e0
        wr0, wr1, wr2 = c * w0, c * w1, c * w2
        ar0 = c * a0 + (o1 * wr2 - o2 * wr1)
        ar1 = c * a1 + (o2 * wr0 - o0 * wr2)
        ar2 = c * a2 + (o0 * wr1 - o1 * wr0)
        for j in range(3):
            vec[0, s, j] = X[j]
            vec[1, s, j] = X[3 + j]
            vec[2, s, j] = X[6 + j]
        vec[3, s, 0], vec[3, s, 1], vec[3, s, 2] = e0, e1, e2
        vec[4, s, 0], vec[4, s, 1], vec[4, s, 2] = m0, m1, m2
        vec[5, s, 0], vec[5, s, 1], vec[5, s, 2] = X[0] + c * e0, X[1] + c * e1, X[2] + c * e2
        vec[6, s, 0], vec[6, s, 1], vec[6, s, 2] = X[3] + wr0, X[4] + wr1, X[5] + wr2
        vec[7, s, 0], vec[7, s, 1], vec[7, s, 2] = X[6] + ar0, X[7] + ar1, X[8] + ar2
        rate[0, s] = o0 * p0 + o1 * p1 + o2 * p2
        rate[1, s] = l0 * p0 + l1 * p1 + l2 * p2
        frame[0, s, 0], frame[0, s, 1], frame[0, s, 2] = e0, e1, e2
        frame[1, s, 0], frame[1, s, 1], frame[1, s, 2] = m0, m1, m2
        frame[2, s, 0], frame[2, s, 1], frame[2, s, 2] = p0, p1, p2
        frame[3, s, 0], frame[3, s, 1], frame[3, s, 2] = o0, o1, o2


@njit
def generalized_forces(f_le, f_te, R, e_c, chord, Wb_T, Q):
    """Q (6 (ne+1),) = per node the force sum_i w_ki (f_le,i + f_te,i) (global) and the moment
    sum_i w_ki (c_i e_c,i x f_te,i) in node axes (R_k^T m_k), Wb_T = the hat weights (node, strip)
    (spar.SparWing._generalized_forces)."""
    N, n = Wb_T.shape
    for k in range(N):
        F0 = F1 = F2 = M0 = M1 = M2 = 0.0
        for i in range(n):
            w = Wb_T[k, i]
            if w != 0.0:
                F0 += w * (f_le[i, 0] + f_te[i, 0])
                F1 += w * (f_le[i, 1] + f_te[i, 1])
                F2 += w * (f_le[i, 2] + f_te[i, 2])
                c = chord[i]
                r0, r1, r2 = c * e_c[i, 0], c * e_c[i, 1], c * e_c[i, 2]
                M0 += w * (r1 * f_te[i, 2] - r2 * f_te[i, 1])
                M1 += w * (r2 * f_te[i, 0] - r0 * f_te[i, 2])
                M2 += w * (r0 * f_te[i, 1] - r1 * f_te[i, 0])
        Q[6 * k], Q[6 * k + 1], Q[6 * k + 2] = F0, F1, F2
        for j in range(3):
            Q[6 * k + 3 + j] = R[k, 0, j] * M0 + R[k, 1, j] * M1 + R[k, 2, j] * M2
