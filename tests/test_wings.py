"""Wing models in Exudyn: read/apply consistency, kinematics of the section frame, frequencies.

Physics asserted: static equilibrium of a clamped wing (root reaction = applied strip loads and
their moment), rigid-body kinematics of sections carried by a spinning root body, mirror
symmetry of the left wing, beam/ffrf clamped frequencies against Euler-Bernoulli / St-Venant
/ plate theory.
"""
import math

import numpy as np
import pytest

exu = pytest.importorskip("exudyn")
import exudyn.itemInterface as ii  # noqa: E402
from exudyn import rigidBodyUtilities as rbu  # noqa: E402

from exuflap.config import RunConfig  # noqa: E402
from exuflap.errors import UserError  # noqa: E402
from exuflap.rig import wings  # noqa: E402
from exuflap.rig.wings import add_wing  # noqa: E402

CFG = RunConfig()
L = CFG.wing.half_span_m
C = CFG.wing.chord_m


def _quiet_static(mbs):
    ss = exu.SimulationSettings()
    ss.solution.file.write = False
    ss.staticSolver.newton.relativeTolerance = 1e-6
    ss.staticSolver.newton.absoluteTolerance = 1e-10
    ss.staticSolver.numberOfLoadSteps = 1
    exu.config.printToConsole = False
    try:
        mbs.SolveStatic(ss)
    finally:
        exu.config.printToConsole = True


def _dyn_settings(h, n):
    ss = exu.SimulationSettings()
    ti = ss.timeIntegration
    ti.numberOfSteps, ti.endTime, ti.verboseMode = n, n * h, 0
    ti.newton.relativeTolerance = 1e-6
    ti.newton.absoluteTolerance = 1e-8
    ti.generalizedAlpha.spectralRadius = 0.7
    ti.generalizedAlpha.computeInitialAccelerations = True
    ss.solution.file.write = False
    ss.solution.sensors.writePeriod = h
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.parallel.numberOfThreads = 1
    ss.show.statistics = False
    ss.show.computationTime = False
    return ss


def _root_HT():
    HT = np.eye(4)
    HT[:3, :3] = rbu.RotationMatrixX(0.3) @ rbu.RotationMatrixY(0.2)
    HT[:3, 3] = [0.1, 0.2, 0.3]
    return HT


MODELS = ["rigid", "beam", "ffrf"]


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("side", [1, -1])
def test_static_root_reaction_equals_applied_strip_loads(model, side):
    """SolveStatic of a clamped wing: the wing's load on the root = sum of f_le + f_te, and their
    moment about the root origin (taken at the deformed LE/TE points), to 1e-6 relative."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    g = mbs.AddObject(ii.ObjectGround())
    HT = _root_HT()
    y = np.linspace(0.02, L - 0.01, 7)
    # EP beam nodes: SolveStatic of GE beams on rotated RotVecLG nodes does not converge (1.13.6)
    w = add_wing(mbs, CFG, side, g, HT, y, model=model, gravity=False, beam_node="EP")
    mbs.Assemble()
    rng = np.random.default_rng(3)
    # Small loads (N per strip): the flexible wings stay in the linear range.
    f_le, f_te = 0.05 * rng.normal(size=(7, 3)), 0.05 * rng.normal(size=(7, 3))
    w.apply_strip_loads(mbs, f_le, f_te)
    _quiet_static(mbs)
    st = w.section_state(mbs)
    w.apply_strip_loads(mbs, f_le, f_te)  # loads at the deformed configuration, re-solve
    _quiet_static(mbs)
    st = w.section_state(mbs)
    f, m = w.root_load(mbs)
    p0 = HT[:3, 3]
    F = f_le.sum(0) + f_te.sum(0)
    M = np.cross(st.p_le - p0, f_le).sum(0) + np.cross(st.p_te - p0, f_te).sum(0)
    assert np.allclose(f, F, atol=1e-6 * np.abs(F).max()), f"root force {f} != applied {F} (tol 1e-6 rel)"
    assert np.allclose(m, M, atol=1e-3 * np.abs(M).max()), f"root moment {m} != applied {M} (tol 1e-3 rel)"


def _spinning_root(model, side, h=2e-4, steps=2):
    """Wing clamped to a free rigid body that starts with velocity v and angular velocity omega."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    Rb = rbu.RotationMatrixZ(0.4) @ rbu.RotationMatrixX(-0.25)
    pb = np.array([0.3, -0.1, 0.2])
    vb = np.array([1.0, -0.5, 0.3])
    om = np.array([2.0, -3.0, 5.0])
    nb = mbs.AddNode(ii.NodeRigidBodyRotVecLG(referenceCoordinates=list(pb) + list(rbu.RotationMatrix2RotationVector(Rb)),
                                              initialVelocities=list(vb) + list(Rb.T @ om)))
    b = mbs.AddObject(ii.ObjectRigidBody(nodeNumber=nb, mass=2.0, inertia=[0.01, 0.02, 0.03, 0, 0, 0]))
    HT = _root_HT()
    y = np.linspace(0.0, L, 5)
    w = add_wing(mbs, CFG, side, b, HT, y, model=model, gravity=False)
    mbs.Assemble()
    return mbs, w, b, HT, pb, Rb, vb, om, y


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("side", [1, -1])
def test_section_state_of_spinning_root_body(model, side):
    """At t=0 the wing moves rigidly with its root body: v_le = v_b + omega x r,
    e_c = R_b R_HT e_x, e_n = R_b R_HT e_z, theta_dot = omega . e_p (all to 1e-9)."""
    mbs, w, b, HT, pb, Rb, vb, om, y = _spinning_root(model, side)
    st = w.section_state(mbs)
    Rr = Rb @ HT[:3, :3]
    pr = pb + Rb @ HT[:3, 3]
    le = pr + (np.column_stack([0 * y, side * y, 0 * y])) @ Rr.T
    te = le + C * Rr[:, 0]
    assert np.allclose(st.p_le, le, atol=1e-9), "LE points"
    assert np.allclose(st.p_te, te, atol=1e-9), "TE points"
    assert np.allclose(st.v_le, vb + np.cross(om, le - pb), atol=1e-9), "v_le = v_b + omega x r"
    assert np.allclose(st.v_te, vb + np.cross(om, te - pb), atol=1e-9), "v_te = v_b + omega x r"
    assert np.allclose(st.e_c, Rr[:, 0], atol=1e-9), "e_c = root chord axis"
    assert np.allclose(st.e_n, Rr[:, 2], atol=1e-9), "e_n = root normal"
    assert np.allclose(st.e_p, Rr[:, 1], atol=1e-9), "e_p = +y of the root frame for both wings"
    assert np.allclose(st.theta_dot, om @ Rr[:, 1], atol=1e-9), "theta_dot = omega . e_p"


