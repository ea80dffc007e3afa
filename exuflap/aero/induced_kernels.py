"""The compiled kernels of :mod:`exuflap.aero.induced_compiled` (numba, module level so that
numba's on-disk cache holds them and their calls to each other). Imported only through
``induced_compiled.kernels()``: importing this module imports numba.
"""
from __future__ import annotations

import math

import numba
import numpy as np

# error_model "numpy": a division by zero gives inf instead of raising, so the loops carry
# no per-division test and vectorize (the singular LU is caught explicitly)
njit = numba.njit(cache=True, nogil=True, error_model="numpy")
fast = numba.njit(cache=True, nogil=True, error_model="numpy", fastmath=True)


@fast
def influence(q, e_c, e_n, vel, has_vel, air, weights, single_node, single_strip, single_sign,
              width, mirror, core2, inv_xp2, own, node_strip, node_sign, out):
    """Fill out (3n, n) with [A^3/4 - own, A^n, A^c] (Eq. 10.3-10.5; induced.Horseshoes.
    influence). Node k sheds node_sign[e, k] Gamma_j / (4 pi) of the strips j = node_strip[e, k],
    e = 0, 1 (-1: none); weights (M, n) place the nodes (Eq. 10.2); images follow the M nodes;
    inv_xp2 = 1 / x_p^2 per strip, x_p = c/2 (Eq. 10.4)."""
    n = q.shape[0]
    m = weights.shape[0]
    mt = 2 * m if mirror else m
    nodes = np.empty((3, mt))            # structure of arrays: the node loop vectorizes
    u = np.empty((3, mt))
    e_p = np.empty((n, 3))
    for i in range(n):
        e_p[i, 0] = e_n[i, 1] * e_c[i, 2] - e_n[i, 2] * e_c[i, 1]
        e_p[i, 1] = e_n[i, 2] * e_c[i, 0] - e_n[i, 0] * e_c[i, 2]
        e_p[i, 2] = e_n[i, 0] * e_c[i, 1] - e_n[i, 1] * e_c[i, 0]
    for k in range(m):
        x0 = x1 = x2 = 0.0
        v0 = v1 = v2 = 0.0
        for j in range(n):
            w = weights[k, j]
            if w != 0.0:
                x0 += w * q[j, 0]
                x1 += w * q[j, 1]
                x2 += w * q[j, 2]
                if has_vel:
                    v0 += w * vel[j, 0]
                    v1 += w * vel[j, 1]
                    v2 += w * vel[j, 2]
        nodes[0, k], nodes[1, k], nodes[2, k] = x0, x1, x2
        r0, r1, r2 = air[0] - v0, air[1] - v1, air[2] - v2
        inv = 1.0 / math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
        u[0, k], u[1, k], u[2, k] = r0 * inv, r1 * inv, r2 * inv
    for s in range(single_node.shape[0]):
        k, j = single_node[s], single_strip[s]
        f = 0.5 * single_sign[s] * width[j]
        for d in range(3):
            nodes[d, k] += f * e_p[j, d]
    if mirror:
        for k in range(m):
            nodes[0, m + k], nodes[1, m + k], nodes[2, m + k] = nodes[0, k], -nodes[1, k], nodes[2, k]
            u[0, m + k], u[1, m + k], u[2, m + k] = u[0, k], -u[1, k], u[2, k]
    nx, ny, nz = nodes[0], nodes[1], nodes[2]
    ux_, uy_, uz_ = u[0], u[1], u[2]
    out[:, :] = 0.0
    col = np.empty(mt)
    nrm = np.empty(mt)
    chd = np.empty(mt)
    for i in range(n):
        qx, qy, qz = q[i, 0], q[i, 1], q[i, 2]
        enx, eny, enz = e_n[i, 0], e_n[i, 1], e_n[i, 2]
        ecx, ecy, ecz = e_c[i, 0], e_c[i, 1], e_c[i, 2]
        epx, epy, epz = e_p[i, 0], e_p[i, 1], e_p[i, 2]
        # branch-free over the nodes (the loop vectorizes), then scattered to the strips
        for k in range(mt):
            rx, ry, rz = qx - nx[k], qy - ny[k], qz - nz[k]
            ux, uy, uz = ux_[k], uy_[k], uz_[k]
            ur = ux * rx + uy * ry + uz * rz
            rr = rx * rx + ry * ry + rz * rz
            c2 = core2[k]
            d2 = max(rr - ur * ur, c2)
            f = (1.0 + ur / math.sqrt(rr)) / d2
            cx, cy, cz = uy * rz - uz * ry, uz * rx - ux * rz, ux * ry - uy * rx
            a_n = (cx * enx + cy * eny + cz * enz) * f
            nrm[k] = a_n
            chd[k] = (cx * ecx + cy * ecy + cz * ecz) * f
            # the lifting-surface legs of the 3/4-chord point (Eq. 10.4), |s| held above the core
            s = rx * epx + ry * epy + rz * epz
            col[k] = math.copysign(math.sqrt(1.0 / max(s * s, c2) + inv_xp2[i]), s) + a_n
        for k in range(mt):
            for e in range(2):
                j = node_strip[e, k]
                if j >= 0:
                    sg = node_sign[e, k]
                    out[i, j] += sg * col[k]
                    out[n + i, j] += sg * nrm[k]
                    out[2 * n + i, j] += sg * chd[k]
        out[i, i] += own[i]


