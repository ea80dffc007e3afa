"""The one adapter between the Exudyn rig and the strip aerodynamics kernel.

Per evaluation: every wing's current section states (leading-edge point velocity and
acceleration, deformed section axes, pitch rate and acceleration) -> strip kinematics
(mst-spec 2.1) -> one vectorized kernel call over all strips of both wings -> normal and
chordwise forces and the LE moment -> two point forces per strip (LE, TE) applied on the wing.

``solver.coupling`` (interface.md):
- ``implicit``: loads evaluated at every Newton residual of the generalized-alpha / Newmark step
  (``PreNewtonResidual``), so the step converges with the loads. Exudyn computes no load
  Jacobians; for wing models that declare the ``"modal_aero_jacobian"`` capability (ffrf, spar)
  the adapter adds the loads' modal mass and damping derivatives to Newton's matrix
  (``_update_aero_jacobian``), other wings converge without. MST-Stall's regimes are held
  through a Newton solve and checked at its solution (a re-solve when they differ, at most
  ``solver.max_iterations`` solves; with 1, taken once from the second Newton iterate instead).
- ``explicit``: once per step from the state at the start of the step (a lag of one step).
- ``iterative``: the paper's scheme (Sec. 3.1): loads held fixed during a Newton solve, then
  recomputed from the converged state, and the step repeated (Exudyn's discontinuous iterations)
  until the change of the total elastic deformation is below ``solver.iteration_tolerance``.

The filter-lag states (mst-spec 5) advance with accepted steps only: trial evaluations inside a
step use the state of the last accepted step.
"""
from __future__ import annotations

import numpy as np

from .aero import induced_compiled, kinematics, strips
from .aero.finite_wing import StripGeometry
from .aero.lag import FilterState
from .aero.sections import sections_from_rows
from .aero.stations import per_span, station_matrix
from .aero_config import aero_inputs_from_config, strip_set_from_config
from .rig.wings import section_states
from .rig.wings.base import LOCAL_MODES, MODAL_AERO_JACOBIAN

# Newton iteration after which the implicit coupling takes the strips' regimes from the iterate
# when no re-solve is allowed (solver.max_iterations = 1): on the spar wing the first correction
# removes > 99 % of the predictor's residual, the second iterate is within ~1e-3 of the solution
REGIME_UPDATE_ITERATION = 2


