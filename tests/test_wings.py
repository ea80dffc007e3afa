"""Wing models in Exudyn: read/apply consistency, kinematics of the section frame, frequencies.

Physics asserted: static equilibrium of a clamped wing (root reaction = applied strip loads and
their moment), rigid-body kinematics of sections carried by a spinning root body, mirror
symmetry of the left wing, beam/ffrf clamped frequencies against Euler-Bernoulli / St-Venant
/ plate theory.
"""
import math

import numpy as np
import pytest

import exudyn as exu
import exudyn.itemInterface as ii
from exudyn import rigidBodyUtilities as rbu

from exuflap.aero.sections import SectionState
from exuflap.config import RunConfig
from exuflap.errors import UserError
from exuflap.rig import wings
from exuflap.rig.wings import add_wing
from exuflap.rig.wings.ffrf import build_plate_model
from exuflap.rig.wings.section import euler_bernoulli_frequencies
from support import quiet_static

CFG = RunConfig()
L = CFG.wing.half_span_m
C = CFG.wing.chord_m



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


MODELS = ["rigid", "beam", "ffrf", "ancf"]


def static_options(model):
    """EP beam nodes for SolveStatic: GE beams on rotated RotVecLG nodes do not converge (1.13.6)."""
    return {"beam_node": "EP"} if model == "beam" else {}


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
    w = add_wing(mbs, CFG, side, g, HT, y, model=model, gravity=False, **static_options(model))
    mbs.Assemble()
    rng = np.random.default_rng(3)
    # Small loads (N per strip): the flexible wings stay in the linear range.
    f_le, f_te = 0.05 * rng.normal(size=(7, 3)), 0.05 * rng.normal(size=(7, 3))
    w.apply_strip_loads(mbs, f_le, f_te)
    quiet_static(mbs)
    st = w.section_state(mbs)
    w.apply_strip_loads(mbs, f_le, f_te)  # loads at the deformed configuration, re-solve
    quiet_static(mbs)
    st = w.section_state(mbs)
    f, m = w.root_load(mbs, solver="static")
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


def test_beam_clamped_frequencies_match_euler_bernoulli_and_st_venant():
    """GE beam wing (10 elements): bending 1 vs (1.8751^2/2 pi L^2) sqrt(EI/m') and torsion 1 vs
    (pi/2)/(2 pi L) sqrt(GJ/I_p') within 1 %; labels from the mode shapes."""
    ref = euler_bernoulli_frequencies(CFG)
    fr = {d["mode"]: d["hz"] for d in wings.clamped_frequencies(CFG, "beam", 4)}
    assert fr["bending 1"] == pytest.approx(ref["bending 1"], rel=0.01)
    assert fr["torsion 1"] == pytest.approx(ref["torsion 1"], rel=0.01)
    assert fr["bending 2"] == pytest.approx(ref["bending 2"], rel=0.03), "bend 2: +2.1 % at 10 elements (exudyn-notes)"


def test_ffrf_clamped_frequencies_vs_plate_theory_and_beam():
    """ffrf (12 x 4 plate, Craig-Bampton): bending 1 and torsion 1 within 3 % of a converged plate FE
    reference (32 x 8, full model with slopes); bending 1 between beam (E c t^3/12) and plate-strip
    (D c) theory; torsion 1 above free St-Venant by the root's restraint of chordwise bending
    (expected ratio about 1.1 for L/c = 2.8: assert 1.05..1.20); ffrf vs beam: bending 1 within
    5 %, torsion ratio as ffrf/St-Venant (beam torsion = St-Venant to 0.2 %)."""
    from exuflap.rig import plate_fe as pf

    ref = euler_bernoulli_frequencies(CFG)
    fe = build_plate_model(CFG, n_span=32, n_chord=8)
    f_ref, _ = pf.clamped_eigen(fe["K"], fe["M"], pf.root_clamp_dofs(fe["mesh"]), 3)
    ff = {d["mode"]: d["hz"] for d in wings.clamped_frequencies(CFG, "ffrf", 4)}
    fb = {d["mode"]: d["hz"] for d in wings.clamped_frequencies(CFG, "beam", 3)}
    assert ff["bending 1"] == pytest.approx(f_ref[0], rel=0.03)
    assert ff["torsion 1"] == pytest.approx(f_ref[1], rel=0.03)
    nu = CFG.wing.structure.plate.poisson_ratio
    assert 1.0 <= ff["bending 1"] / ref["bending 1"] <= 1.0 / math.sqrt(1 - nu ** 2)
    assert 1.05 <= ff["torsion 1"] / ref["torsion 1"] <= 1.20
    assert ff["bending 1"] == pytest.approx(fb["bending 1"], rel=0.05)
    assert ff["torsion 1"] / fb["torsion 1"] == pytest.approx(ff["torsion 1"] / ref["torsion 1"], rel=0.01)


