"""Exudyn time integration of the rig: ``simulate_rig(cfg, coupling) -> dict of columns``.

Builds a fresh ``SystemContainer``/``MainSystem``, the rig (:func:`exuflap.rig.stand.build_rig`),
lets the coupling adapter attach its user functions, integrates with Exudyn's implicit solver
(generalized-alpha with ``solver.spectral_radius``, or Newmark for ``solver.integrator =
'newmark'``; modified or full Newton; ``solver.relative_tolerance``; EigenSparse; one thread) at
the fixed step ``solver.step_s`` up to ``solver.cycles / motion.frequency_hz``, and records one row
per step (row 0 = the initial state at t = 0, including the initial accelerations) in a
post-step user function into preallocated arrays.

Columns (interface.md names): ``time_s, flap_angle_deg`` (right wing, tip up positive),
``crank_angle_deg`` (right crank angle psi wrapped to [0, 360), = 2 pi f t mod 360 after the ramp;
the phase 2 pi f t for the sinusoid drive), ``loadcell_vertical_N`` (+z),
``loadcell_horizontal_N`` (-x, thrust direction), ``loadcell_lateral_N`` (+y),
``inertial_vertical_N, inertial_horizontal_N`` (``-sum m a_cm`` of every moving body from its own
state -- not load cell minus aero --, projected like the load cell), ``motor_torque_Nm,
tip_deflection_m, tip_twist_deg`` (right wing), ``lift_N, thrust_N`` (0 unless the coupling
fills them) and whatever ``coupling.record(mbs, t)`` returns.
"""
from __future__ import annotations

import math
import re
import warnings

import numpy as np

from .. import diagnose, interrupts
from ..errors import SimulationError
from .stand import build_rig

BASE_COLUMNS = ("time_s", "flap_angle_deg", "crank_angle_deg", "loadcell_vertical_N", "loadcell_horizontal_N",
                "loadcell_lateral_N", "inertial_vertical_N", "inertial_horizontal_N", "motor_torque_Nm",
                "tip_deflection_m", "tip_twist_deg", "lift_N", "thrust_N")


def strip_stations(cfg, coupling=None) -> np.ndarray:
    """Mid-strip stations from the wing root (0..half_span): the coupling's, or aero.strips equal strips."""
    if coupling is not None and hasattr(coupling, "strip_stations"):
        return np.asarray(coupling.strip_stations(), float)
    w = cfg.wing
    return w.shape.strips(cfg.aero.strips, w.root_offset_m).y - w.root_offset_m


def simulation_settings(cfg, n_steps: int, end_time: float, coupling=None):
    """Exudyn SimulationSettings from ``cfg.solver`` (Exudyn 1.13 names, exudyn-notes 4)."""
    import exudyn as exu

    s = cfg.solver
    ss = exu.SimulationSettings()
    ti = ss.timeIntegration
    ti.numberOfSteps = n_steps
    ti.endTime = end_time
    ti.verboseMode = 0
    ti.generalizedAlpha.spectralRadius = s.spectral_radius
    # Newmark: the undamped average-acceleration rule (beta = 1/4, gamma = 1/2) with index-3
    # constraints lets the joint reactions (= the load cell) oscillate from step to step, and
    # index-2 constraints are not implemented for ObjectJointGeneric offsets. So 'newmark' uses
    # the dissipative Newmark family with the damping of solver.spectral_radius rho:
    # alpha = (1 - rho)/(1 + rho), gamma = 1/2 + alpha, beta = (1/2 + gamma)^2 / 4
    # (rho = 1 is the classic trapezoidal rule).
    if s.integrator == "newmark":
        al = (1.0 - s.spectral_radius) / (1.0 + s.spectral_radius)
        ti.generalizedAlpha.useNewmark = True
        ti.generalizedAlpha.newmarkGamma = 0.5 + al
        ti.generalizedAlpha.newmarkBeta = 0.25 * (1.0 + al) ** 2
    ti.generalizedAlpha.computeInitialAccelerations = True
    ti.newton.useModifiedNewton = s.newton == "modified"
    ti.newton.maxModifiedNewtonIterations = s.jacobian_iterations
    ti.newton.modifiedNewtonContractivity = s.jacobian_contractivity
    ti.newton.relativeTolerance = s.relative_tolerance
    ti.newton.absoluteTolerance = s.relative_tolerance   # a zero initial residual (no gravity, no aero) is round-off only
    ti.adaptiveStep = False
    # Exudyn computes a system mass matrix it finds constant (every body's is: the ANCF plate's,
    # rigid links on rotation-vector nodes) once and reuses it. The wings' load objects write
    # their mass matrices (Newton terms, cancelled by the same terms in their force vectors)
    # during the solve, so the matrix is recomputed at every residual: reused, the terms stopped
    # cancelling and changed the solution (the ANCF plate's mean load cell by 4 %); recomputed,
    # the ANCF default plate's run costs the same (docs/validation.md section 9).
    ti.reuseConstantMassMatrix = False
    if coupling is not None:
        # Discontinuous iterations: the paper's sub-iterations (iterative coupling, tolerance on
        # the elastic deformation) or the implicit coupling's regime check (error 0 or 1e10).
        ti.discontinuous.iterationTolerance = s.iteration_tolerance
        ti.discontinuous.maxIterations = s.max_iterations
        ti.newton.modifiedNewtonJacUpdatePerStep = jacobian_every_step(cfg, coupling)
    ss.solution.file.write = False
    ss.solution.sensors.writePeriod = end_time / n_steps
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.parallel.numberOfThreads = 1
    ss.show.statistics = False
    ss.show.computationTime = False
    return ss