class StripCoupling:
    """Strip loads on the rig's wings; created by :func:`exuflap.simulate.simulate_columns`."""

    def __init__(self, cfg, *, aero_jacobian=True, predict_regimes=True):
        """``aero_jacobian``: implicit coupling on wings with the ``"modal_aero_jacobian"``
        capability (ffrf) puts the strip loads' modal derivatives into Newton's matrix (:meth:`_update_aero_jacobian`; the solution is
        unchanged, Newton converges faster); ``predict_regimes``: the first Newton solve of a
        step holds the regimes extrapolated from the last three accepted steps (else those of
        Exudyn's predictor state). Both change only the iterations, not the equations."""
        self.cfg = cfg
        self.use_aero_jacobian = bool(aero_jacobian)
        self.params, self.options = aero_inputs_from_config(cfg)
        w = cfg.wing
        # the planform's strips: mean chord per strip (exuflap.planform); the wing models read
        # each strip's leading edge from the same planform at these stations
        layout = w.shape.strips(cfg.aero.strips, w.root_offset_m)
        self.strip_y, self.width, self.chord1 = layout.y, layout.width, layout.chord
        stations = list(cfg.output.stations_m or ())
        self.station_columns = [f"station{i + 1}_normal_N_per_m" for i in range(len(stations))]
        # section normal force per unit span at the stations (right wing = the first wing)
        self._stations_W = station_matrix(self.strip_stations(), stations) if stations else None
        self.air_velocity = np.array([cfg.flow.speed_m_s, 0.0, 0.0])
        self.strip_set = None   # the kernel's input object, built in attach (all strips of all wings)
        self.wings = []
        self._last = None
        self._lag = None        # FilterState (y, lag input) of the last accepted step
        self._t_accepted = 0.0
        self._el_prev = None
        self._el_ref = None
        self._hold = None
        self._sw_hist = []   # switch angles of the last three accepted steps, oldest first
        self._groups = None  # (mode reach, mode groups) of the grouped load derivatives
        self.predict_regimes = bool(predict_regimes)
        # aero.kernel = "compiled": the load derivatives' section states in the compiled loop too
        self._kernels = induced_compiled.kernels() if self.options.kernel == "compiled" else None

    # -- set-up ---------------------------------------------------------------------------
    def strip_stations(self):
        """Span stations (from the wing root frame) at which the wing model reads and loads."""
        return self.strip_y - self.cfg.wing.root_offset_m

    def attach(self, mbs, rig, cfg=None):
        self.wings = list(rig.wings)
        nw = len(self.wings)
        self.chord = np.tile(np.asarray(self.chord1, float), nw)
        self.widths = np.tile(np.asarray(self.width, float), nw)
        self.slices = [slice(i * len(self.width), (i + 1) * len(self.width)) for i in range(nw)]
        # the lifting line's wings are the wings' strips, root to tip; the half rig's wing has
        # its mirror image (mst-spec 10.2)
        self.strip_set = strip_set_from_config(self.cfg, self.chord, self.widths,
                                               wings=tuple((s.start, s.stop) for s in self.slices),
                                               mirror=nw == 1)
        self.induced = self.strip_set.lifting_line is not None
        self._n_post = -1
        self._checked = False
        self._groups = None
        # Half rig: one wing stands for two (mirror symmetry) in lift and thrust.
        self.mirror_factor = 2.0 if nw == 1 else 1.0
        mode = self.cfg.solver.coupling
        if mode == "implicit":
            rig.add_pre_newton(self._pre_newton_implicit)
            rig.add_post_newton(self._post_newton_implicit)
        elif mode == "explicit":
            rig.add_pre_step(self._pre_step)
        else:
            rig.add_pre_step(self._pre_step)
            rig.add_post_newton(self._post_newton_iterative)
        self.aero_jacobian = (self.use_aero_jacobian and mode == "implicit" and nw > 0
                              and all(MODAL_AERO_JACOBIAN in w.capabilities for w in self.wings))
        # refreshed every 1/12 flap cycle (5 steps at the default 1/256 s, 21 at 1 ms): the
        # derivatives follow the motion slowly, and each refresh costs a few residual
        # evaluations (1/25 cycle gave 1 % fewer Newton iterations on the default case and the
        # same on the spar wing, at 5 % more time a cycle: docs/validation.md section 4)
        self.aero_jacobian_every = max(1, int(round(self.cfg.period_s / 12.0 / self.cfg.solver.step_s)))
        if self.aero_jacobian:
            rig.add_post_step(self._update_aero_jacobian)
        # Loads at t = 0: steady start of the filter (y = alpha_tot) and the solver's first guess.
        self._lag = None
        if mode == "iterative":   # the undeformed reference of the elastic-deformation measure
            self._el_ref = self._section_points_in_root(mbs)
        self.evaluate(mbs, 0.0)
        self.commit(0.0)

    # -- kernel evaluation ----------------------------------------------------------------
    def _state(self, mbs):
        # all strips of all wings in one SectionState (batched models in one vectorized pass)
        return section_states(self.wings, mbs)

    def evaluate(self, mbs, t, hold=None):
        """Evaluate all strips from the current (trial) state and apply the loads.

        ``hold``: regime-test angles of an earlier evaluation to keep the strips' regimes.
        """
        st = self._state(mbs)
        e_c, e_n = st.e_c, st.e_n
        # The section states are checked on the first evaluation (attach, t = 0); the residual
        # loop then skips those checks (same arrays, same shapes every call).
        check = not self._checked
        kin = kinematics.section_kinematics(
            self.air_velocity, st.v_le, st.a_le, e_c, e_n, st.theta_dot, st.theta_ddot, validate=check)
        lag_state = None
        if self.options.lag == "filter" and self._lag is not None:
            lag_state = FilterState(self._lag.y, self._lag.alpha, t - self._t_accepted)
        geometry = None
        if self.induced:    # the lifting line's horseshoes on this iterate's strips (mst-spec 10.2)
            geometry = StripGeometry.from_edges(st.p_le, st.v_le, st.p_te, st.v_te, e_c, e_n)
        loads = self.strip_set.loads(kin, lag_state=lag_state, hold=hold, geometry=geometry)
        self._checked = True
        f_le, f_te = strips.loads_to_point_forces(loads, self.chord, e_c, e_n)
        for w, s in zip(self.wings, self.slices):
            # the state these loads come from was read above, on this same iterate
            w.apply_strip_loads(mbs, f_le[s], f_te[s], same_iterate=True)
        total = (f_le + f_te).sum(axis=0) * self.mirror_factor
        self._last = (loads, total, t)
        self._last_state = st
        return loads

    def strip_snapshot(self):
        """``(SectionState, StripLoads)`` of the last evaluation, all strips in wing order: at
        an accepted step, the state and loads that step carries (exuflap.recording stores them)."""
        return self._last_state, self._last[0]

    # -- user functions -------------------------------------------------------------------
    def _pre_newton_implicit(self, mbs, t, newton_it, discontinuous_it):
        # Each strip's regime is held through a Newton solve: a strip whose angle sits at a
        # stall limit would otherwise flip regime between iterates, and Newton would not
        # converge (the load is discontinuous there). The first solve of a step takes regimes
        # extrapolated from the last accepted steps (or, without two of those, the predictor
        # state's); _post_newton_implicit checks them at the solution.
        # With solver.max_iterations = 1 there is no re-solve: the regimes are instead taken
        # once inside the solve, from the iterate after REGIME_UPDATE_ITERATION Newton
        # iterations (near the solution, so the step carries the regimes of a state within
        # Newton's last corrections of its own), and held to convergence.
        if (newton_it == 0 and discontinuous_it == 0) or self._hold is None:
            pred = self._predicted_switch() if self.predict_regimes else None
            if pred is None:
                self._hold = self.evaluate(mbs, t).switch
            else:
                self._hold = pred
                self.evaluate(mbs, t, hold=pred)
        elif newton_it == REGIME_UPDATE_ITERATION and self.cfg.solver.max_iterations == 1:
            self._hold = self.evaluate(mbs, t).switch
        else:
            self.evaluate(mbs, t, hold=self._hold)

    def _post_newton_implicit(self, mbs, t):
        # Regimes at the converged state: if any strip's differs from the held one, the step is
        # solved again with the new regimes (Exudyn's discontinuous iteration, at most
        # solver.max_iterations times), so the accepted step's loads are those of its own state.
        # The last residual of a converged Newton solve is evaluated at the solution, so its
        # loads carry the solution's own switch angles: no extra evaluation needed.
        # The re-solve's first residual calls _pre_newton_implicit (newton_it 0, discontinuous_it
        # > 0), which applies the loads of the new regimes: nothing to evaluate here.
        loads = self._last[0]
        if self.cfg.solver.max_iterations == 1:     # no re-solve (the regimes came from the iterate)
            return [0.0, -1.0]
        if np.array_equal(strips.regimes_of(loads.switch, self.params, self.options), loads.regime):
            return [0.0, -1.0]
        self._hold = loads.switch
        return [1.0e10, -1.0]

    def _pre_step(self, mbs, t):
        # Exudyn passes the END time of the coming step while the state is still the last
        # accepted one: explicit loads are those of the step's start, applied over the step.
        self.evaluate(mbs, t)
        self._el_prev = None
        return True

    def _post_newton_iterative(self, mbs, t):
        self.evaluate(mbs, t)
        el = self._section_points_in_root(mbs) - self._el_ref
        prev, self._el_prev = self._el_prev, el
        if prev is None:
            return [1.0e10, -1.0]   # always one re-solve with the loads of the converged state
        # Relative change of the total elastic deformation (paper Sec. 3.1); the floor keeps a
        # rigid wing (no deformation) from dividing by zero.
        scale = max(np.linalg.norm(el), 1e-9 * self.cfg.wing.half_span_m)
        return [float(np.linalg.norm(el - prev) / scale), -1.0]

    def _section_points_in_root(self, mbs):
        """LE and TE points of every strip in its wing's root frame: rigid motion removed."""
        out = []
        for w in self.wings:
            st = w.section_state(mbs)
            p_r, R_r = w.root_frame(mbs)
            out.append((np.concatenate([st.p_le, st.p_te]) - p_r) @ R_r)
        return np.concatenate(out).ravel()

    def _predicted_switch(self):
        # Regimes for the first Newton solve of a step from the switch angles of the last
        # accepted steps, extrapolated to the new step (fixed step size; quadratic through the
        # last three, linear through two): closer to the converged state than Exudyn's
        # predictor state, so fewer steps need the re-solve of _post_newton_implicit (0.33 ->
        # 0.29 per step at the default numerics against linear). Only the first guess
        # changes; the accepted step still carries the regimes of its own converged state.
        h = self._sw_hist
        if len(h) < 2:
            return None
        if len(h) == 2:
            return tuple(None if c is None else 2.0 * c - p for p, c in zip(*h))
        return tuple(None if c is None else 3.0 * (c - p) + pp for pp, p, c in zip(*h))

    def _update_aero_jacobian(self, mbs, t):
        # Finite-difference derivatives of every wing's modal strip-load forces with respect to
        # its modal accelerations and velocities, at the accepted state with its regimes held,
        # for Newton's iteration matrix of the next step (WingModel capability
        # "modal_aero_jacobian": strip_rows, mode_row_changes, modal_forces, set_aero_matrices). One
        # kernel call: copy k of all strips has the modes of group k of every wing perturbed.
        self._n_post += 1
        if self._n_post % self.aero_jacobian_every:
            return True
        loads0 = self._last[0]
        wings = self.wings
        X = [w.strip_rows(mbs) for w in wings]
        nm = wings[0].n_modes
        dq = 1e-3
        # (the aerodynamic stiffness, d/dq, was tried and made no difference)
        d_vel, d_acc = zip(*(w.mode_row_changes(dq) for w in wings))
        # Wings whose modes move only nearby strips ("local_modes"; the strip loads are local
        # without the lifting line): modes that reach no common modal force share a copy
        # (grouped differences, the same derivatives from fewer copies); else one mode a copy.
        local = not self.induced and all(LOCAL_MODES in w.capabilities for w in wings)
        if local:
            if self._groups is None:     # the wings' hat layout: fixed for the run
                reach = wings[0].mode_reach()
                self._groups = (reach, mode_groups(reach))
            reach, groups = self._groups
        else:
            groups = [[j] for j in range(nm)]
        rows = list(X)
        for d in (d_acc, d_vel):
            if local:
                for g in groups:
                    rows.extend(Xw + dw[g].sum(axis=0) for Xw, dw in zip(X, d))
            else:       # one mode a copy: all copies of a wing in one addition
                moved = [Xw[None] + dw for Xw, dw in zip(X, d)]
                rows.extend(m[j] for j in range(nm) for m in moved)
        ng = len(groups)
        ncp = 1 + 2 * ng
        sides = [w.side for w in wings] * ncp
        st = sections_from_rows(rows, sides, compiled=self._kernels)
        kin = kinematics.section_kinematics(self.air_velocity, st.v_le, st.a_le, st.e_c, st.e_n,
                                            st.theta_dot, st.theta_ddot, validate=False)
        hold = tuple(None if h is None else np.tile(h, ncp) for h in loads0.switch)
        lag_state = None
        if self.options.lag == "filter" and self._lag is not None:
            lag_state = FilterState(np.tile(self._lag.y, ncp), np.tile(self._lag.alpha, ncp), t - self._t_accepted)
        copies = self.strip_set.tiled(ncp)     # the same strips ncp times (built once per count)
        geometry = None
        if self.induced:
            # every copy's lifting line on the accepted state's horseshoes (the copies move it
            # only through velocities; Newton's matrix, not the residual, mst-spec 10.8)
            m = len(self.chord)
            geometry = StripGeometry.from_edges(st.p_le[:m], st.v_le[:m], st.p_te[:m], st.v_te[:m],
                                                st.e_c[:m], st.e_n[:m])
        loads = copies.loads(kin, lag_state=lag_state, hold=hold, geometry=geometry)
        f_le, f_te = strips.loads_to_point_forces(loads, copies.chord, st.e_c, st.e_n)
        n = len(self.width)
        nw = len(wings)
        f_le = f_le.reshape(ncp, nw, n, 3)
        f_te = f_te.reshape(ncp, nw, n, 3)
        group_of = np.empty(nm, int)
        for k, g in enumerate(groups):
            group_of[g] = k
        for i, w in enumerate(wings):
            Q = w.modal_forces(f_le[:, i], f_te[:, i])         # all copies at once
            # column j: the change of the copy that moved mode j, where mode j reaches
            M = -(Q[1:1 + ng] - Q[0]).T[:, group_of] / dq
            D = -(Q[1 + ng:] - Q[0]).T[:, group_of] / dq
            if local:
                M, D = M * reach, D * reach
            w.set_aero_matrices(M, D)
        return True

    # -- per accepted step ----------------------------------------------------------------
    def commit(self, t):
        """Advance the filter states to the accepted step at time ``t``."""
        loads, _, t_eval = self._last
        self._sw_hist = (self._sw_hist + [loads.switch])[-3:]
        if self.options.lag == "filter":
            self._lag = FilterState(np.array(loads.lag_y), np.array(loads.lag_input), 0.0)
        # Explicit coupling evaluates at the start of a step: the memory belongs to that time.
        self._t_accepted = t_eval

    def record(self, mbs, t) -> dict:
        """Per-step values after an accepted step (called by the rig's recorder)."""
        self.commit(t)
        loads, total, _ = self._last
        regime = np.asarray(loads.regime)
        q_s = self.cfg.dynamic_pressure_pa * self.cfg.wing.area_m2
        out = {
            "lift_N": float(total[2]),
            "thrust_N": float(-total[0]),
            "CL": float(total[2] / q_s),
            "CT": float(-total[0] / q_s),
            "attached_fraction": float(np.mean(regime == 0)),
            "dynamic_stall_fraction": float(np.mean(regime == 1)),
            "separated_fraction": float(np.mean(regime == 2)),
        }
        if self._stations_W is not None:
            n = len(self.width)
            q = self._stations_W @ per_span(loads.normal_N[:n], self.width)
            out.update(zip(self.station_columns, map(float, q)))
        return out


def mode_groups(reach) -> list:
    """Modes that may be perturbed in one copy: greedy colouring of the modes such that no two
    modes of a group reach a common modal force (``reach[i, j]``: force i depends on mode j)."""
    reach = np.asarray(reach, bool)
    clash = (reach.T.astype(int) @ reach.astype(int)) > 0
    colour = np.full(reach.shape[1], -1)
    for j in range(reach.shape[1]):
        used = set(colour[clash[j] & (colour >= 0)].tolist())
        colour[j] = next(c for c in range(reach.shape[1]) if c not in used)
    return [np.flatnonzero(colour == c) for c in range(colour.max() + 1)]