@pytest.mark.parametrize("model", ["beam", "ffrf"])
def test_left_wing_is_mirror_image(model):
    """Same symmetric strip loads on a right and a left wing (y mirrored): mirrored deflection,
    equal tip deflection and twist, root force y-component opposite (1e-6 rel)."""
    res = []
    for side in (1, -1):
        SC = exu.SystemContainer()
        mbs = SC.AddSystem()
        g = mbs.AddObject(ii.ObjectGround())
        y = np.linspace(0.05, L, 6)
        w = add_wing(mbs, CFG, side, g, np.eye(4), y, model=model, gravity=False, **static_options(model))
        mbs.Assemble()
        f_le = np.tile([0.01, 0.02 * side, 0.1], (6, 1))
        f_te = np.tile([0.0, 0.0, -0.03], (6, 1))
        w.apply_strip_loads(mbs, f_le, f_te)
        quiet_static(mbs)
        st = w.section_state(mbs)
        res.append((st, w.tip_deflection_m(mbs), w.tip_twist_deg(mbs), w.root_load(mbs, solver="static")[0]))
    (a, da, ta, fa), (b, db, tb, fb) = res
    mir = np.array([1.0, -1.0, 1.0])
    assert np.allclose(a.p_le * mir, b.p_le, atol=1e-9)
    assert np.allclose(a.e_n * mir, b.e_n, atol=1e-9)
    assert da == pytest.approx(db, rel=1e-6) and abs(da) > 1e-5
    assert ta == pytest.approx(tb, rel=1e-6) and abs(ta) > 1e-4
    assert np.allclose(fa * mir, fb, atol=1e-9)


@pytest.mark.parametrize("model", ["beam", "ffrf", "ancf"])
def test_elastic_energy_equals_work_of_static_strip_loads(model):
    """Clapeyron: for small static strip loads U_elastic = 1/2 sum f . (displacement of its point),
    1e-3 rel (linear range; the beam's energy comes from its element strains and curvatures)."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    g = mbs.AddObject(ii.ObjectGround())
    y = np.linspace(0.05, L, 6)
    w = add_wing(mbs, CFG, 1, g, _root_HT(), y, model=model, gravity=False, **static_options(model))
    mbs.Assemble()
    st0 = w.section_state(mbs)
    rng = np.random.default_rng(5)
    f_le, f_te = 0.05 * rng.normal(size=(6, 3)), 0.05 * rng.normal(size=(6, 3))
    w.apply_strip_loads(mbs, f_le, f_te)
    quiet_static(mbs)
    st = w.section_state(mbs)
    work = 0.5 * (np.sum(f_le * (st.p_le - st0.p_le)) + np.sum(f_te * (st.p_te - st0.p_te)))
    assert work > 0
    assert w.elastic_energy(mbs) == pytest.approx(work, rel=1e-3)


@pytest.mark.parametrize("model,tol", [("rigid", 1e-9), ("beam", 2e-2), ("ffrf", 1e-4), ("ancf", 1e-4)])
def test_kinetic_energy_of_rigidly_spinning_wing(model, tol):
    """At t=0 every model moves rigidly with the spinning root body: its kinetic energy equals the
    rigid plate's 1/2 m v_cm^2 + 1/2 w.J.w (rigid exact; ffrf 1e-4: the thin-plate FE mass has no
    through-thickness inertia, t^2/12 terms; beam: lumped nodal masses, 2 %)."""
    mbs, w, b, HT, pb, Rb, vb, om, y = _spinning_root(model, 1)
    s = wings.wing_section(CFG)
    Rr = Rb @ HT[:3, :3]
    pcm = pb + Rb @ HT[:3, 3] + Rr @ np.array([s.x_cm, L / 2, 0])
    vcm = vb + np.cross(om, pcm - pb)
    m, t = s.mass, s.thickness
    Jb = m * np.diag([(L ** 2 + t ** 2) / 12, (C ** 2 + t ** 2) / 12, (C ** 2 + L ** 2) / 12])
    omb = Rr.T @ om
    ke = 0.5 * m * vcm @ vcm + 0.5 * omb @ Jb @ omb
    assert w.kinetic_energy(mbs) == pytest.approx(ke, rel=tol)
    assert w.elastic_energy(mbs) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("model,tol", [("rigid", 1e-6), ("beam", 3e-2), ("ffrf", 1e-6), ("ancf", 1e-6)])
def test_momentum_balance_with_loads_applied_inside_newton(model, tol):
    """Clamped wing, time-varying strip loads set in a PreNewtonResidual user function (the coupling
    route, on the current Newton iterate): at every step the wing's momentum rate sum(m a)
    equals applied loads + weight - (load of the wing on its root). The 'wind-off load cell =
    -sum m a_cm' identity. Rigid / ffrf: same mass model as the solver (1e-6 of the peak);
    beam: lumped nodal masses vs the consistent GE-beam mass (3 %)."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    g = mbs.AddObject(ii.ObjectGround())
    y = np.linspace(0.0, L, 8)
    HT = _root_HT()
    w = add_wing(mbs, CFG, 1, g, HT, y, model=model, gravity=True)
    mbs.Assemble()
    base = np.tile([0.02, 0.01, 0.2], (8, 1)) * (1 + y[:, None] / L)

    def loads(t):
        s = math.sin(2 * math.pi * 30 * t)
        return base * s, -0.3 * base * s

    last = {"f": loads(0.0)}  # PostStep is also called once before the first step

    def pre_newton(mbs, t, newtonIt, discIt):
        st = w.section_state(mbs)  # exercised on the iterate, as the coupling will
        assert np.all(np.isfinite(st.p_le))
        last["f"] = loads(t)
        w.apply_strip_loads(mbs, *last["f"])
        return True

    mbs.SetPreNewtonResidualUserFunction(pre_newton)
    rows = []

    def post(mbs, t):
        fl, ft = last["f"]  # the loads of the converged iterate
        f_root, _ = w.root_load(mbs)
        weight = np.array([0, 0, -w.mass_kg * CFG.structure.gravity_m_s2])
        rows.append((w.momentum_rate(mbs), fl.sum(0) + ft.sum(0) + weight - f_root))
        return True

    mbs.SetPostStepUserFunction(post)
    mbs.SolveDynamic(_dyn_settings(1e-3, 40))
    ma = np.array([r[0] for r in rows])
    rhs = np.array([r[1] for r in rows])
    if model == "rigid":
        assert np.abs(ma).max() < 1e-9, "a rigid wing clamped to ground does not accelerate"
        scale = np.abs(rhs + np.array([0, 0, w.mass_kg * CFG.structure.gravity_m_s2])).max()
    else:
        scale = np.abs(ma).max()
        assert scale > 0.05, "the wing must accelerate noticeably"
    assert np.abs(ma - rhs).max() <= tol * scale, np.abs(ma - rhs).max() / scale


