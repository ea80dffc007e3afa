"""Node states to strip section states, and strip loads to node forces, for the spar model.

Pure numpy over all nodes and strips at once (the spar model's residual path: every Newton
iterate reads the beam nodes, interpolates the strips' sections and spreads their loads back).
"""
from __future__ import annotations

import numpy as np

from ...aero.sections import SectionState, row_cross


def unit(v):
    # einsum, not base.unit's np.linalg.norm: ~15 % less per call on the residual path (they differ
    # in the last bit, so the spar wing keeps its own)
    return v / np.sqrt(np.einsum("...i,...i->...", v, v))[..., None]


# flat (row-major) positions of the skew-symmetric part of a 3 x 3 matrix, the rotation-vector
# component each takes and its sign: [[0, -z, y], [z, 0, -x], [-y, x, 0]]
_SKEW_AT = np.array([1, 2, 3, 5, 6, 7])
_SKEW_OF = np.array([2, 1, 2, 0, 1, 0])
_SKEW_SIGN = np.array([-1.0, 1.0, 1.0, -1.0, -1.0, 1.0])
_DIAG_AT = np.array([0, 4, 8])


def rotation_matrices(rv):
    """(n, 3) rotation vectors -> (n, 3, 3) rotation matrices (Rodrigues:
    R = cos th I + (1 - cos th) / th^2 r r^T + sin th / th [r]x)."""
    th2 = np.einsum("ij,ij->i", rv, rv)
    small = th2 < 1e-12
    th = np.sqrt(np.where(small, 1.0, th2))
    a = np.where(small, 1.0 - th2 / 6.0, np.sin(th) / th)
    b = np.where(small, 0.5 - th2 / 24.0, (1.0 - np.cos(th)) / (th * th))
    R = (b[:, None] * rv)[:, :, None] * rv[:, None, :]
    Rf = R.reshape(len(rv), 9)
    Rf[:, _DIAG_AT] += (1.0 - b * th2)[:, None]
    Rf[:, _SKEW_AT] += (a[:, None] * rv)[:, _SKEW_OF] * _SKEW_SIGN
    return R


def sections(P, V, Wg, R, A, AL, W, side, chord):
    """Section state of strips interpolated by W (rows: strips, columns: nodes) from node
    states; ``side`` and ``chord`` per strip row. Returns the state and (e_c, e_n, e_p, om)."""
    n = W.shape[0]
    X = (W @ np.hstack([P, V, A, Wg, AL, R[:, :, 1], R[:, :, 2]])).reshape(n, 7, 3)
    pm, vm, am = X[:, 0], X[:, 1], X[:, 2]
    e_c = unit(-side * X[:, 5])
    en = X[:, 6]
    e_n = unit(en - np.einsum("ij,ij->i", en, e_c)[:, None] * e_c)
    # omega x e_c, alpha x e_c, e_n x e_c in one product
    C = row_cross(np.concatenate([X[:, 3:5], e_n[:, None]], 1), e_c[:, None])
    c = chord[:, None]
    wr = c * C[:, 0]
    e_p = C[:, 2]
    om = X[:, 3]
    ar = c * C[:, 1] + row_cross(om, wr)
    rates = np.einsum("nkj,nj->kn", X[:, 3:5], e_p)
    st = SectionState(p_le=pm, v_le=vm, a_le=am, e_c=e_c, e_n=e_n, theta_dot=rates[0], theta_ddot=rates[1],
                      p_te=pm + c * e_c, v_te=vm + wr, a_te=am + ar)
    return st, (e_c, e_n, e_p, om)
