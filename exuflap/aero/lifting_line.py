"""The lifting-line finite-wing model of the strips (``aero.induced = "lifting-line"``, mst-spec 10).

Where the uniform model gives every strip the factor AR/(2+AR), the mean downwash w0 and Jones'
finite-span lag (mst-spec 3.1), this one solves, per evaluation, the circulation of all strips of
both wings with the horseshoes of :mod:`exuflap.aero.induced` on the instantaneous strip
positions (mst-spec 10.2-10.3) and gives each strip

- ``alpha_eff``     its lagged circulation angle L[alpha_tot + alpha_i] (alpha' + theta_bar),
- ``vortex_shift``  the angle the bound vortex feels on top of it ((A^n - A^3/4) Gamma / U),
- ``dvx``           the induced velocity along its chord at the bound vortex,
- ``lag_input``     the lag's input alpha_tot + alpha_i (the filter's memory), and ``lag_y``,

for the attached-flow terms of :mod:`exuflap.aero.attached` (mst-spec 10.4). Which strips shed
what (attached: the bound circulation; separated: the lift of the cross-flow force, Eq. 10.10)
comes in as weights; the kernel runs the attached-flow solution for the regime tests and the
weighted one for the forces (mst-spec 10.5).
"""
from __future__ import annotations

import math
from typing import NamedTuple, Optional

import numpy as np

from . import induced
from .induced import factorize_compiled as _factorize_compiled
from . import lag as _lag


#: relative geometry change below which the influence matrices are reused (mst-spec 10.8,
#: LiftingLineWing.influence): loads within 3e-4 of their peak on the default rig case
REUSE_TOLERANCE = 1e-2
#: the same for neighbouring strips' positions and velocities relative to each other (the near
#: field), which smooth motions of a wing change far less than the absolute ones
RELATIVE_TOLERANCE = 3e-3


class LiftingLineState(NamedTuple):
    """One lifting-line solution of all strips ((n,) arrays, or (n, k) for k copies)."""

    alpha_eff: np.ndarray
    vortex_shift: np.ndarray
    dvx: np.ndarray
    alpha_ind: np.ndarray
    lag_input: np.ndarray
    lag_y: Optional[np.ndarray]
    circulation: np.ndarray


class _Gains(NamedTuple):
    """What the fixed-k solution keeps per set of weights w (LiftingLineWing._harmonic)."""

    key: bytes                 # w.tobytes()
    gain: np.ndarray           # w pi c
    gain_cp: np.ndarray        # w pi c C*
    rhs_mean: np.ndarray       # w pi c U (theta_bar + alpha0)
    base_cp: np.ndarray        # w pi c C* U
    one_minus_w: np.ndarray
    base_re: np.ndarray        # base_cp's real and imaginary parts, contiguous (compiled kernels)
    base_im: np.ndarray
    att: np.ndarray            # strips that solve for their circulation (w != 0) ...
    sep: np.ndarray            # ... and those that shed a given one (w == 0: unit rows, Eq. 10.10)


def _solving(w):
    """(att, sep): the strips of weights w that solve for their circulation, and those that shed
    a given one (weight 0: their rows of the system are unit rows, which the compiled solves
    eliminate)."""
    return np.flatnonzero(w != 0.0), np.flatnonzero(w == 0.0)