@fast
def factor(a, idx, gain_re, gain_im, lr, li, piv):
    """LU with partial pivoting of (I - diag(gain) a) restricted to the rows and columns idx, in
    place in lr (m, m) / piv (LAPACK getrf's convention: row k swapped with piv[k]); False when
    singular. A complex gain (gain_im, and li for the LU's imaginary part; both None for a real
    one) is kept in split arrays: the row updates vectorize as real arithmetic. idx: all
    strips, or those that shed their own circulation (a strip that sheds a given one is a unit
    row of the full system: its circulation is known, mst-spec 10.8)."""
    n = idx.shape[0]
    for i in range(n):
        ii = idx[i]
        for j in range(n):
            aij = a[ii, idx[j]]
            lr[i, j] = -gain_re[ii] * aij
            if li is not None:
                li[i, j] = -gain_im[ii] * aij
        lr[i, i] += 1.0
    for k in range(n):
        p, big = k, _abs2(lr, li, k, k)
        for i in range(k + 1, n):
            v = _abs2(lr, li, i, k)
            if v > big:
                p, big = i, v
        if big == 0.0:
            return False
        piv[k] = p
        if p != k:
            for j in range(n):
                lr[k, j], lr[p, j] = lr[p, j], lr[k, j]
                if li is not None:
                    li[k, j], li[p, j] = li[p, j], li[k, j]
        if li is None:
            d = 1.0 / lr[k, k]
            row_k = lr[k, k + 1:]
            for i in range(k + 1, n):
                f = lr[i, k] * d
                lr[i, k] = f
                row_i = lr[i, k + 1:]
                for j in range(row_k.shape[0]):
                    row_i[j] -= f * row_k[j]
        else:
            dr, di = lr[k, k] / big, -li[k, k] / big
            kr, ki = lr[k, k + 1:], li[k, k + 1:]
            for i in range(k + 1, n):
                xr, xi = lr[i, k], li[i, k]
                fr, fi = xr * dr - xi * di, xr * di + xi * dr
                lr[i, k], li[i, k] = fr, fi
                ir, ii = lr[i, k + 1:], li[i, k + 1:]
                for j in range(kr.shape[0]):
                    br, bi = kr[j], ki[j]
                    ir[j] -= fr * br - fi * bi
                    ii[j] -= fr * bi + fi * br
    return True


@njit
def _abs2(lr, li, i, j):
    """|entry (i, j)|^2 of a real or split complex matrix."""
    if li is None:
        return lr[i, j] * lr[i, j]
    return lr[i, j] * lr[i, j] + li[i, j] * li[i, j]