def jacobian_every_step(cfg, coupling) -> bool:
    """``solver.jacobian_update``: 'every-step' or 'on-demand' as given; 'auto' is every step
    where the implicit coupling evaluates the strip loads in each residual. Those residuals are
    the Python work a fresh Jacobian saves (it carries the mechanism's current geometry, and the
    strip loads' derivatives where the coupling puts them into the wings' matrices,
    StripCoupling._update_aero_jacobian, into modified Newton): 4 cycles of the default case
    with the rigid wing took 1728 Newton iterations on demand and 784 every step (wall -29 %),
    with the beam wing 2676 and 1697 (-28 %). Wind off, or with the loads once a step
    (explicit, iterative coupling), the Jacobian costs more than the iterations it saves."""
    mode = cfg.solver.jacobian_update
    if mode != "auto":
        return mode == "every-step"
    if getattr(coupling, "aero_jacobian", False):
        return True
    return coupling is not None and cfg.solver.coupling == "implicit" and cfg.aero.model != "none"


class _Recorder:
    """Preallocated per-step rows; cheap: a handful of Exudyn output reads per step."""

    def __init__(self, rig, n_rows, coupling):
        self.rig = rig
        self.n = 0
        self.base = {k: np.zeros(n_rows) for k in BASE_COLUMNS}
        self.extra = {}
        self.n_rows = n_rows
        self.coupling = coupling
        self.wing = rig.wings[0]
        # section twist at output.stations_m (right wing) for the flexible models
        self.stations = np.asarray(rig.cfg.output.stations_m or (), float)
        if self.stations.size and self.wing.name == "rigid":
            self.stations = self.stations[:0]
        self.twist_columns = [f"station{i + 1}_twist_deg" for i in range(self.stations.size)]
        for k in self.twist_columns:
            self.base[k] = np.zeros(n_rows)

    def __call__(self, mbs, t):
        i = self.n
        if i >= self.n_rows:
            return True
        rig, b = self.rig, self.base
        lc = rig.loadcell(mbs)
        inert = -rig.momentum_rate(mbs)
        b["time_s"][i] = t
        b["flap_angle_deg"][i] = math.degrees(rig.flap_angle_rad(mbs))
        b["crank_angle_deg"][i] = math.degrees(rig.crank_angle_rad(mbs, t))
        b["loadcell_vertical_N"][i] = lc[2]
        b["loadcell_horizontal_N"][i] = -lc[0]
        b["loadcell_lateral_N"][i] = lc[1]
        b["inertial_vertical_N"][i] = inert[2]
        b["inertial_horizontal_N"][i] = -inert[0]
        b["motor_torque_Nm"][i] = rig.motor_torque_Nm(mbs)
        b["tip_deflection_m"][i] = self.wing.tip_deflection_m(mbs)
        b["tip_twist_deg"][i] = self.wing.tip_twist_deg(mbs)
        if self.twist_columns:
            for k, v in zip(self.twist_columns, self.wing.twist_deg_at(mbs, self.stations)):
                b[k][i] = v
        if self.coupling is not None:
            for k, v in self.coupling.record(mbs, t).items():
                col = b.get(k)
                if col is None:
                    col = self.extra.get(k)
                    if col is None:
                        col = self.extra[k] = np.zeros(self.n_rows)
                col[i] = v
        self.n = i + 1
        return True

    def columns(self):
        out = {k: v[:self.n].copy() for k, v in self.base.items()}
        out.update({k: v[:self.n].copy() for k, v in self.extra.items()})
        return out