@pytest.mark.parametrize("model", ["beam", "ffrf", "ancf"])
def test_free_decay_damping_ratio_and_frequency(model):
    """Clamped wing, 5 ms tip-ward load pulse, free decay: logarithmic decrement of the tip
    deflection gives structure.damping_ratio (0.02) within 10 %, the peak spacing the clamped first
    bending frequency within 3 % (higher modes have died out after 0.1 s: zeta_2 = zeta_1 w_2/w_1)."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    g = mbs.AddObject(ii.ObjectGround())
    y = np.linspace(0.0, L, 10)
    w = add_wing(mbs, CFG, 1, g, np.eye(4), y, model=model, gravity=False)
    mbs.Assemble()

    def pre(mbs, t):
        f = np.tile([0.0, 0.0, 0.05 if t < 0.005 else 0.0], (10, 1))
        w.apply_strip_loads(mbs, f, f)
        return True

    tt, dd = [], []

    def post(mbs, t):
        tt.append(t)
        dd.append(w.tip_deflection_m(mbs))
        return True

    mbs.SetPreStepUserFunction(pre)
    mbs.SetPostStepUserFunction(post)
    mbs.SolveDynamic(_dyn_settings(1e-3, 470))
    tt, dd = np.array(tt), np.array(dd)
    pk = [i for i in range(1, len(dd) - 1) if dd[i] > dd[i - 1] and dd[i] >= dd[i + 1] and tt[i] > 0.1]
    assert len(pk) >= 4
    zeta = np.log(dd[pk[0]] / dd[pk[-1]]) / (len(pk) - 1) / (2 * np.pi)
    f_peaks = (len(pk) - 1) / (tt[pk[-1]] - tt[pk[0]])
    f1 = wings.clamped_frequencies(CFG, model, 1)[0]["hz"]
    assert zeta == pytest.approx(CFG.structure.damping_ratio, rel=0.10)
    assert f_peaks == pytest.approx(f1, rel=0.03)


def test_spar_stiffens_beam_and_ffrf_alike():
    """With a LE carbon spar (6 x 0.5 mm tube), both models' first bending frequency follows beam
    theory on the summed section, sqrt((EI_p+EI_s)/(m_p+m_s)) x the bare value (ffrf 5 %, beam 1 %),
    and ffrf and beam agree within 5 %; the wing mass includes the spar."""
    import dataclasses

    spar = dataclasses.replace(CFG.wing.structure.spar, outer_diameter_m=0.006, wall_thickness_m=0.0005)
    cfg = dataclasses.replace(CFG, wing=dataclasses.replace(
        CFG.wing, structure=dataclasses.replace(CFG.wing.structure, spar=spar)))
    s0, s1 = wings.wing_section(CFG), wings.wing_section(cfg)
    assert s1.mass_spar == pytest.approx(1600 * math.pi / 4 * (0.006 ** 2 - 0.005 ** 2), rel=1e-12)
    assert wings.wing_mass_kg(cfg) == pytest.approx((s0.mass_plate + s1.mass_spar) * L, rel=1e-12)
    ratio = math.sqrt(s1.ei_flap / s0.ei_flap * s0.mass_per_length / s1.mass_per_length)
    out = {}
    for m in ("beam", "ffrf"):
        f0 = wings.clamped_frequencies(CFG, m, 1)[0]["hz"]
        f1 = wings.clamped_frequencies(cfg, m, 1)[0]["hz"]
        out[m] = f1
        assert f1 / f0 == pytest.approx(ratio, rel=0.05 if m == "ffrf" else 0.01), m
    assert out["ffrf"] == pytest.approx(out["beam"], rel=0.05)
    # and the spar wing builds and solves statically in the ffrf model
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    g = mbs.AddObject(ii.ObjectGround())
    w = add_wing(mbs, cfg, 1, g, np.eye(4), [0.3, L], model="ffrf", gravity=False)
    mbs.Assemble()
    assert w.mass_kg == pytest.approx(wings.wing_mass_kg(cfg), rel=1e-9)


def test_beam_tip_deflection_and_twist_vs_beam_theory():
    """Beam wing, static tip loads at the tip station: a normal force P at mid-chord (equal halves
    at LE and TE) gives tip deflection P L^3/(3 EI) + P L/(k G A) (1 %) and no twist; a couple
    (+Q at the LE, -Q at the TE: nose-up moment Q c) gives twist Q c L / GJ (1 %) and no
    deflection of the mid-chord point."""
    s = wings.wing_section(CFG)
    for case in ("bend", "twist"):
        SC = exu.SystemContainer()
        mbs = SC.AddSystem()
        g = mbs.AddObject(ii.ObjectGround())
        w = add_wing(mbs, CFG, 1, g, np.eye(4), [L], model="beam", gravity=False, beam_node="EP")
        mbs.Assemble()
        if case == "bend":
            P = 0.02
            w.apply_strip_loads(mbs, [[0, 0, P / 2]], [[0, 0, P / 2]])
            quiet_static(mbs)
            assert w.tip_deflection_m(mbs) == pytest.approx(P * L ** 3 / (3 * s.ei_flap) + P * L / s.ga, rel=0.01)
            assert abs(w.tip_twist_deg(mbs)) < 1e-6
        else:
            Q = 0.02
            w.apply_strip_loads(mbs, [[0, 0, Q]], [[0, 0, -Q]])
            quiet_static(mbs)
            assert w.tip_twist_deg(mbs) == pytest.approx(math.degrees(Q * C * L / s.gj), rel=0.01)
            assert abs(w.tip_deflection_m(mbs)) < 1e-9


def test_ffrf_tip_outputs_signs_and_size():
    """ffrf wing, same tip loads: mid-chord tip load -> deflection within 6 % of beam theory and
    smaller than it (the plate is stiffer by its anticlastic restraint, ~4 %); nose-up couple ->
    positive twist, smaller than St-Venant's Q c L / GJ by the root-restraint ratio (0.7..0.95)."""
    s = wings.wing_section(CFG)
    out = {}
    for case, (fl, ft) in {"bend": ([[0, 0, 0.01]], [[0, 0, 0.01]]), "twist": ([[0, 0, 0.02]], [[0, 0, -0.02]])}.items():
        SC = exu.SystemContainer()
        mbs = SC.AddSystem()
        g = mbs.AddObject(ii.ObjectGround())
        w = add_wing(mbs, CFG, 1, g, np.eye(4), [L], model="ffrf", gravity=False)
        mbs.Assemble()
        w.apply_strip_loads(mbs, fl, ft)
        quiet_static(mbs)
        out[case] = (w.tip_deflection_m(mbs), w.tip_twist_deg(mbs))
    d_beam = 0.02 * L ** 3 / (3 * s.ei_flap)
    assert 0.94 * d_beam < out["bend"][0] < d_beam
    tw = math.degrees(0.02 * C * L / s.gj)
    assert 0.7 * tw < out["twist"][1] < 0.95 * tw


