"""Lifting-line induced velocity of the strips (``aero.induced = "lifting-line"``, mst-spec 10).

Pure numpy. Every strip of both wings carries a horseshoe vortex at its instantaneous position:
bound segment across the strip on the quarter-chord line, trailing legs from the strip ends
along the air's velocity relative to those ends (mst-spec 10.2). Per evaluation this module
gives

- the influence matrices (Eq. 10.3-10.5): the velocity induced at each strip's quarter-chord
  point (along e_n and e_c; the flow the bound vortex feels, for the Kutta-Joukowski force) and
  at its three-quarter-chord point (along e_n; what sets the circulation, Weissinger's rule),
  per unit circulation of every strip;
- the circulation of all strips from one small dense linear solve (Eq. 10.6-10.9): the
  strip's 2-D circulation law with the finite-span lag (Eq. 10.8), driven by the kinematic
  3/4-chord angle plus the induced angle the circulation itself causes.

What a stalled strip sheds (Eq. 10.10) is an input here; how the induced velocity enters the
strip forces is the kernel's (strips.py). Conventions (docs/DESIGN.md): a circulation is
positive when it gives a force along +e_n in flow along +e_c (Kutta-Joukowski rho v x Gamma l,
bound vortex along l = e_p = e_n x e_c, the same sense on both wings); induced velocities are
air velocities (a lifting wing's downwash along e_n is negative); angles are velocities over U.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from scipy.linalg import lapack

from . import induced_compiled
from .finite_wing import StripGeometry

FOUR_PI = 4.0 * math.pi
#: vortex-core radius of a trailing leg as a fraction of the strip width at its node (mst-spec
#: 10.2): the Biot-Savart law is exact outside the core and linear in the distance inside, so a
#: collocation point near a leg (wings crossing, strips folded) stays finite. The nearest legs of
#: a regular row of strips lie half a strip width away, where the core never acts.
CORE_FRACTION = 0.1
_MIRROR = np.array([1.0, -1.0, 1.0])


class Influence:
    """Induced velocity at strip i per unit circulation of strip j (1/m), mst-spec Eq. 10.3-10.5.

    collocation (n,n) at the three-quarter-chord point, along e_n,i, less the strip's own 2-D
                bound vortex (what sets the circulation, Weissinger's rule, Eq. 10.5)
    normal      (n,n) at the quarter-chord point, along e_n,i (what the bound vortex feels)
    chordwise   (n,n) at the quarter-chord point, along e_c,i
    stacked     (3n, n) the three in this order, one array (one product per solution)

    The LU factorizations of the lifting-line systems (I - diag(gain) A^3/4) solved with it
    are kept with it, one per distinct gain (mst-spec 10.8): over the Newton iterates of a step
    the regimes, hence the gains, are held, and while the influence is reused (see
    :meth:`exuflap.aero.lifting_line.LiftingLineWing.influence`) each solve is two triangular
    solves.
    """

    __slots__ = ("stacked", "collocation", "normal", "chordwise", "_factors", "_compiled")

    def __init__(self, stacked, compiled=None):
        n = stacked.shape[1]
        self.stacked = stacked
        self.collocation, self.normal, self.chordwise = stacked[:n], stacked[n:2 * n], stacked[2 * n:]
        self._factors = {}
        self._compiled = compiled            # induced_compiled.kernels(), or None: LAPACK

    def solve(self, gain, rhs):
        """Gamma from (I - diag(gain) A^3/4) Gamma = rhs (Eq. 10.7), factorizing once per
        distinct gain (real or complex (n,)); rhs (n,) or (n, k)."""
        gain = np.asarray(gain)
        key = (gain.dtype.char, gain.tobytes())
        got = self._factors.get(key)
        if got is None:
            if len(self._factors) >= 4:       # mean and oscillation, attached and weighted
                self._factors.pop(next(iter(self._factors)))
            got = self._factors[key] = (_factorize(self.collocation, gain) if self._compiled is None
                                        else factorize_compiled(self._compiled, self.collocation, gain))
        if self._compiled is None:
            return _substitute(got, rhs)
        return _substitute_compiled(self._compiled, got, rhs)


class Horseshoes:
    """The run-constant layout of the horseshoes (mst-spec 10.2): which strips form a wing,
    where the trailing legs start, and their core radii. Built once per run; ``influence``
    then takes each evaluation's StripGeometry.

    chord, width (n,)  strip chords and widths (m), > 0
    chains             ((start, stop), ...): strips start..stop-1 form one wing, ordered root
                       to tip; neighbours share the trailing leg at their common end (where the
                       strip centres place it, Eq. 10.2), so a continuous wing sheds one
                       continuous sheet. Strips in no chain are wings of their own.
    mirror             the half rig: every horseshoe has an image in the plane y = 0 (the
                       modelled wing's mirror image, same circulation); images act on the
                       strips but are not solved for.
    core_fraction      vortex-core radius / strip width (Eq. 10.3)

    compiled           False: numpy and LAPACK (the reference); True: the compiled kernels of
                       :mod:`.induced_compiled` (the same matrices and solutions to round-off;
                       RuntimeError when numba is not importable)

    ``influence`` fills two scratch arrays of the layout (the features' constant entries are set
    once): one layout per thread.
    """

    def __init__(self, chord, width, chains=(), mirror=False, core_fraction=CORE_FRACTION, compiled=False):
        c = np.asarray(chord, dtype=float)
        w = np.asarray(width, dtype=float)
        n = c.shape[0] if c.ndim else 0
        if c.ndim != 1 or w.shape != c.shape or not (np.all(c > 0.0) and np.all(w > 0.0)):
            raise ValueError("induced.Horseshoes: chord and width must be (n,) arrays > 0")
        covered = np.zeros(n, dtype=int)
        chains = tuple((int(a), int(b)) for a, b in chains)
        for a, b in chains:
            if not 0 <= a < b <= n:
                raise ValueError(f"induced.Horseshoes: chain ({a}, {b}) is outside 0..{n} or empty")
            covered[a:b] += 1
        if np.any(covered > 1):
            raise ValueError("induced.Horseshoes: chains overlap")
        chains = tuple(sorted(chains + tuple((int(i), int(i) + 1) for i in np.flatnonzero(covered == 0))))
        self.n, self.chord, self.width, self.chains, self.mirror = n, c, w, chains, bool(mirror)
        # Leg start points (nodes) as fixed linear combinations of the strip centres (Eq. 10.2):
        # the inner node between strips k, k+1 of a chain divides q_k q_k+1 in the ratio of the
        # widths (the strip boundary of a straight wing); the end nodes extrapolate the end strips
        # by half a width. A single-strip chain gets its ends from e_p (``_single``).
        rows, single, cores = [], [], []
        layout = []              # (first strip, stop, first node) per chain
        node = 0
        for a, b in chains:
            m = b - a
            wk = w[a:b]
            if m == 1:
                for s in (-1.0, 1.0):
                    r = np.zeros(n)
                    r[a] = 1.0
                    rows.append(r)
                    single.append((node + (s > 0), a, s))
                cores += [wk[0], wk[0]]
            else:
                r = np.zeros(n)
                f = wk[0] / (wk[0] + wk[1])
                r[a], r[a + 1] = 1.0 + f, -f
                rows.append(r)
                for k in range(m - 1):
                    r = np.zeros(n)
                    f = wk[k] / (wk[k] + wk[k + 1])
                    r[a + k], r[a + k + 1] = 1.0 - f, f
                    rows.append(r)
                r = np.zeros(n)
                f = wk[-1] / (wk[-2] + wk[-1])
                r[b - 1], r[b - 2] = 1.0 + f, -f
                rows.append(r)
                cores += [wk[0]] + list(0.5 * (wk[:-1] + wk[1:])) + [wk[-1]]
            layout.append((a, b, node))
            node += m + 1
        self.n_nodes = node
        self._weights = np.array(rows)                       # (M, n)
        self._single = single                                # (node, strip, +-1) for m == 1
        core2 = (float(core_fraction) * np.array(cores)) ** 2
        if self.mirror:
            # image of a horseshoe in y = 0 runs from M b to M a: reflected nodes, opposite sign
            core2 = np.concatenate([core2, core2])
        self._layout = layout
        self._signed = None
        self._core2 = core2
        self._chain_first = np.array([a for a, b, _ in layout])
        self._chain_next = np.array([a + 1 if b - a > 1 else a for a, b, _ in layout])
        self._own = 1.0 / (math.pi * c)                      # own 2-D bound vortex at 3/4 chord
        # x_p = c/2: the 3/4-chord point behind the 1/4 point (Eq. 10.4)
        self._inv_xp2 = (1.0 / (0.5 * c) ** 2)[:, None]
        self._right = np.zeros((12, core2.shape[0]))
        self._right[3] = 1.0
        self._left = np.zeros((5 * n, 12))
        self._left[0:n, 4] = 1.0
        self._left[n:2 * n, 8] = -1.0
        self.compiled = induced_compiled.kernels() if compiled else None
        if compiled and self.compiled is None:
            raise RuntimeError("induced.Horseshoes: the compiled kernels need numba (pip install 'exuflap[fast]')")
        self._scatter = None                                 # compiled node -> strip map

    def influence(self, geometry: StripGeometry, air_velocity) -> Influence:
        """Influence matrices at this evaluation (mst-spec Eq. 10.3-10.5).

        A semi-infinite leg from node N along the unit vector u induces at r = x - N
            v = (u x r) (1 + u.r/|r|) / (4 pi max(|r|^2 - (u.r)^2, eps^2))     (Eq. 10.3)
        per unit circulation. With r = q_i - N_k every (strip, node) term is a sum of products
        of a strip feature and a node feature (u.r = u.q - u.N, |r|^2 = |q|^2 - 2 q.N + |N|^2,
        (u x r).e = u.(q x e) - e.(u x N)), so all of them come from one matrix product.
        """
        n = self.n
        q, e_c, e_n, vel = geometry.quarter_chord, geometry.e_c, geometry.e_n, geometry.velocity
        if not (np.shape(q) == np.shape(e_c) == np.shape(e_n) == (n, 3)) or (
                vel is not None and np.shape(vel) != (n, 3)):
            raise ValueError(f"induced.influence: the geometry's arrays must have shape ({n}, 3) "
                             f"(the layout's strips), got {np.shape(q)}")
        air = np.asarray(air_velocity, dtype=float)
        if self.compiled is not None:
            return self._influence_compiled(q, e_c, e_n, vel, air)
        w = self._weights
        if vel is None:
            nodes = w @ q
            rel = np.broadcast_to(air, nodes.shape)
        else:
            qv = w @ np.concatenate([q, vel], axis=1)
            nodes = qv[:, :3]
            rel = air - qv[:, 3:]
        # every cross product in one pass: e_p = e_n x e_c, q x e_n, q x e_c, rel x N
        cr = _cross(np.concatenate([e_n, q, q, rel]), np.concatenate([e_c, e_n, e_c, nodes]))
        e_p = cr[:n]
        hr = cr[3 * n:]
        if self._single:
            for node, strip, s in self._single:
                nodes[node] += (0.5 * s * self.width[strip]) * e_p[strip]
            hr = _cross(rel, nodes)
        if self.mirror:
            nodes = np.concatenate([nodes, nodes * _MIRROR])
            rel = np.concatenate([rel, rel * _MIRROR])
            hr = np.concatenate([hr, -(hr * _MIRROR)])       # (M a) x (M b) = -M (a x b)
        inv = 1.0 / np.sqrt((rel * rel).sum(1))
        # node features (12, M): N, 1, |N|^2, u, u.N, u x N (row 3 = 1 is set once)
        right = self._right
        right[0:3] = nodes.T
        right[4] = (nodes * nodes).sum(1)
        np.multiply(rel.T, inv, out=right[5:8])
        right[8] = right[5] * right[0] + right[6] * right[1] + right[7] * right[2]
        np.multiply(hr.T, inv, out=right[9:12])
        # strip rows (5n, 12): |r|^2, u.r, s = r.e_p, (u x r).e_n, (u x r).e_c (constants set once)
        left = self._left
        left[0:n, 0:3] = -2.0 * q
        left[0:n, 3] = (q * q).sum(1)
        left[n:2 * n, 5:8] = q
        left[2 * n:3 * n, 0:3] = -e_p
        left[2 * n:3 * n, 3] = (e_p * q).sum(1)
        left[3 * n:5 * n, 5:8] = cr[n:3 * n]
        left[3 * n:4 * n, 9:12] = -e_n
        left[4 * n:5 * n, 9:12] = -e_c
        feat = left @ right                                                  # (5n, M)
        r2, ur, s = feat[:n], feat[n:2 * n], feat[2 * n:3 * n]
        d2 = r2 - ur * ur
        np.maximum(d2, self._core2, out=d2)
        np.sqrt(r2, out=r2)
        np.divide(ur, r2, out=ur)
        ur += 1.0
        np.divide(ur, d2, out=ur)          # (1 + u.r/|r|) / d^2; the 1/(4 pi) is in the diff
        feat[3 * n:4 * n] *= ur
        feat[4 * n:5 * n] *= ur
        # Lifting-surface part of the 3/4-chord downwash (Eq. 10.4): the legs between the 1/4-
        # and the 3/4-chord point and the bound line, in the strip's own plane, per node at the
        # spanwise offset s = (q_i - N_k).e_p,i: r / (s x_p) / (4 pi), r = sqrt(s^2 + x_p^2),
        # x_p = c/2 (legs x_p / (s r), bound line s / (r x_p)) = sign(s) sqrt(1/s^2 + 1/x_p^2),
        # |s| held above the core radius
        g = np.multiply(s, s)
        np.maximum(g, self._core2, out=g)
        np.divide(1.0, g, out=g)
        g += self._inv_xp2
        np.sqrt(g, out=g)
        np.copysign(g, s, out=s)
        s += feat[3 * n:4 * n]
        # node differences per wing (each strip sheds +-Gamma at its two nodes; 1/(4 pi) and the
        # wing's sign in the matrix): rows [A^3/4 - own, A^n, A^c], the stacked Influence (Eq. 10.5)
        out = feat[2 * n:] @ self._signed_diff(q, e_p)
        out[:n].flat[:: n + 1] += self._own
        return Influence(out)

    def _influence_compiled(self, q, e_c, e_n, vel, air):
        """influence() by induced_compiled.influence: the same matrices to round-off."""
        q, e_c, e_n = np.asarray(q, dtype=float), np.asarray(e_c, dtype=float), np.asarray(e_n, dtype=float)
        if self._scatter is None:
            self._scatter = self._node_scatter(q, _cross(e_n, e_c))
        node_strip, node_sign, s_node, s_strip, s_sign = self._scatter
        has_vel = vel is not None
        out = np.empty((3 * self.n, self.n))
        self.compiled.influence(q, e_c, e_n, np.asarray(vel, dtype=float) if has_vel else q, has_vel, air,
                                self._weights, s_node, s_strip, s_sign, self.width, self.mirror, self._core2,
                                self._inv_xp2[:, 0], self._own, node_strip, node_sign, out)
        return Influence(out, self.compiled)

    def _node_scatter(self, q, e_p):
        """_signed_diff as, per node (images included), the (at most two) strips that shed there
        and their signed weights ((2, M) each, -1: none); and the single-strip wings' end
        offsets (Eq. 10.2)."""
        diff = self._signed_diff(q, e_p)
        mt = diff.shape[0]
        idx = -np.ones((2, mt), dtype=np.int64)
        sgn = np.zeros((2, mt))
        for k in range(mt):
            nz = np.flatnonzero(diff[k])
            idx[:len(nz), k] = nz
            sgn[:len(nz), k] = diff[k, nz]
        single = np.array(self._single, dtype=float).reshape(-1, 3)
        return (idx, sgn, single[:, 0].astype(np.int64), single[:, 1].astype(np.int64),
                np.ascontiguousarray(single[:, 2]))

    def _signed_diff(self, q, e_p):
        """The node-difference matrix (M, n): strip j of a wing sheds s Gamma_j / (4 pi) at its
        node toward the tip and -s Gamma_j / (4 pi) at the other, s = +1 where the wing's
        root-to-tip order runs along e_p (the right wing), -1 otherwise (Eq. 10.2); images
        with the opposite sign. A wing cannot turn its span axis against its own order: the
        signs are found once."""
        if self._signed is None:
            d = q[self._chain_next] - q[self._chain_first]
            dots = (d * e_p[self._chain_first]).sum(1)
            single = self._chain_next == self._chain_first
            sign = np.where(single | (dots >= 0.0), 1.0, -1.0)
            m0 = self.n_nodes
            diff = np.zeros((self._core2.shape[0], self.n))
            for i, (a, b, n0) in enumerate(self._layout):
                for k in range(b - a):
                    diff[n0 + k, a + k] = -sign[i]
                    diff[n0 + k + 1, a + k] = sign[i]
                    if self.mirror:
                        diff[m0 + n0 + k, a + k] = sign[i]
                        diff[m0 + n0 + k + 1, a + k] = -sign[i]
            self._signed = diff / FOUR_PI
        return self._signed


def _cross(a, b):
    """Row-wise cross product of (k, 3) arrays (np.cross costs several times more here)."""
    out = np.empty_like(a)
    a0, a1, a2 = a[:, 0], a[:, 1], a[:, 2]
    b0, b1, b2 = b[:, 0], b[:, 1], b[:, 2]
    np.subtract(a1 * b2, a2 * b1, out=out[:, 0])
    np.subtract(a2 * b0, a0 * b2, out=out[:, 1])
    np.subtract(a0 * b1, a1 * b0, out=out[:, 2])
    return out


def solve(a, gain, rhs):
    """Gamma from (I - diag(gain) A) Gamma = rhs, the lifting-line system (mst-spec Eq. 10.7).

    a (n,n) influence (1/m); gain (n,) real or complex; rhs (n,) or (n, k): k right-hand sides
    share one LU factorization (LAPACK getrf/getrs).
    """
    return _substitute(_factorize(a, gain), rhs)


def _substitute(factors, rhs):
    """The solution of a factorized lifting-line system (LAPACK getrs) for ``rhs`` (n,) or (n, k);
    a real factorization with a complex rhs is promoted."""
    lu, piv, cplx = factors
    if cplx or np.iscomplexobj(rhs):
        x, info = lapack.zgetrs(lu.astype(complex, copy=False), piv, np.asarray(rhs, dtype=complex))
    else:
        x, info = lapack.dgetrs(lu, piv, np.asarray(rhs, dtype=float))
    if info != 0:   # pragma: no cover - getrs fails only on bad arguments
        raise np.linalg.LinAlgError(f"induced.solve: getrs info {info}")
    return x


def factorize_compiled(kern, a, gain, idx=None):
    """_factorize by the compiled kernels: ('r', lu, piv) or ('c', lu_re, lu_im, piv); idx: the
    rows and columns of the system to factorize (default all)."""
    idx = np.arange(a.shape[0]) if idx is None else idx
    n = idx.shape[0]
    piv = np.empty(n, dtype=np.int64)
    if gain.dtype.kind == "c":
        lr, li = np.empty((n, n)), np.empty((n, n))
        ok = kern.factor_complex(a, idx, np.ascontiguousarray(gain.real), np.ascontiguousarray(gain.imag), lr, li, piv)
        got = ("c", lr, li, piv)
    else:
        lu = np.empty((n, n))
        ok = kern.factor_real(a, idx, np.asarray(gain, dtype=float), lu, piv)
        got = ("r", lu, piv)
    if not ok:
        raise np.linalg.LinAlgError("induced.solve: singular lifting-line matrix")
    return got


def _substitute_compiled(kern, factors, rhs):
    """_substitute for a compiled factorization; rhs (n,) or (n, k), real or complex."""
    rhs = np.asarray(rhs)
    b = rhs.reshape(rhs.shape[0], -1)
    if factors[0] == "c":
        x = kern.substitute_complex(factors[1], factors[2], factors[3], b.astype(complex))
    elif np.iscomplexobj(b):
        k = b.shape[1]
        xr = kern.substitute_real(factors[1], factors[2], np.concatenate([b.real, b.imag], axis=1))
        x = xr[:, :k] + 1j * xr[:, k:]
    else:
        x = kern.substitute_real(factors[1], factors[2], np.asarray(b, dtype=float))
    return x.reshape(rhs.shape)


def _factorize(a, gain):
    """LU of I - diag(gain) a (LAPACK getrf): (lu, piv, complex?)."""
    n = a.shape[0]
    mat = -(np.asarray(gain)[:, None] * a)
    mat.flat[:: n + 1] += 1.0
    cplx = np.iscomplexobj(mat)
    lu, piv, info = (lapack.zgetrf if cplx else lapack.dgetrf)(mat, overwrite_a=True)
    if info != 0:
        raise np.linalg.LinAlgError(f"induced.solve: singular lifting-line matrix (getrf info {info})")
    return lu, piv, cplx


def finite_span_lag(aspect_ratio):
    """(C1, C2) of the strip's lag in a lifting line (mst-spec Eq. 10.8).

    R. T. Jones' finite-span function (Scherer's fit, mst-spec 3.1), divided by the
    quasi-steady elliptic lifting line it contains: the one-pole lag L that gives
    L / (1 + 2 L / AR) = AR/(2+AR) C'(k; AR), i.e. C1* = 1 - f (1 - C1) / D, C2* = f C2 / D with
    f = AR/(2+AR), D = 1 - (1 - f)(1 - C1). AR -> infinity: C1 = 0.5, C2 = 0.181 (2-D).
    """
    ar = float(aspect_ratio)
    f = 1.0 / (1.0 + 2.0 / ar)
    c1 = 0.5 / (1.0 + 2.32 / ar)
    c2 = 0.181 + 0.772 / ar
    d = 1.0 - (1.0 - f) * (1.0 - c1)
    return 1.0 - f * (1.0 - c1) / d, f * c2 / d


class LinearLag(NamedTuple):
    """A lag whose output is linear in its current input: L[a] = gain a + offset (mst-spec
    10.3): the filter's exact step, its steady start (gain 1, offset 0), or a given filter
    state y (gain 1 - C1, offset C1 y)."""

    gain: np.ndarray
    offset: np.ndarray


class HarmonicLag(NamedTuple):
    """Fixed-k lag (mst-spec Eq. 10.9): L[a] = a_mean + Re(C'(k) phasor(a - a_mean)), exact for
    motion harmonic at omega about the mean.

    c_prime (n,) complex   F'(k) + i G'(k) of the finite-span lag at k = omega c / 2U
    tau (n,)               (c / 2U) G'/k: the k -> 0 time lag (used when omega = 0)
    mean (n,)              mean kinematic 3/4-chord angle (theta_bar)
    rate (n,)              its rate alpha_dot
    omega                  flapping circular frequency (rad/s), >= 0
    """

    c_prime: np.ndarray
    tau: np.ndarray
    mean: np.ndarray
    rate: np.ndarray
    omega: float


class LiftingLineSolution(NamedTuple):
    """What the strips need from one lifting-line solve (arrays (n,), or (n, k) for copies).

    circulation  Gamma shed by each strip (m^2/s)
    alpha_ind    induced angle at the 3/4-chord point, (A_colloc Gamma) / U: the lag's input
                 is alpha_kin + alpha_ind (rad)
    alpha_lag    the lag's output L[alpha_kin + alpha_ind] for every strip (rad)
    vortex_shift the bound vortex's flow angle minus alpha_lag: ((A_n - A_colloc) Gamma) / U,
                 the lifting-surface part it does not feel (Eq. 10.11, rad)
    dvx          induced velocity along the chord at the bound vortex (m/s)
    """

    circulation: np.ndarray
    alpha_ind: np.ndarray
    alpha_lag: np.ndarray
    vortex_shift: np.ndarray
    dvx: np.ndarray


def lifting_line(infl: Influence, speed_m_s, chord, alpha_kin, alpha0, lag,
                 weight=None, shed_fixed=None) -> LiftingLineSolution:
    """Circulation and induced angles of all strips (mst-spec 10.3-10.4, Eq. 10.6-10.9).

    Strip i sheds w_i Gamma_att,i + (1 - w_i) Gamma_fixed,i with
        Gamma_att = pi c U (L[alpha_kin + alpha_ind] + alpha0),  alpha_ind = A_colloc Gamma / U
    (``weight`` w: 1 attached or dynamic band, 0 separated, in between for a blended switch,
    None = all 1; ``shed_fixed``: what the separated strips shed, Eq. 10.10). One linear solve
    for a LinearLag; for a HarmonicLag one real (mean) and one complex (oscillation), or two
    real ones in sequence when omega = 0.

    ``alpha_kin``, ``weight``, ``shed_fixed`` and the lag arrays may be (n,) or (n, k): k copies
    of the strips in different states sharing the geometry (the coupling's perturbed copies).
    """
    U = float(speed_m_s)
    a = infl.collocation
    n = a.shape[0]
    cols = np.ndim(alpha_kin) == 2
    pc = math.pi * np.asarray(chord, dtype=float)
    if cols:
        pc = pc[:, None]
    w = 1.0 if weight is None else weight
    fixed = 0.0 if shed_fixed is None else (1.0 - w) * shed_fixed
    base = (w * pc) * U
    if isinstance(lag, LinearLag):
        g = lag.gain
        gamma = _solve_cols(infl, base * g / U, base * (g * alpha_kin + lag.offset + alpha0) + fixed)
        prod = (infl.stacked @ gamma) / U
        alpha_ind = prod[:n]
        alpha_lag = g * (alpha_kin + alpha_ind) + lag.offset
    elif isinstance(lag, HarmonicLag):
        cp = lag.c_prime[:, None] if cols else lag.c_prime
        if lag.omega > 0.0:
            gain = w * pc                         # base / U
            mean = _solve_cols(infl, gain, base * (lag.mean + alpha0) + fixed)
            x = alpha_kin - lag.mean
            y = lag.rate / lag.omega
            phasor = x - 1j * y
            osc = _solve_cols(infl, gain * cp, (base * cp) * phasor)
            if cols:
                gamma = mean + osc.real
                prod = (infl.stacked @ gamma) / U
                a_osc = (a @ osc) / U
                alpha_lag = lag.mean + (prod[:n] - a_osc.real) + (cp * (phasor + a_osc)).real
            else:   # one product for Gamma and both parts of the oscillation (real arithmetic)
                ro, io = osc.real, osc.imag
                gamma = mean + ro
                p3 = infl.stacked @ np.stack([gamma, ro, io], axis=1)
                p3 *= 1.0 / U
                prod = p3[:, 0]
                # L[a] = a_mean + (A mean)/U + Re(C' (phasor + (A osc)/U)), C' = F + iG
                alpha_lag = (lag.mean + (prod[:n] - p3[:n, 1]) + cp.real * (x + p3[:n, 1])
                             - cp.imag * (p3[:n, 2] - y))
            alpha_ind = prod[:n]
        else:
            # k -> 0 (mst-spec 6.2): L[a] = a + tau a_dot, with the quasi-steady rate of the
            # induced angle (one matrix, two solves)
            tau = lag.tau[:, None] if cols else lag.tau
            gdot = _solve_cols(infl, base / U, base * lag.rate)
            rate = lag.rate + (a @ gdot) / U
            gamma = _solve_cols(infl, base / U, base * (alpha_kin + tau * rate + alpha0) + fixed)
            prod = (infl.stacked @ gamma) / U
            alpha_ind = prod[:n]
            alpha_lag = alpha_kin + alpha_ind + tau * rate
    else:
        raise TypeError("induced.lifting_line: lag must be a LinearLag or a HarmonicLag")
    return LiftingLineSolution(gamma, alpha_ind, alpha_lag, prod[n:2 * n] - alpha_ind, U * prod[2 * n:])


def _solve_cols(infl, gain, rhs):
    """Influence.solve where the gain may differ per copy (column): one LU per distinct gain."""
    if np.ndim(gain) == 0:
        gain = np.full(infl.collocation.shape[0], gain)
    if np.ndim(rhs) == 1 or np.ndim(gain) == 1:
        return infl.solve(gain, rhs)
    gain = np.broadcast_to(gain, rhs.shape)
    if np.all(gain == gain[:, :1]):
        return infl.solve(np.ascontiguousarray(gain[:, 0]), rhs)
    return np.stack([infl.solve(np.ascontiguousarray(gain[:, j]), rhs[:, j]) for j in range(rhs.shape[1])], axis=1)


def shed_separated(cd_cross, chord, V_x, V_n, V_hat):
    """Circulation shed by a separated strip (mst-spec Eq. 10.10): the lift part of its
    cross-flow normal force (Eq. 7), Gamma = N' V_x / (rho V_hat^2) = (Cd)c c V_n V_x / (2 V_hat)."""
    return 0.5 * cd_cross * chord * V_n * V_x / np.maximum(V_hat, 1e-300)