class LiftingLineWing:
    """Run constants of the lifting line for a set of strips (mst-spec 10).

    chord, width (n,)  of the strips; chains, mirror: the wings (:class:`induced.Horseshoes`)
    speed_m_s, aspect_ratio, frequency_hz, theta_bar, alpha0, lag ('fixed-k' | 'filter')
    The lag constants are the finite-span lag of Eq. 10.8 at the wing's aspect ratio; compiled:
    the kernels of :mod:`.induced_compiled` instead of numpy (:class:`induced.Horseshoes`).
    """

    def __init__(self, chord, width, chains, mirror, speed_m_s, aspect_ratio, frequency_hz, theta_bar,
                 alpha0, lag, compiled=False):
        self.horseshoes = induced.Horseshoes(chord, width, chains=chains, mirror=mirror, compiled=compiled)
        c = self.horseshoes.chord
        self.chord = c
        self.U = float(speed_m_s)
        self.air = np.array([self.U, 0.0, 0.0])
        self.alpha0 = float(alpha0)
        self.lag = lag
        self.c1, self.c2 = induced.finite_span_lag(aspect_ratio)
        self.theta_bar = np.broadcast_to(np.asarray(theta_bar, dtype=float), c.shape)
        self._theta_bar_c = np.ascontiguousarray(self.theta_bar)       # for the compiled kernels
        self.omega = 2.0 * math.pi * float(frequency_hz)
        k = self.omega * c / (2.0 * self.U)
        den = 1.0 / (k * k + self.c2 * self.c2)
        self.c_prime = (1.0 - self.c1 * k * k * den) - 1j * (self.c1 * self.c2 * k * den)
        self.tau = (0.5 / self.U) * c * (-self.c1 * self.c2 * den)    # (c/2U) G'/k
        self.filter_rate = 2.0 * self.U * self.c2 / c
        self._last = None                                               # (geometry, Influence)
        self.reuse_tolerance = REUSE_TOLERANCE
        self._tol_q = REUSE_TOLERANCE * float(np.min(self.horseshoes.width))
        self._tol_v = REUSE_TOLERANCE * self.U
        self._diff = np.empty((c.shape[0], 3))
        # neighbouring strips of a wing (the near field: a strip and the legs half a width away)
        pairs = [(k, k + 1) for a, b in self.horseshoes.chains for k in range(a, b - 1)]
        self._pair_a = np.array([p[0] for p in pairs], dtype=int)
        self._pair_b = np.array([p[1] for p in pairs], dtype=int)
        self._tol_rel_q = RELATIVE_TOLERANCE * float(np.min(self.horseshoes.width))
        self._tol_rel_v = RELATIVE_TOLERANCE * self.U
        self._step = None                                               # filter step factors
        self._weights = None                                            # fixed-k gains per weights
        self._facts = []                                 # [(influence, gains key, LUs)]: _compiled_factors
        self._weight_obj = None                                         # the weights of _weights
        self._cp_re, self._cp_im = self.c_prime.real.copy(), self.c_prime.imag.copy()

    def influence(self, geometry: induced.StripGeometry) -> induced.Influence:
        """Influence matrices of this geometry (mst-spec 10.8). Those of the geometry they were
        last built for serve while this one stays within ``reuse_tolerance`` of it: every
        quarter-chord point within that fraction of the narrowest strip, every frame vector
        within that (rad), every velocity within that fraction of U; and neighbouring strips'
        positions and velocities relative to each other within RELATIVE_TOLERANCE. An entry
        changes by the relative distance a leg moves (the nearest legs are half a strip away,
        hence the tighter relative test) or the angle it turns (its direction follows the
        relative flow: a velocity change of the tolerance x U turns the legs by the tolerance
        (rad) and moves the loads by up to about half the tolerance of their peak, the worst
        case within the tolerances); on the implicit coupling's calls (the default rig case,
        benchmarks/aero_kernel.py's replay) the loads stay within 3e-4 of their peak and the
        Newton iterates of a step mostly stay this close. 0 rebuilds unless the geometry is
        exactly the same (the aero-Jacobian copies of one state)."""
        last = self._last
        if last is not None:
            ref = last[0]
            # the compiled reuse test passes an identical geometry by itself
            exact_first = self.horseshoes.compiled is None or self.reuse_tolerance <= 0.0
            if ref is geometry or (exact_first and ref.same_as(geometry)) or self._close(ref, geometry):
                return last[1]
        infl = self.horseshoes.influence(geometry, self.air)
        self._last = (geometry, infl)
        return infl

    def _close(self, ref, geo):
        tol = self.reuse_tolerance
        if tol <= 0.0 or (ref.velocity is None) != (geo.velocity is None):
            return False
        kern = self.horseshoes.compiled
        if kern is not None:
            has_vel = ref.velocity is not None
            return kern.close(geo.quarter_chord, ref.quarter_chord, geo.e_n, ref.e_n, geo.e_c, ref.e_c,
                              geo.velocity if has_vel else geo.quarter_chord,
                              ref.velocity if has_vel else ref.quarter_chord, has_vel, self._tol_q, tol,
                              self._tol_v, self._pair_a, self._pair_b, self._tol_rel_q, self._tol_rel_v)
        d = self._diff
        if (np.abs(np.subtract(geo.quarter_chord, ref.quarter_chord, out=d)).max() > self._tol_q
                or np.abs(np.subtract(geo.e_n, ref.e_n, out=d)).max() > tol
                or np.abs(np.subtract(geo.e_c, ref.e_c, out=d)).max() > tol):
            return False
        if ref.velocity is not None and np.abs(np.subtract(geo.velocity, ref.velocity, out=d)).max() > self._tol_v:
            return False
        if self._pair_a.size == 0:
            return True
        # the near field follows the strips' positions and velocities relative to their
        # neighbours: a change that is not smooth along the span moves a strip against its own
        # legs, where an entry is largest (mst-spec 10.8)
        a, b = self._pair_a, self._pair_b
        if np.abs((geo.quarter_chord[b] - geo.quarter_chord[a]) - (ref.quarter_chord[b] - ref.quarter_chord[a])
                  ).max() > self._tol_rel_q:
            return False
        return ref.velocity is None or np.abs((geo.velocity[b] - geo.velocity[a])
                                              - (ref.velocity[b] - ref.velocity[a])).max() <= self._tol_rel_v

    def linear_lag(self, lag_state, copies):
        """The filter lag as L[a] = g a + h at this instant (mst-spec 10.3), and the function of
        its input that gives the filter state: y = (L[a] - (1 - C1) a) / C1."""
        n = self.chord.shape[0]
        c1 = self.c1
        shape = (n,) if copies == 1 else (n, copies)
        if lag_state is None:                                   # steady start: y = a
            return induced.LinearLag(np.ones(shape), np.zeros(shape)), None
        if isinstance(lag_state, (_lag.FilterState, tuple)):
            y_n, a_n, dt = ((lag_state.y, lag_state.alpha, lag_state.dt)
                            if isinstance(lag_state, _lag.FilterState) else lag_state)
            y_n, a_n, dt = np.asarray(y_n, dtype=float), np.asarray(a_n, dtype=float), float(dt)
            if dt == 0.0:
                return induced.LinearLag(np.full(shape, 1.0 - c1), c1 * y_n), c1
            e, f = self._step_factors(dt, copies)
            # the exact step (lag.filter_step) for an input linear over the step
            return induced.LinearLag(1.0 - c1 * f, c1 * ((y_n - a_n) * e + a_n * f)), c1
        y = np.asarray(lag_state, dtype=float)
        return induced.LinearLag(np.full(shape, 1.0 - c1), c1 * y), c1

    def _harmonic(self, infl, alpha_tot, alpha_dot, weight, shed_fixed):
        """induced.lifting_line's fixed-k branch for one set of strips (Eq. 10.9), with the
        weight-dependent gains and right-hand-side parts kept while the weights stay (the held
        regimes of a Newton solve): the same arithmetic, fewer array operations."""
        n = self.chord.shape[0]
        got = self._weights
        if got is None or weight is None or weight is not self._weight_obj:
            # (the same weights object as the last call, as over a Newton solve's held regimes,
            # keeps its gains without comparing)
            w = np.ones(n) if weight is None else np.asarray(weight, dtype=float)
            key = w.tobytes()
            if got is None or got.key != key:
                gain = w * (math.pi * self.chord)                       # w pi c (= base / U)
                gain_cp = gain * self.c_prime
                base_cp = gain_cp * self.U
                got = self._weights = _Gains(key, gain, gain_cp, (gain * self.U) * (self.theta_bar + self.alpha0),
                                             base_cp, 1.0 - w, base_cp.real.copy(), base_cp.imag.copy(),
                                             *_solving(w))
            self._weight_obj = weight
        gain, gain_cp, base_cp = got.gain, got.gain_cp, got.base_cp
        rhs = got.rhs_mean if shed_fixed is None else got.rhs_mean + got.one_minus_w * shed_fixed
        kern = self.horseshoes.compiled
        if kern is not None:
            att, sep = got.att, got.sep

            def factorize():
                # the two factorizations of this influence and these weights, of the rows that
                # solve for their circulation
                idx = att if sep.size else None
                return (_factorize_compiled(kern, infl.collocation, gain, idx=idx)[1:],
                        _factorize_compiled(kern, infl.collocation, gain_cp, idx=idx)[1:])
            (lu, piv), (lr, li, piv_c) = self._compiled_factors(infl, b"h" + got.key, factorize)
            out = np.empty((6, n))
            kern.harmonic(infl.stacked, lu, piv, lr, li, piv_c, att, sep, rhs, gain, got.base_re, got.base_im,
                          np.asarray(alpha_tot, dtype=float), np.asarray(alpha_dot, dtype=float), 1.0 / self.omega,
                          self._theta_bar_c, self._cp_re, self._cp_im, self.U, out)
            return LiftingLineState(out[0], out[1], out[2], out[3], out[4], None, out[5])
        mean = infl.solve(gain, rhs)
        x = alpha_tot - self.theta_bar
        y = alpha_dot * (1.0 / self.omega)
        osc = infl.solve(gain_cp, base_cp * (x - 1j * y))
        ro, io = osc.real, osc.imag
        gamma = mean + ro
        p3 = infl.stacked @ np.stack([gamma, ro, io], axis=1)
        p3 *= 1.0 / self.U
        alpha_ind = p3[:n, 0]
        # L[a] = a_mean + (A mean)/U + Re(C' (phasor + (A osc)/U)), C' = F + iG (Eq. 10.9)
        alpha_lag = (self.theta_bar + (alpha_ind - p3[:n, 1]) + self._cp_re * (x + p3[:n, 1])
                     - self._cp_im * (p3[:n, 2] - y))
        return LiftingLineState(alpha_lag, p3[n:2 * n, 0] - alpha_ind, self.U * p3[2 * n:, 0], alpha_ind,
                                alpha_tot + alpha_ind, None, gamma)

    def _linear(self, infl, alpha_tot, lag, c1, weight, shed_fixed):
        """induced.lifting_line's LinearLag branch (the filter, Eq. 10.7 with L[a] = g a + h) for
        one set of strips by the compiled kernels, the strips that shed a given circulation
        eliminated (as _harmonic); lag_y as solve() gives it."""
        kern = self.horseshoes.compiled
        n = self.chord.shape[0]
        w = np.ones(n) if weight is None else np.asarray(weight, dtype=float)
        g = np.asarray(lag.gain, dtype=float)
        wpc = w * (math.pi * self.chord)
        gain = wpc * g                                          # base g / U

        def factorize():
            att, sep = _solving(w)
            return _factorize_compiled(kern, infl.collocation, gain, idx=att if sep.size else None)[1:] + (att, sep)
        lu, piv, att, sep = self._compiled_factors(infl, b"l" + gain.tobytes(), factorize)
        alpha_tot = np.asarray(alpha_tot, dtype=float)
        offset = np.asarray(lag.offset, dtype=float)
        rhs = (wpc * self.U) * (g * alpha_tot + offset + self.alpha0)
        if shed_fixed is not None:
            rhs = rhs + (1.0 - w) * shed_fixed
        out = np.empty((7, n))
        kern.linear(infl.stacked, lu, piv, att, sep, rhs, gain, g, offset, alpha_tot,
                    0.0 if c1 is None else float(c1), c1 is not None, self.U, out)
        return LiftingLineState(out[0], out[1], out[2], out[3], out[4], out[5], out[6])

    def _compiled_factors(self, infl, key, factorize):
        """The compiled factorizations of this influence for the gains ``key`` names, made by
        ``factorize()`` when not kept; the last two are kept (over a step, the attached-flow
        solution for the regime tests and the weighted one share an influence)."""
        got = next((f for i, k, f in self._facts if i is infl and k == key), None)
        if got is None:
            got = factorize()
            self._facts = [(infl, key, got)] + self._facts[:1]
        return got

    def _step_factors(self, dt, copies):
        """exp(-x) and (1 - exp(-x))/x, x = rate dt, per strip (kept for the last step size)."""
        key = (dt, copies)
        if self._step is None or self._step[0] != key:
            rate = self.filter_rate if copies == 1 else self.filter_rate[:, None]
            x = rate * dt
            one_minus_e = -np.expm1(-x)
            self._step = (key, 1.0 - one_minus_e, one_minus_e / x)
        return self._step[1], self._step[2]

    def solve(self, geometry, alpha_tot, alpha_dot, lag_state=None, weight=None,
              shed_fixed=None) -> LiftingLineState:
        """The lifting line of this instant (mst-spec Eq. 10.6-10.9).

        alpha_tot  (n,) or (n, k) kinematic total 3/4-chord angles; alpha_dot their rate
                   (fixed-k only); weight / shed_fixed: what each strip sheds (Eq. 10.7, 10.10)
        """
        infl = self.influence(geometry)
        copies = 1 if np.ndim(alpha_tot) == 1 else alpha_tot.shape[1]
        c1 = None
        if self.lag == "fixed-k" and np.ndim(alpha_tot) == 1 and self.omega > 0.0:
            return self._harmonic(infl, alpha_tot, alpha_dot, weight, shed_fixed)
        if self.lag == "fixed-k":
            tb = self.theta_bar if copies == 1 else self.theta_bar[:, None]
            lag = induced.HarmonicLag(self.c_prime, self.tau, tb, alpha_dot, self.omega)
        else:
            lag, c1 = self.linear_lag(lag_state, copies)
            if copies == 1 and self.horseshoes.compiled is not None:
                return self._linear(infl, alpha_tot, lag, c1, weight, shed_fixed)
        sol = induced.lifting_line(infl, self.U, self.chord, alpha_tot, self.alpha0, lag,
                                   weight=weight, shed_fixed=shed_fixed)
        lag_input = alpha_tot + sol.alpha_ind
        lag_y = None
        if self.lag != "fixed-k":
            # the filter state of this input: alpha_lag = (1 - C1) a + C1 y (mst-spec 5)
            lag_y = lag_input.copy() if c1 is None else (sol.alpha_lag - (1.0 - c1) * lag_input) / c1
        return LiftingLineState(sol.alpha_lag, sol.vortex_shift, sol.dvx, sol.alpha_ind, lag_input, lag_y,
                                sol.circulation)
