"""The rig <-> aero contract: the kinematic state of every strip section (pure numpy).

Both sides use it: the wing models (:mod:`exuflap.rig.wings`) return a :class:`SectionState`
from their Exudyn state, the coupling adapter turns it into strip kinematics (mst-spec 2.1).
Frames and signs: docs/DESIGN.md "Frames and signs" (global wind-tunnel axes).
"""
from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np


def row_cross(a, b):
    """Row-wise cross product (broadcasting); 2-3x faster than np.cross on small arrays, which
    matters in the user-function hot path (written into one output array: np.stack of the three
    components cost about a third of the call)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape), dtype=np.result_type(a, b))
    np.subtract(a1 * b2, a2 * b1, out=out[..., 0])
    np.subtract(a2 * b0, a0 * b2, out=out[..., 1])
    np.subtract(a0 * b1, a1 * b0, out=out[..., 2])
    return out


def row_dot(a, b):
    """Row-wise dot product of two (n, 3) arrays."""
    return np.einsum("ij,ij->i", a, b)


@dataclass(frozen=True)
class SectionState:
    """Kinematic state of every strip section, global wind-tunnel frame (DESIGN.md, mst-spec 2.1).

    Arrays are (n, 3) or (n,): ``p_le, v_le, a_le`` leading-edge point, ``p_te, v_te, a_te``
    trailing-edge point, ``e_c`` chord unit vector LE -> TE, ``e_n`` section normal (up when flat),
    ``theta_dot, theta_ddot`` pitch rate / acceleration about ``e_p = e_n x e_c`` (nose-up positive).
    """

    p_le: np.ndarray
    v_le: np.ndarray
    a_le: np.ndarray
    e_c: np.ndarray
    e_n: np.ndarray
    theta_dot: np.ndarray
    theta_ddot: np.ndarray
    p_te: np.ndarray
    v_te: np.ndarray
    a_te: np.ndarray

    @property
    def e_p(self) -> np.ndarray:
        """Pitch axis e_n x e_c (= +y for a flat, unpitched wing, both wings)."""
        return row_cross(self.e_n, self.e_c)

    @property
    def n(self) -> int:
        return int(np.shape(self.theta_dot)[0])


FIELDS = tuple(f.name for f in fields(SectionState))


def concatenate(states) -> SectionState:
    """One SectionState of the strips of ``states`` (in order)."""
    states = list(states)
    if len(states) == 1:
        return states[0]
    return SectionState(**{k: np.concatenate([getattr(s, k) for s in states]) for k in FIELDS})


def sections_from_rows(rows, sides, *, compiled=None) -> SectionState:
    """Section states of one or more wings from their strip rows.

    ``rows``: list of (3n_i, 9) arrays [P, V, A] (position, velocity, acceleration, global) of
    wing i's strip LE points (rows 0..n-1), TE points (n..2n-1) and span tangents (2n..3n-1:
    any vector along the span in the section's deformed surface, with its rate); ``sides``: the
    wings' sides (+1 right, -1 left). Strips come out in wing order. Section frame (DESIGN.md):
    e_c along TE - LE; e_n = side * (e_c x tangent), normalised (up for both wings); pitch rate
    theta_dot = -(v_TE - v_LE) . e_n / c and its rate with the chord-length rate neglected (the
    chord is nearly inextensible). Several wings in one call: the same vectorized work for all
    strips at once.

    ``compiled``: the kernels of :func:`exuflap.aero.induced_compiled.kernels` (``aero.kernel =
    "compiled"``): the same arithmetic strip by strip in one compiled loop (about a tenth of this
    numpy path's time at 40 strips; the same state to round-off); wings of equal strip counts.
    """
    if compiled is not None:
        return _sections_compiled(compiled, rows, sides)
    ns = [len(X) // 3 for X in rows]
    if len(rows) == 1:
        X, n = rows[0], ns[0]
        le, te, tn = X[:n], X[n:2 * n], X[2 * n:]
        side = float(sides[0])
    else:
        le = np.concatenate([X[:n] for X, n in zip(rows, ns)])
        te = np.concatenate([X[n:2 * n] for X, n in zip(rows, ns)])
        tn = np.concatenate([X[2 * n:] for X, n in zip(rows, ns)])
        side = np.repeat(np.asarray(sides, float), ns)[:, None]
    p_le, v_le, a_le = le[:, 0:3], le[:, 3:6], le[:, 6:9]
    p_te, v_te, a_te = te[:, 0:3], te[:, 3:6], te[:, 6:9]
    tan, tan_t = tn[:, 0:3], tn[:, 3:6]
    d = p_te - p_le
    inv_c = 1.0 / np.sqrt(row_dot(d, d))
    e_c = d * inv_c[:, None]
    dv = v_te - v_le
    ec_t = (dv - e_c * row_dot(e_c, dv)[:, None]) * inv_c[:, None]
    m = len(d)
    # e_c x tan, ec_t x tan and e_c x tan_t in one row-wise cross product
    cr = row_cross(np.concatenate([e_c, ec_t, e_c]), np.concatenate([tan, tan, tan_t]))
    nr = side * cr[:m]
    nr_t = side * (cr[m:2 * m] + cr[2 * m:])
    inv_n = 1.0 / np.sqrt(row_dot(nr, nr))
    e_n = nr * inv_n[:, None]
    en_t = (nr_t - e_n * row_dot(e_n, nr_t)[:, None]) * inv_n[:, None]
    theta_dot = -row_dot(dv, e_n) * inv_c
    theta_ddot = -(row_dot(a_te - a_le, e_n) + row_dot(dv, en_t)) * inv_c
    return SectionState(p_le=p_le, v_le=v_le, a_le=a_le, e_c=e_c, e_n=e_n, theta_dot=theta_dot,
                        theta_ddot=theta_ddot, p_te=p_te, v_te=v_te, a_te=a_te)


def _sections_compiled(kernels, rows, sides) -> SectionState:
    R = rows[0][None] if len(rows) == 1 else np.stack(rows)
    m = R.shape[0] * (R.shape[1] // 3)
    vec, rate = np.empty((8, m, 3)), np.empty((2, m))
    kernels.sections(R, np.asarray(sides, float), vec, rate)
    return from_kernel_arrays(vec, rate)


def from_kernel_arrays(vec, rate) -> SectionState:
    """The SectionState of the compiled kernels' layout (section_kernels.sections, the spar
    wing's spar_kernels.sections): vec (8, n, 3) = p_le, v_le, a_le, e_c, e_n, p_te, v_te, a_te;
    rate (2, n) = theta_dot, theta_ddot."""
    return SectionState(p_le=vec[0], v_le=vec[1], a_le=vec[2], e_c=vec[3], e_n=vec[4], theta_dot=rate[0],
                        theta_ddot=rate[1], p_te=vec[5], v_te=vec[6], a_te=vec[7])