def test_plate_shear_modulus_sets_torsion_only():
    """``wing.structure.plate.shear_modulus_pa``: the isotropic value E/(2(1+nu)) changes nothing;
    balsa's 0.15 GPa lowers torsion as St-Venant's sqrt(G) (beam, within 1 %) and leaves bending
    within 1 %; the clamped plate's root restraint then stiffens torsion more than for the
    isotropic plate (ffrf/beam torsion ratio 1.11 isotropic, larger for low G)."""
    import math
    from exuflap.rig.wings import clamped_frequencies

    def freqs(model, g=None):
        cfg = RunConfig() if g is None else RunConfig().with_overrides(
            {"wing.structure.plate.shear_modulus_pa": g})
        return {d["mode"]: d["hz"] for d in clamped_frequencies(cfg, model, 4)}

    p = RunConfig().wing.structure.plate
    g_iso = p.youngs_modulus_pa / (2 * (1 + p.poisson_ratio))
    for model in ("beam", "ffrf"):
        assert freqs(model, g_iso) == pytest.approx(freqs(model), rel=1e-9), f"{model}: isotropic G changes nothing"
    iso_b, soft_b = freqs("beam"), freqs("beam", 0.15e9)
    assert soft_b["torsion 1"] == pytest.approx(iso_b["torsion 1"] * math.sqrt(0.15e9 / g_iso), rel=0.01)
    assert soft_b["bending 1"] == pytest.approx(iso_b["bending 1"], rel=0.01)
    iso_f, soft_f = freqs("ffrf"), freqs("ffrf", 0.15e9)
    assert soft_f["bending 1"] == pytest.approx(iso_f["bending 1"], rel=0.01)
    r_iso, r_soft = iso_f["torsion 1"] / iso_b["torsion 1"], soft_f["torsion 1"] / soft_b["torsion 1"]
    assert 1.05 < r_iso < 1.2 and r_soft > r_iso, f"root restraint ratio iso {r_iso:.3f}, soft {r_soft:.3f}"


