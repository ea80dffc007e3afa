"""The kernel's entry: loads of DeLaurier's MST and the paper's MST-Stall, all strips at once.

:class:`StripSet` is the kernel's input object, built once per run (as CCBlade's Rotor /
Section / OperatingPoint): the strips' chords and widths, the flow, the aspect ratio, the
flapping frequency, the mean incidence, the parameters and the options; its constants are
computed when it is built. :meth:`StripSet.loads` evaluates every strip from the instant's
:class:`~exuflap.aero.kinematics.StripKinematics` (and, for the filter lag, the memory).

Structure: the terms both models share (:mod:`exuflap.aero.attached`, paper Eq. 1-5, 7-8, 13),
the finite-wing terms (:mod:`exuflap.aero.finite_wing`: AR/(2+AR) and w0, per evaluation),
and one module per model behind one small interface (:mod:`exuflap.aero.mst`,
:mod:`exuflap.aero.mst_stall`, Eq. 1-8 and 13-18; mst-spec sections 2-5).
Conventions (docs/DESIGN.md): ``normal_N`` along the section normal e_n, ``chordwise_N``
toward the leading edge (along -e_c), ``moment_le_Nm`` about the leading edge, nose-up
positive (about e_p = e_n x e_c). Loads are per strip (already multiplied by the width dy).
Points of action (mst-spec 3.5): N_c (and, in the dynamic band, the suction turned normal) at
c/4, apparent mass N_a at c/2, plus the couples M_ac (attached and dynamic band) and M_a (all
regimes: it is non-circulatory); separated normal force (Eq. 7-8) at c/2, M_ac dropped.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from . import attached, induced, induced_compiled, mst, mst_stall
from .attached import as_strip_array, regime_window  # noqa: F401  (public: aero.identify uses regime_window)
from .finite_wing import FiniteWingTerms, StripGeometry, UniformFiniteWing  # noqa: F401
from .lifting_line import LiftingLineWing
from .kinematics import StripKinematics
from .lag import FilterState as _FilterState
from .params import MODELS as MODEL_NAMES
from .params import AeroOptions, AeroParams

ATTACHED, DYNAMIC_STALL, SEPARATED = 0, 1, 2
# one module per model (params.MODELS names them; a test keeps the two equal)
MODELS = {m.NAME: m for m in (mst, mst_stall)}
if tuple(MODELS) != MODEL_NAMES:  # pragma: no cover - a model module without its name there
    raise RuntimeError(f"aero.params.MODELS {MODEL_NAMES} and the model modules {tuple(MODELS)} disagree")


@dataclass(frozen=True)
class StripLoads:
    """Per-strip loads and diagnostics (arrays of shape (n,)).

    normal_N      normal force along e_n (N)
    chordwise_N   chordwise force toward the LE (N)
    moment_le_Nm  moment about the LE, nose-up positive (N m)
    regime        int8: 0 attached, 1 dynamic stall (MST-Stall only), 2 separated
    alpha_tot     total 3/4-chord angle (rad), the input of the filter update
    alpha_eff     alpha' + theta_bar (rad): lagged, finite-span effective angle
    gamma         1/4-chord relative angle (rad), Eq. 13 (diagnostic for MST)
    lag_y         filter state at this evaluation (filter lag), None for fixed-k
    switch        (stall_x, x_dyn): this state's own angles of the regime tests of Eq. 6 / 17
                  and Eq. 18 (x_dyn None for MST), also when the regimes were held; pass back
                  as ``hold=`` to keep these regimes, or to ``regimes_of`` to get them. With the
                  lifting line and held regimes it is worked out when first read (mst-spec 10.5)
    lag_input     the lag's input at this evaluation, the filter's memory: alpha_tot, or with
                  the lifting line alpha_tot + alpha_i (mst-spec 10.3); commit
                  ``FilterState(lag_y, lag_input, dt)``
    """

    normal_N: np.ndarray
    chordwise_N: np.ndarray
    moment_le_Nm: np.ndarray
    regime: np.ndarray
    alpha_tot: np.ndarray
    alpha_eff: np.ndarray
    gamma: np.ndarray
    lag_y: Optional[np.ndarray] = None
    switch: Optional[tuple] = None
    lag_input: Optional[np.ndarray] = None


@dataclass(frozen=True)
class Flow:
    """Free stream: speed U > 0 (m/s), density rho > 0 (kg/m^3), viscosity mu > 0 (Pa s)."""

    speed_m_s: float
    density_kg_m3: float
    viscosity_pa_s: float = 1.81e-5


def _positive(name, value):
    if not (isinstance(value, (int, float, np.floating)) and value > 0.0 and math.isfinite(value)):
        raise ValueError(f"StripSet: {name} must be a finite number > 0, got {value!r}")


class StripSet:
    """The strips of a run and everything about them that does not change with the motion.

    chord, width  (n,) chord (> 0) and strip width dy (>= 0) (m); scalars are broadcast
    flow          :class:`Flow`
    aspect_ratio  of the whole wing (b^2/S); ``math.inf`` gives the 2-D limit (mst-spec 6.3)
    frequency_hz  flapping frequency for fixed-k (k = omega c / 2U, mst-spec 3.1); >= 0
    theta_bar     (n,) or scalar mean chord pitch relative to U (rad); see attached.py
    params        :class:`AeroParams`; options :class:`AeroOptions`
    wings         the lifting line's wings (``options.induced = "lifting-line"``, mst-spec
                  10.2): ((start, stop), ...), strips start..stop-1 of one wing, root to tip;
                  None = all strips one wing
    mirror        the lifting line of the half rig: the modelled wing's mirror image in y = 0
                  acts too

    Immutable once built (its arrays are read-only); the run constants (lag factors, apparent
    mass, friction coefficients, the finite-wing terms) are computed here, once.
    """

    __slots__ = ("chord", "width", "flow", "aspect_ratio", "frequency_hz", "theta_bar", "params", "options",
                 "n", "finite_wing", "lifting_line", "_copies", "_K", "_model", "_compiled", "_memo", "_tiled")

    def __init__(self, chord, width, flow: Flow, aspect_ratio, frequency_hz, theta_bar,
                 params: AeroParams, options: AeroOptions, wings=None, mirror=False, *, _shared=None):
        if not isinstance(params, AeroParams) or not isinstance(options, AeroOptions):
            raise TypeError("StripSet: params must be AeroParams and options AeroOptions")
        if not isinstance(flow, Flow):
            raise TypeError("StripSet: flow must be a Flow")
        c = np.array(chord, dtype=float)        # own copies: the set is immutable
        dy = np.array(width, dtype=float)
        n = c.shape[0] if c.ndim else (dy.shape[0] if dy.ndim else 1)
        c = as_strip_array("chord", c, n)
        dy = as_strip_array("width", dy, n)
        if n and not np.all(c > 0.0):
            raise ValueError(f"StripSet: chord must be > 0 for every strip (min {c.min():g} m)")
        if n and not np.all(dy >= 0.0):
            raise ValueError(f"StripSet: width must be >= 0 for every strip (min {dy.min():g} m)")
        _positive("flow.speed_m_s", flow.speed_m_s)
        _positive("flow.density_kg_m3", flow.density_kg_m3)
        _positive("flow.viscosity_pa_s", flow.viscosity_pa_s)
        if not (aspect_ratio > 0.0):
            raise ValueError(f"StripSet: aspect_ratio must be > 0 (inf for 2-D), got {aspect_ratio!r}")
        if not (frequency_hz >= 0.0 and math.isfinite(frequency_hz)):
            raise ValueError(f"StripSet: frequency_hz must be finite and >= 0, got {frequency_hz!r}")
        tb = np.array(theta_bar, dtype=float)
        if tb.ndim != 0 and tb.shape != (n,):
            raise ValueError(f"StripSet: theta_bar must be a scalar or have shape ({n},), got {tb.shape}")
        for a in (c, dy, tb):
            a.setflags(write=False)
        self.chord, self.width, self.flow = c, dy, flow
        self.aspect_ratio, self.frequency_hz, self.theta_bar = float(aspect_ratio), float(frequency_hz), tb
        self.params, self.options, self.n = params, options, n
        self._K = attached.constants(c, dy, flow.speed_m_s, flow.density_kg_m3, flow.viscosity_pa_s,
                                     aspect_ratio, frequency_hz, tb, params, options)
        # the finite-wing terms: uniform (the paper's); an induced-velocity model replaces this
        self.finite_wing = UniformFiniteWing(aspect_ratio, flow.speed_m_s, params.alpha0, tb,
                                             want_w0=options.model == "mst-stall" and options.downwash == "w0")
        # the lifting line (mst-spec 10) replaces it; tiled copies share their original's
        self.lifting_line, self._copies = None, 1
        if _shared is not None:
            self.lifting_line, self._copies = _shared
        elif options.induced == "lifting-line":
            self.lifting_line = LiftingLineWing(c, dy, ((0, n),) if wings is None else wings, mirror,
                                                flow.speed_m_s, aspect_ratio, frequency_hz, tb,
                                                params.alpha0, options.lag, compiled=options.kernel == "compiled")
        self._model = MODELS[options.model]
        # aero.kernel = "compiled": MST-Stall's flow terms and section loads in one compiled loop
        # (strip_kernels; the numpy path is the reference): the kernels and the packed constants
        self._compiled = None
        kern = induced_compiled.kernels() if options.kernel == "compiled" and options.model == "mst-stall" else None
        if kern is not None:
            self._compiled = (kern,) + kern.pack_strips(self._K, c, np.broadcast_to(tb, (n,)),
                                                        self.finite_wing.terms(), params, options)
        self._memo = {}         # the held regimes' circulation weights (_lifting_line_loads)
        self._tiled = {}

    def __setattr__(self, name, value):
        if hasattr(self, "_tiled") and name != "_tiled":
            raise AttributeError(f"StripSet is immutable (tried to set {name!r})")
        object.__setattr__(self, name, value)

    def tiled(self, copies: int) -> "StripSet":
        """The same strips ``copies`` times over (kept: the coupling's aero Jacobian evaluates
        perturbed copies of all strips in one call)."""
        if copies not in self._tiled:
            tb = self.theta_bar if self.theta_bar.ndim == 0 else np.tile(self.theta_bar, copies)
            shared = None if self.lifting_line is None else (self.lifting_line, copies)
            self._tiled[copies] = StripSet(np.tile(self.chord, copies), np.tile(self.width, copies), self.flow,
                                           self.aspect_ratio, self.frequency_hz, tb, self.params, self.options,
                                           _shared=shared)
        return self._tiled[copies]

    def loads(self, kin: StripKinematics, lag_state=None, hold=None, geometry=None) -> StripLoads:
        """Loads of all strips at one instant.

        kin        StripKinematics (section frame, mst-spec 2.1) of these n strips
        lag_state  filter lag only: None (steady start, y = alpha_tot), an (n,) array (the state
                   y at this instant), or ``lag.FilterState`` (or a tuple (y, alpha_tot, dt)) of
                   the last accepted step, which is advanced exactly to this instant (implicit
                   coupling: trial states never change the committed memory)
        hold       None, or the ``switch`` of an earlier evaluation: the regimes (and blend
                   weights) are then taken from those angles instead of the current ones. The
                   implicit coupling holds them over the Newton iterations of a step: a sharp
                   switch that flips between iterates (a strip at its stall limit) would
                   otherwise keep Newton from converging; the regimes still follow the motion
                   step by step.
        geometry   :class:`~exuflap.aero.finite_wing.StripGeometry` of this instant (strip
                   positions, frames, velocities): the lifting line needs it (for a tiled set:
                   the original strips', shared by every copy); the uniform model ignores it.
        """
        n = self.n
        if kin.n != n:
            raise ValueError(f"StripSet.loads: kinematics of {kin.n} strips for a set of {n}")
        if self.lifting_line is not None:
            return self._lifting_line_loads(kin, lag_state, hold, geometry)
        if self._compiled is not None:
            return self._compiled_loads(kin, lag_state, hold)
        finite = self.finite_wing.terms(geometry)
        t = attached.flow_terms(kin, self.chord, self.theta_bar, self._K, self.params, self.options,
                                lag_state, n, finite)
        normal, chordwise, moment, regime, switch = self._model.section_loads(
            t, self._K, self.chord, self.params, self.options, hold, n)
        return StripLoads(normal_N=normal, chordwise_N=chordwise, moment_le_Nm=moment, regime=regime,
                          alpha_tot=t.alpha_tot, alpha_eff=t.alpha_eff, gamma=t.gamma, lag_y=t.lag_y,
                          switch=switch, lag_input=t.alpha_tot)

    def _lifting_line_loads(self, kin, lag_state, hold, geometry) -> StripLoads:
        """Loads with the lifting line (mst-spec 10.4-10.5). The regime tests take the
        attached-flow solution (every strip sheds its bound circulation); when a strip is not
        attached the lifting line is solved again with each strip's shed circulation (Eq. 10.7,
        10.10) for the forces. Held regimes need only that second solution: the state's own
        switch angles are then worked out when ``switch`` is first read."""
        if geometry is None:
            raise ValueError("StripSet.loads: the lifting line (aero.induced = 'lifting-line') needs "
                             "the geometry of the instant")
        n, k, K, model = self.n, self._copies, self._K, self._model
        params, options, c = self.params, self.options, self.chord
        ll = self.lifting_line
        alpha_tot, alpha_dot = attached.kinematic_angle(kin, c, K)
        cols, flat = _copy_columns(n, k)
        if isinstance(lag_state, (tuple, _FilterState)) and k > 1:
            y_n, a_n, dt = (lag_state.y, lag_state.alpha, lag_state.dt) if isinstance(lag_state, _FilterState) \
                else lag_state
            lag_state = (cols(np.asarray(y_n, dtype=float)), cols(np.asarray(a_n, dtype=float)), dt)
        elif lag_state is not None and k > 1 and not isinstance(lag_state, (tuple, _FilterState)):
            lag_state = cols(np.asarray(lag_state, dtype=float))

        def solve(weight=None, fixed=None):
            st = ll.solve(geometry, cols(alpha_tot), cols(alpha_dot), lag_state,
                          None if weight is None else cols(weight), None if fixed is None else cols(fixed))
            return st if k == 1 else type(st)(*(None if a is None else flat(a) for a in st))

        cross = None

        def terms(st):
            return attached.flow_terms(kin, c, self.theta_bar, K, params, options, None, n, _NO_FINITE, induced=st,
                                       cross=cross)

        def own_switch(st):
            return model.switch_angles(attached.switch_terms(kin, c, K, options, st), K, options)

        if hold is None:
            st = solve()
            switch = used = own_switch(st)
        else:
            st = None
            used = hold
        memo = self._memo.get("weight")
        if hold is not None and memo is not None and memo[0] is hold:
            # the same held regimes as the last call (a Newton solve's iterates): the same weights
            weight, all_attached = memo[1], memo[2]
        else:
            weight = model.circulation_weight(used, params, options)
            all_attached = bool(np.all(weight >= 1.0))
            if hold is not None:
                self._memo["weight"] = (hold, weight, all_attached)
        if all_attached:
            if st is None:
                st = solve()
                att = st
                switch = _LazySwitch(lambda: own_switch(att))
        else:
            if st is None:
                switch = _LazySwitch(lambda: own_switch(solve()))
            cross = cd_c, V_n, V_hat = attached.cross_flow(kin, c * kin.theta_dot, params, options)
            st = solve(weight, induced.shed_separated(cd_c, c, kin.V_x, V_n, V_hat))
        if self._compiled is not None:
            return self._compiled_loads(kin, None, used, st, switch)
        t = terms(st)
        normal, chordwise, moment, regime, _ = model.section_loads(t, K, c, params, options, used, n)
        return StripLoads(normal_N=normal, chordwise_N=chordwise, moment_le_Nm=moment, regime=regime,
                          alpha_tot=t.alpha_tot, alpha_eff=t.alpha_eff, gamma=t.gamma, lag_y=st.lag_y,
                          switch=switch, lag_input=st.lag_input)

    def _compiled_loads(self, kin, lag_state, hold, induced_state=None, switch=None) -> StripLoads:
        """MST-Stall's loads by the compiled loop (strip_kernels.mst_stall), the same arithmetic
        as flow_terms + section_loads. With the lifting line's ``induced_state``, its lag state
        and input, and ``switch`` (the state's own switch angles, as _lifting_line_loads works
        them out) are the loads'."""
        kern, S, P, w0_mode, swapped = self._compiled
        n = self.n
        lag_a = lag_b = _EMPTY
        dt = 0.0
        ind = _EMPTY_2D
        if induced_state is not None:
            st = induced_state
            ind = np.array([st.alpha_eff, st.vortex_shift, st.dvx, st.alpha_ind], dtype=float)
            mode = 3
        elif self.options.lag == "fixed-k":
            mode = 0
        elif lag_state is None:
            mode = 4
        elif isinstance(lag_state, (_FilterState, tuple)):
            y_n, a_n, dt = ((lag_state.y, lag_state.alpha, lag_state.dt) if isinstance(lag_state, _FilterState)
                            else lag_state)
            lag_a, lag_b = as_strip_array("lag_state", y_n, n), as_strip_array("lag_state", a_n, n)
            dt, mode = float(dt), 2
        else:
            lag_a, mode = as_strip_array("lag_state", lag_state, n), 1
        if hold is not None:
            hx, hd, has_hold = as_strip_array("hold", hold[0], n), as_strip_array("hold", hold[1], n), True
        else:
            hx = hd = _EMPTY
            has_hold = False
        out = np.empty((9, n))
        regime = np.empty(n, dtype=np.int8)
        kern.mst_stall(kin.V_x, kin.v_n_le, kin.v_n_le_dot, kin.theta_dot, kin.theta_ddot, S, P, mode, lag_a, lag_b,
                       dt, w0_mode, swapped, ind, hx, hd, has_hold, out, regime)
        if induced_state is not None:
            lag_y, lag_input = induced_state.lag_y, induced_state.lag_input
        else:
            lag_y, lag_input = (None if mode == 0 else out[8]), out[3]
        return StripLoads(normal_N=out[0], chordwise_N=out[1], moment_le_Nm=out[2], regime=regime, alpha_tot=out[3],
                          alpha_eff=out[4], gamma=out[5], lag_y=lag_y,
                          switch=(out[6], out[7]) if switch is None else switch, lag_input=lag_input)