@njit
def factor_real(a, idx, gain, lu, piv):
    """factor for a real gain."""
    return factor(a, idx, gain, None, lu, None, piv)


@njit
def factor_complex(a, idx, gain_re, gain_im, lr, li, piv):
    """factor for a complex gain, its LU in split parts."""
    return factor(a, idx, gain_re, gain_im, lr, li, piv)


@njit
def _entry(lu, lu_im, i, j):
    """Entry (i, j) of a factorization: real, or complex from its split parts."""
    if lu_im is None:
        return lu[i, j]
    return complex(lu[i, j], lu_im[i, j])


@njit
def substitute(lu, lu_im, piv, b):
    """x from the factorized system for b (n, k): real (lu_im None) or split complex."""
    n, cols = b.shape
    x = b.copy()
    for c in range(cols):
        for k in range(n):
            p = piv[k]
            if p != k:
                x[k, c], x[p, c] = x[p, c], x[k, c]
        for i in range(n):
            s = x[i, c]
            for j in range(i):
                s -= _entry(lu, lu_im, i, j) * x[j, c]
            x[i, c] = s
        for i in range(n - 1, -1, -1):
            s = x[i, c]
            for j in range(i + 1, n):
                s -= _entry(lu, lu_im, i, j) * x[j, c]
            x[i, c] = s / _entry(lu, lu_im, i, i)
    return x


@njit
def substitute_real(lu, piv, b):
    """x from the factorized system for b (n, k), real."""
    return substitute(lu, None, piv, b)


@njit
def substitute_complex(lr, li, piv, b):
    """x from the split complex factorization for b (n, k), complex."""
    return substitute(lr, li, piv, b)


@njit
def close(q, q_ref, e_n, e_n_ref, e_c, e_c_ref, vel, vel_ref, has_vel, tol_q, tol, tol_v,
          pair_a, pair_b, tol_rel_q, tol_rel_v):
    """The reuse test of mst-spec 10.8 (lifting_line.LiftingLineWing.influence)."""
    n = q.shape[0]
    for i in range(n):
        for d in range(3):
            if (abs(q[i, d] - q_ref[i, d]) > tol_q or abs(e_n[i, d] - e_n_ref[i, d]) > tol
                    or abs(e_c[i, d] - e_c_ref[i, d]) > tol):
                return False
            if has_vel and abs(vel[i, d] - vel_ref[i, d]) > tol_v:
                return False
    for p in range(pair_a.shape[0]):
        a, b = pair_a[p], pair_b[p]
        for d in range(3):
            if abs((q[b, d] - q[a, d]) - (q_ref[b, d] - q_ref[a, d])) > tol_rel_q:
                return False
            if has_vel and abs((vel[b, d] - vel[a, d]) - (vel_ref[b, d] - vel_ref[a, d])) > tol_rel_v:
                return False
    return True


@njit
def _known_moved(stacked, att, sep, rhs, gain):
    """The circulation (n,) with the given one of the strips sep (rhs: their unit rows), and the
    right-hand side (na, 1) of the strips att with it moved across: rhs_a + gain_a A_as Gamma_s."""
    n = rhs.shape[0]
    gamma = np.zeros(n)
    for s in sep:
        gamma[s] = rhs[s]
    b = np.empty((att.shape[0], 1))
    for k in range(att.shape[0]):
        i = att[k]
        acc = 0.0
        for s in sep:
            acc += stacked[i, s] * gamma[s]
        b[k, 0] = rhs[i] + gain[i] * acc
    return gamma, b