def simulate_rig(cfg, coupling=None, *, add_wing=None, return_system=False, observers=(), solution_file=None,
                 view=None):
    """Integrate the rig for ``cfg`` and return ``dict[str, np.ndarray]`` (one row per step).

    ``coupling``: optional adapter with ``attach(mbs, rig, cfg)`` (called after the rig is built
    and assembled, before solving; it may register hooks with ``rig.add_pre_step`` /
    ``add_pre_newton`` / ``add_post_newton``) and ``record(mbs, t) -> dict`` (called after each
    accepted step). ``add_wing``: wing factory (default :func:`exuflap.rig.wings.add_wing`).
    ``return_system=True`` returns ``(columns, (SC, mbs, rig))`` for diagnostics and tests.
    ``observers``: objects with ``attach(mbs, rig, n_rows)``, called after the coupling's, that
    may register post-step hooks (they run after the time-series recorder: e.g.
    :class:`exuflap.recording.RigStatesRecorder`). ``solution_file``: path of Exudyn's binary
    solution file (the coordinates at every ``output.every``-th step, for its SolutionViewer).
    ``view``: an observer with ``start(SC, mbs, cfg, ss)`` and ``finish(SC)`` around the solve
    (Exudyn's renderer on the live run, :class:`exuflap.viewer.LiveView`).

    Raises :class:`~exuflap.errors.SimulationError` when Exudyn's solver fails.
    """
    import exudyn as exu

    h = cfg.solver.step_s
    end = cfg.end_time_s
    n_steps = max(1, int(math.ceil(end / h - 1e-9)))
    end = n_steps * h                      # fixed step: end on a step boundary

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    rig = build_rig(mbs, cfg, strip_stations(cfg, coupling), add_wing=add_wing)
    mbs.Assemble()
    if coupling is not None:
        coupling.attach(mbs, rig, cfg)
    rec = _Recorder(rig, n_steps + 1, coupling)

    # Exudyn 1.13.6 calls the post-step function once after the solver's initialization (t = 0,
    # initial accelerations and reactions computed) and then after every accepted step, so the
    # recorder sees row 0 = the initial state. (A pre-step function gets t = the END time of the
    # step it precedes, with the state still at the start of the step.)
    rig.add_post_step(rec)
    for ob in list(observers) + ([view] if view is not None else []):
        ob.attach(mbs, rig, n_steps + 1)       # after the recorder: they see the step it recorded
    # A SIGINT ends the time loop after the current step (exuflap.interrupts): the solve then
    # leaves as KeyboardInterrupt, not as a solver failure.
    rig.add_post_step(interrupts.keep_going)
    rig.install_user_functions(mbs)
    ss = simulation_settings(cfg, n_steps, end, coupling)
    if solution_file is not None:
        _write_solution(ss, solution_file, h * cfg.output.every)
    if view is not None:
        view.start(SC, mbs, cfg, ss)
    # exudyn.solver warns after every run that the Python user functions (the strip loads)
    # allocate memory in each step; that is by design here and only noise in a terminal or a
    # sweep log. Only that check's threshold is raised; solver failures still raise below.
    # Exudyn's console output (its "DYNAMIC SOLVER FAILED" banner on stdout) is off during the
    # solve: the failure is reported once, as the SimulationError's one line with its cause.
    import exudyn.solver as exu_solver

    threshold0 = exu_solver.solverCheckMemoryAllocationsThreshold
    exu_solver.solverCheckMemoryAllocationsThreshold = math.inf
    # numpy's floating-point warnings from the hooks (overflow in the strip loads of a diverging
    # run) are kept: a failure names the first one as what it saw, a success shows them as usual.
    console0 = exu.config.printToConsole
    exu.config.printToConsole = False
    try:
        with warnings.catch_warnings(record=True) as caught, interrupts.solver_section():
            try:
                ok = mbs.SolveDynamic(ss)
            except Exception as exc:  # exudyn raises RuntimeError / SolverError kinds
                if interrupts.requested():
                    raise
                t_fail = float(rec.base["time_s"][rec.n - 1]) if rec.n else 0.0
                said = re.sub(r"\s*\[Python file '[^']*', line \d+\]", "", " ".join(str(exc).split()))
                raise SimulationError(f"Exudyn dynamic solver failed: {said}",
                                      time_s=t_fail, cause=_failure_cause(cfg, mbs, rig, exc, caught)) from exc
    finally:
        exu_solver.solverCheckMemoryAllocationsThreshold = threshold0
        if view is not None:
            view.finish(SC)
        exu.config.printToConsole = console0
    if ok is False or rec.n < n_steps + 1:
        t_fail = float(rec.base["time_s"][rec.n - 1]) if rec.n else 0.0
        raise SimulationError("Exudyn dynamic solver did not reach the end time", time_s=t_fail,
                              cause=_failure_cause(cfg, mbs, rig, None, caught))
    for w in caught:
        warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    cols = rec.columns()
    if return_system:
        return cols, (SC, mbs, rig)
    return cols