_NO_FINITE = FiniteWingTerms(factor=1.0, w0=None)
_EMPTY = np.zeros(0)
_EMPTY_2D = np.zeros((4, 0))


def _copy_columns(n, copies):
    """Maps between a tiled set's flat arrays (copy after copy) and (strips, copies) columns."""
    if copies == 1:
        return (lambda a: a), (lambda a: a)
    m = n // copies
    return (lambda a: a.reshape(copies, m).T), (lambda a: a.T.reshape(-1))


class _LazySwitch:
    """A state's switch angles (a 2-tuple) worked out on first use: the implicit coupling holds
    regimes over a Newton solve and reads the angles of its last iterate only."""

    __slots__ = ("_make", "_value")

    def __init__(self, make):
        self._make, self._value = make, None

    def _get(self):
        if self._value is None:
            self._value = tuple(self._make())
            self._make = None
        return self._value

    def __iter__(self):
        return iter(self._get())

    def __getitem__(self, i):
        return self._get()[i]

    def __len__(self):
        return 2


def regimes_of(switch, params: AeroParams, options: AeroOptions) -> np.ndarray:
    """Regime codes (0/1/2) that the switch angles of ``StripLoads.switch`` select (sharp tests
    of Eq. 6 / 17 and Eq. 18), e.g. to check held regimes against a state's own."""
    return MODELS[options.model].regimes(switch, params, options)


def loads_to_point_forces(loads: StripLoads, chord, e_c, e_n):
    """Two statically equivalent point forces per strip (DESIGN.md): at the LE and the TE.

    N_TE = -M_LE / c, N_LE = N - N_TE; f_le = N_LE e_n - F_x e_c, f_te = N_TE e_n.
    Same resultant force and same moment about the LE as (normal, chordwise, moment_le).
    """
    c = np.asarray(chord, dtype=float)
    n_te = -loads.moment_le_Nm / c
    n_le = loads.normal_N - n_te
    e_c = np.asarray(e_c, dtype=float)
    e_n = np.asarray(e_n, dtype=float)
    f_le = n_le[:, None] * e_n - loads.chordwise_N[:, None] * e_c
    f_te = n_te[:, None] * e_n
    return f_le, f_te
