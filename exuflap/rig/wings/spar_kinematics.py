"""Node states to strip section states, and strip loads to node forces, for the spar model.

Pure numpy over all nodes and strips at once (the spar model's residual path: every Newton
iterate reads the beam nodes, interpolates the strips' sections and spreads their loads back).
"""
from __future__ import annotations

import numpy as np

from ...aero.sections import SectionState


def cross(a, b):
    """Row-wise cross product with broadcasting (a few rows: 3-5 x faster than np.cross)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a1 * b2 - a2 * b1
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


def unit(v):
    return v / np.sqrt(np.einsum("...i,...i->...", v, v))[..., None]


def rotation_matrices(rv):
    """(n, 3) rotation vectors -> (n, 3, 3) rotation matrices (Rodrigues)."""
    th2 = np.einsum("ij,ij->i", rv, rv)
    small = th2 < 1e-12
    th = np.sqrt(np.where(small, 1.0, th2))
    a = np.where(small, 1.0 - th2 / 6.0, np.sin(th) / th)
    b = np.where(small, 0.5 - th2 / 24.0, (1.0 - np.cos(th)) / (th * th))
    x, y, z = rv[:, 0], rv[:, 1], rv[:, 2]
    R = np.empty((len(rv), 3, 3))
    R[:, 0, 0] = 1.0 - b * (y * y + z * z)
    R[:, 1, 1] = 1.0 - b * (x * x + z * z)
    R[:, 2, 2] = 1.0 - b * (x * x + y * y)
    bxy, bxz, byz = b * x * y, b * x * z, b * y * z
    R[:, 0, 1], R[:, 1, 0] = bxy - a * z, bxy + a * z
    R[:, 0, 2], R[:, 2, 0] = bxz + a * y, bxz - a * y
    R[:, 1, 2], R[:, 2, 1] = byz - a * x, byz + a * x
    return R


def sections(P, V, Wg, R, A, AL, W, side, chord):
    """Section state of strips interpolated by W (rows: strips, columns: nodes) from node
    states; ``side`` and ``chord`` per strip row. Returns the state and (e_c, e_n, e_p, om)."""
    X = W @ np.hstack([P, V, A, Wg, AL, R[:, :, 1], R[:, :, 2]])
    pm, vm, am, om, al = X[:, 0:3], X[:, 3:6], X[:, 6:9], X[:, 9:12], X[:, 12:15]
    e_c = unit(-side * X[:, 15:18])
    en = X[:, 18:21]
    e_n = unit(en - np.einsum("ij,ij->i", en, e_c)[:, None] * e_c)
    rc = chord[:, None] * e_c
    wr = cross(om, rc)
    ar = cross(al, rc) + cross(om, wr)
    e_p = cross(e_n, e_c)
    st = SectionState(p_le=pm, v_le=vm, a_le=am, e_c=e_c, e_n=e_n,
                      theta_dot=np.einsum("ij,ij->i", om, e_p), theta_ddot=np.einsum("ij,ij->i", al, e_p),
                      p_te=pm + rc, v_te=vm + wr, a_te=am + ar)
    return st, (e_c, e_n, e_p, om)


def sparse_container(A):
    """Exudyn MatrixContainer holding the nonzero entries of the dense square ``A`` (sparse)."""
    import exudyn as exu

    A = np.asarray(A, float)
    r, c = np.nonzero(A)
    mc = exu.MatrixContainer()
    mc.SetWithSparseMatrix(np.column_stack([r, c, A[r, c]]) if r.size else np.zeros((0, 3)),
                           numberOfRows=A.shape[0], numberOfColumns=A.shape[1], useDenseMatrix=False)
    return mc