def _write_solution(ss, path, period_s):
    """Exudyn's binary solution file: the coordinates only (what its SolutionViewer draws), at
    the output steps; the solver writes it as it goes (flushed at the end)."""
    f = ss.solution.file
    f.write = True
    f.binary = True
    f.name = str(path)
    f.writePeriod = period_s
    f.writeInitialValues = True
    for k in ("velocities", "accelerations", "algebraicCoordinates", "ODE1Velocities"):
        setattr(f.export, k, False)


_ROLE_NAMES = {"node_modal": "modal coordinates", "node_rigid": "floating frame", "node": "rigid body",
               "nodes": "beam node"}


def coordinate_names(mbs, rig) -> list:
    """``[(first ODE2 index, count, name), ...]`` of the rig's nodes: links by their names,
    wings by side and model (the stand and anything else by Exudyn's node name)."""
    named = {}
    try:
        named[int(mbs.GetObject(rig.stand_body)["nodeNumber"])] = "the stand"
    except Exception:  # noqa: BLE001 - a name only
        pass
    for link in rig.links:
        named[int(link.node)] = f"the {link.name.rstrip('+-1')} ({'right' if link.name.endswith('+1') else 'left'})"
    for w in rig.wings:
        side = "right" if w.side > 0 else "left"
        for role, item in w.items.items():
            if "node" not in role:
                continue
            for k, n in enumerate(item if isinstance(item, (list, tuple)) else [item]):
                where = f" {k}" if isinstance(item, (list, tuple)) else ""
                what = _ROLE_NAMES.get(role, role.replace("_", " "))
                named[int(n)] = f"the {side} wing's {what}{where} ({w.cfg.structure.model})"
    rows = []
    for n in range(mbs.systemData.NumberOfNodes()):
        node = mbs.GetNode(n)
        rows.append((mbs.GetNodeODE2Index(n), "Ground" in str(node.get("nodeType", "")), n,
                     named.get(n, f"node {n} ({node.get('name', '')})")))
    rows.sort()
    total = len(mbs.systemData.GetODE2Coordinates())
    out = []
    for i, (first, ground, n, name) in enumerate(rows):
        nxt = next((r[0] for r in rows[i + 1:] if not r[1]), total)
        if not ground and nxt > first:
            out.append((first, nxt - first, name))
    return out


def _failure_cause(cfg, mbs, rig, exc=None, caught=()):
    """What the program can see about a failed solve (exuflap.diagnose)."""
    seen = []
    try:
        blew = diagnose.blown_up(mbs.systemData.GetODE2Coordinates(), coordinate_names(mbs, rig))
        if blew:
            seen.append(blew)
    except Exception:  # noqa: BLE001 - a diagnosis must never hide the failure itself
        pass
    fp = [w for w in caught if issubclass(w.category, RuntimeWarning)]
    if fp:
        w = fp[0]
        where = "/".join(str(w.filename).replace("\\", "/").split("/")[-2:])
        seen.append(f"non-finite values in the Python hooks first at {where}:{w.lineno} ({w.message})")
    return diagnose.likely_cause(cfg, "" if exc is None else str(exc), "; ".join(seen) or None)


def solve_static(mbs, *, load_steps: int = 1, relative_tolerance: float = 1e-6,
                 absolute_tolerance: float = 1e-10, sparse: bool = False) -> None:
    """Exudyn's static solve of an assembled system, without console output or solution file
    (static checks of the wing models; ``sparse``: Eigen's sparse solver for large plates)."""
    import exudyn as exu

    from .wings.base import quiet_exudyn

    ss = exu.SimulationSettings()
    ss.solution.file.write = False
    ss.staticSolver.newton.relativeTolerance = relative_tolerance
    ss.staticSolver.newton.absoluteTolerance = absolute_tolerance
    ss.staticSolver.numberOfLoadSteps = load_steps
    if sparse:
        ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    with quiet_exudyn():
        mbs.SolveStatic(ss)