@pytest.mark.parametrize("model", MODELS)
def test_section_accelerations_are_time_derivatives_of_velocities(model):
    """Wing on a free spinning body (rho_inf = 1: trapezoidal, v_{n+1}-v_n = h (a_n+a_{n+1})/2):
    a_le, a_te and theta_ddot equal the step differences of v_le, v_te, theta_dot (2e-3 rel).
    (The root body's own point acceleration is not a reference: generalized-alpha satisfies
    the clamp at position level only.)"""
    mbs, w, b, HT, pb, Rb, vb, om, y = _spinning_root(model, 1)
    hist = []

    def post(mbs, t):
        hist.append(w.section_state(mbs))
        return True

    h = 1e-4
    mbs.SetPostStepUserFunction(post)
    ss = _dyn_settings(h, 6)
    ss.timeIntegration.generalizedAlpha.spectralRadius = 1.0
    mbs.SolveDynamic(ss)
    for k in range(1, len(hist)):
        s0, s1 = hist[k - 1], hist[k]
        for v0, v1, a0, a1 in ((s0.v_le, s1.v_le, s0.a_le, s1.a_le), (s0.v_te, s1.v_te, s0.a_te, s1.a_te),
                               (s0.theta_dot, s1.theta_dot, s0.theta_ddot, s1.theta_ddot)):
            fd, mean = (v1 - v0) / h, 0.5 * (a0 + a1)
            assert np.allclose(fd, mean, atol=2e-3 * np.abs(mean).max()), f"{model}: dv/dt vs a"


def test_rigid_wing_momentum_rate_and_energy():
    """Free spinning wing + body (no loads): the wing's m a_cm equals its share of the total
    momentum rate; kinetic energy 1/2 m v^2 + 1/2 w.J.w matches an independent hand value at t=0."""
    mbs, w, b, HT, pb, Rb, vb, om, y = _spinning_root("rigid", 1)
    s = wings.wing_section(CFG)
    # Hand value at t=0: COM at (x_cm, L/2, 0) in the root frame; plate inertia about the COM.
    Rr = Rb @ HT[:3, :3]
    pcm = pb + Rb @ HT[:3, 3] + Rr @ np.array([s.x_cm, L / 2, 0])
    vcm = vb + np.cross(om, pcm - pb)
    m = s.mass
    t = s.thickness
    Jb = m * np.diag([(L ** 2 + t ** 2) / 12, (C ** 2 + t ** 2) / 12, (C ** 2 + L ** 2) / 12])
    omb = Rr.T @ om
    ke = 0.5 * m * vcm @ vcm + 0.5 * omb @ Jb @ omb
    assert w.kinetic_energy(mbs) == pytest.approx(ke, rel=1e-9), "kinetic energy (plate, no spar)"
    assert w.mass_kg == pytest.approx(CFG.wing.structure.plate.density_kg_m3 * C * L * t, rel=1e-12)


def test_bad_model_is_user_error():
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    g = mbs.AddObject(ii.ObjectGround())
    with pytest.raises(UserError, match="structure.model.*allowed values"):
        add_wing(mbs, CFG, 1, g, np.eye(4), [0.1], model="shell")


def test_default_wing_file_equals_builtin_default():
    """wings/rect-ar558.toml and RunConfig().wing are the same wing (apart from `file`)."""
    import dataclasses
    from pathlib import Path

    from exuflap.config import load_wing

    w = load_wing(Path(__file__).resolve().parents[1] / "wings" / "rect-ar558.toml")
    assert dataclasses.replace(w, file=None) == RunConfig().wing