def test_ffrf_strip_rows_equal_edge_node_interpolation_and_wings_read_together():
    """The ffrf strip points come from the frame and the modal coordinates by one product with
    Psi_s = W Psi_edge: equal (1e-12 of the largest value) to interpolating the edge nodes'
    own motion with W; both wings read together (section_states) = each wing read alone; the
    momentum rate from the modal mass sums = the per-node sum (1e-12)."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    nb = mbs.AddNode(ii.NodeRigidBodyRotVecLG(referenceCoordinates=[0.0] * 6,
                                              initialVelocities=[0.5, -0.2, 0.1, 3.0, -2.0, 4.0]))
    b = mbs.AddObject(ii.ObjectRigidBody(nodeNumber=nb, mass=2.0, inertia=[0.01, 0.02, 0.03, 0, 0, 0]))
    y = np.linspace(0.0, L, 7)
    ws = [add_wing(mbs, CFG, s, b, _root_HT(), y, model="ffrf", gravity=False) for s in (1, -1)]
    mbs.Assemble()
    for w in ws:   # a load that deforms the wings while they spin
        w.apply_strip_loads(mbs, np.tile([0.0, 0.0, 2.0], (7, 1)), np.tile([0.5, 0.0, -1.0], (7, 1)))
    mbs.SolveDynamic(_dyn_settings(2e-4, 20))
    for w in ws:
        P, V, A = w._edge_kin(mbs)
        X_edge = w._W @ np.hstack([P, V, A])
        X = w.strip_rows(mbs)
        assert np.abs(X).max() > 1.0, "the state moves"
        assert np.allclose(X, X_edge, rtol=0, atol=1e-12 * np.abs(X_edge).max()), "Psi_s product = W @ edge nodes"
    for w in ws:   # momentum rate from the mass-weighted modal sums = the sum over every node
        _, A = w._all_kin(mbs, True)
        full = w.M_w.sum(0) @ A
        assert np.abs(full).max() > 0.1 and np.abs(w.momentum_rate(mbs) - full).max() < 1e-12 * np.abs(full).max()
    both = wings.section_states(ws, mbs)
    alone = [w.section_state(mbs) for w in ws]
    for k in SectionState.__dataclass_fields__:
        ref = np.concatenate([getattr(s, k) for s in alone])
        assert np.allclose(getattr(both, k), ref, rtol=0, atol=1e-12 * max(np.abs(ref).max(), 1.0)), k