@njit
def harmonic(stacked, lu, piv, lr, li, piv_c, att, sep, rhs, gain, base_re, base_im, alpha_tot, alpha_dot,
             inv_omega, theta_bar, cp_re, cp_im, speed, out):
    """The fixed-k lifting line of one set of strips (Eq. 10.9; lifting_line.LiftingLineWing.
    _harmonic's arithmetic). The strips sep shed a given circulation (weight 0: rhs, Eq. 10.10)
    and no oscillation; the strips att solve (I - diag(g) A)_aa Gamma_a = rhs_a + g_a A_as Gamma_s
    for the mean from the real factorization (of the att block) and
    (I - diag(g C*) A)_aa Gamma_osc = g C* U (x - i y), x = alpha_tot - theta_bar,
    y = alpha_dot / omega, from the complex one: the full system's solution, with the known rows
    eliminated. out (6, n) rows alpha_lag, vortex_shift, dvx, alpha_ind, lag_input, circulation."""
    n = alpha_tot.shape[0]
    na = att.shape[0]
    gamma, b = _known_moved(stacked, att, sep, rhs, gain)
    ro = np.zeros(n)
    io = np.zeros(n)
    bc = np.empty((na, 1), dtype=np.complex128)
    for k in range(na):
        i = att[k]
        bc[k, 0] = complex(base_re[i], base_im[i]) * complex(alpha_tot[i] - theta_bar[i], -alpha_dot[i] * inv_omega)
    mean = substitute_real(lu, piv, b)
    osc = substitute_complex(lr, li, piv_c, bc)
    for k in range(na):
        i = att[k]
        ro[i], io[i] = osc[k, 0].real, osc[k, 0].imag
        gamma[i] = mean[k, 0] + ro[i]
    inv_u = 1.0 / speed
    for i in range(n):
        # rows of [A^3/4; A^n; A^c] times [gamma, ro, io], over U
        s0 = s1 = s2 = 0.0
        t0 = 0.0
        c0 = 0.0
        for j in range(n):
            a = stacked[i, j]
            s0 += a * gamma[j]
            s1 += a * ro[j]
            s2 += a * io[j]
            t0 += stacked[n + i, j] * gamma[j]
            c0 += stacked[2 * n + i, j] * gamma[j]
        s0 *= inv_u
        s1 *= inv_u
        s2 *= inv_u
        x = alpha_tot[i] - theta_bar[i]
        y = alpha_dot[i] * inv_omega
        # L[a] = a_mean + (A mean)/U + Re(C* (phasor + (A osc)/U)), C* = F + iG (Eq. 10.9)
        out[0, i] = theta_bar[i] + (s0 - s1) + cp_re[i] * (x + s1) - cp_im[i] * (s2 - y)
        out[1, i] = t0 * inv_u - s0
        out[2, i] = c0
        out[3, i] = s0
        out[4, i] = alpha_tot[i] + s0
        out[5, i] = gamma[i]


@njit
def linear(stacked, lu, piv, att, sep, rhs, gain, g, offset, alpha, c1, has_c1, speed, out):
    """The lifting line with a lag linear in its input, L[a] = g a + h (the filter's exact step,
    Eq. 10.7; induced.lifting_line's LinearLag branch) for one set of strips: the strips sep
    shed rhs, the strips att solve (I - diag(gain) A)_aa Gamma_a = rhs_a + gain_a A_as Gamma_s
    from the factorization of the att block. out (7, n) rows alpha_lag, vortex_shift, dvx,
    alpha_ind, lag_input, lag_y (the filter state of that input, mst-spec 5), circulation."""
    n = alpha.shape[0]
    na = att.shape[0]
    gamma, b = _known_moved(stacked, att, sep, rhs, gain)
    x = substitute_real(lu, piv, b)
    for k in range(na):
        gamma[att[k]] = x[k, 0]
    inv_u = 1.0 / speed
    for i in range(n):
        s0 = 0.0
        t0 = 0.0
        c0 = 0.0
        for j in range(n):
            s0 += stacked[i, j] * gamma[j]
            t0 += stacked[n + i, j] * gamma[j]
            c0 += stacked[2 * n + i, j] * gamma[j]
        a_ind = s0 * inv_u
        lag_input = alpha[i] + a_ind
        a_lag = g[i] * lag_input + offset[i]
        out[0, i] = a_lag
        out[1, i] = t0 * inv_u - a_ind
        out[2, i] = c0
        out[3, i] = a_ind
        out[4, i] = lag_input
        out[5, i] = (a_lag - (1.0 - c1) * lag_input) / c1 if has_c1 else lag_input
        out[6, i] = gamma[i]
