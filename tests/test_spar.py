"""The spar-and-rib wing (structure.model = "spar", issue 12) against theory and the project's
other models: large static torsion, coupled bending-torsion frequencies against an independent
beam FE (written here, numpy/scipy), the rigid limit against the prescribed analysis, the load
cell's split into aerodynamic and inertial parts, motor work = energy change, ``exuflap info``,
the Newton-matrix terms that must not change the solution, and bad input."""
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla

exu = pytest.importorskip("exudyn")
import exudyn.itemInterface as ii  # noqa: E402

from exuflap import simulate  # noqa: E402
from exuflap.config import RunConfig, load_run  # noqa: E402
from exuflap.errors import UserError  # noqa: E402
from exuflap.results import cycle_stats  # noqa: E402
from exuflap.rig.solver import simulate_rig  # noqa: E402
from exuflap.rig.wings import add_wing, clamped_frequencies  # noqa: E402
from exuflap.rig.wings.spar import SparWing, section_stiffness  # noqa: E402
from support import quiet_static  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
FILM = str(ROOT / "wings" / "rect-ar558-spar-film.toml")
SPAR = {"wing.file": FILM, "structure.model": "spar", "output.plots": False}


def film_cfg(**over):
    return load_run(None, {**SPAR, **over})


# ---------------------------------------------------------------------------------------------
# section law and mass


def test_section_law_and_mass_of_the_film_build():
    """GJ = G_s 2 I_s + G c t^3/3 and EI_flap = E_s I_s + D c (the issue's law) from the wing
    file's numbers by hand; the wing mass = tube + film (16.5 g), and the built wing's mass (ribs
    + lumped spar) equals it (1e-12)."""
    cfg = film_cfg()
    c, t = cfg.wing.chord_m, 2.34e-5
    i_s = math.pi / 64 * (0.006 ** 4 - 0.004 ** 4)
    a_s = math.pi / 4 * (0.006 ** 2 - 0.004 ** 2)
    g_f = 4.8e9 / (2 * 1.38)
    k6 = section_stiffness(cfg, c)[0]
    assert k6[3] == pytest.approx(4.3e9 * 2 * i_s + g_f * c * t ** 3 / 3, rel=1e-12)
    assert k6[4] == pytest.approx(1.09e11 * i_s + 4.8e9 * t ** 3 / (12 * (1 - 0.38 ** 2)) * c, rel=1e-12)
    m = 1550 * a_s * 0.54 + 1390 * t * c * 0.54
    assert SparWing.wing_mass_kg(cfg) == pytest.approx(m, rel=1e-12) and 0.016 < m < 0.017
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    w = add_wing(mbs, cfg, 1, mbs.AddObject(ii.ObjectGround()), np.eye(4), [0.1, 0.3], gravity=False)
    assert w.mass_kg == pytest.approx(m, rel=1e-12)


# ---------------------------------------------------------------------------------------------
# static large torsion


@pytest.mark.parametrize("deg", [45.0, 90.0])
def test_static_large_torsion_is_exact(deg):
    """A tip torque T twists the spar-and-skin wing by T L / GJ exactly (1e-9), at 45 and 90 deg,
    with no deflection. The wing is a copy along global x with identity node frames (SolveStatic
    refuses geometrically exact beams on rotated RotVecLG nodes, exudyn-notes 9.1)."""
    cfg = film_cfg()
    L = cfg.wing.half_span_m
    gj = section_stiffness(cfg, cfg.wing.chord_m)[0][3]
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    HT = np.eye(4)
    HT[:3, :3] = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])   # root frame: span = global x
    w = add_wing(mbs, cfg, 1, mbs.AddObject(ii.ObjectGround()), HT, [L], gravity=False)
    T = gj * math.radians(deg) / L
    mbs.AddLoad(ii.LoadTorqueVector(markerNumber=w.markers[-1], loadVector=[T, 0.0, 0.0]))
    mbs.Assemble()
    quiet_static(mbs, relative_tolerance=1e-10, absolute_tolerance=1e-12, load_steps=10)
    assert w.tip_twist_deg(mbs) == pytest.approx(deg, rel=1e-9)
    assert w.twist_deg_at(mbs, [0.5 * L])[0] == pytest.approx(0.5 * deg, rel=1e-6), "linear along the span"
    p_le, p_te = w.edge_points(mbs, [L])
    assert np.abs(p_le[0] - [L, 0.0, 0.0]).max() < 1e-9, "the spar axis stays straight"
    assert (p_te - p_le)[0] == pytest.approx(cfg.wing.chord_m * np.array(
        [0.0, -math.cos(math.radians(deg)), -math.sin(math.radians(deg))]), abs=1e-9), "the rigid chord, twisted nose-up"


# ---------------------------------------------------------------------------------------------
# frequencies against an independent model


def _bending_torsion_fe(L, ei, gj, m, s, i_a, i_r, ne=200, n=4):
    """Clamped-free Euler-Bernoulli bending (Hermite cubic w, w') + St-Venant torsion (linear
    theta) with the chordwise mass offset: a point at x behind the axis moves w - x theta, so the
    consistent mass has m, -S, I_a (S = int x dm, I_a = int x^2 dm per length) and the rotary
    inertia i_r on w'. Lowest n frequencies (Hz)."""
    h = L / ne
    nd = 3 * (ne + 1)
    K, M = np.zeros((nd, nd)), np.zeros((nd, nd))
    gx, gw = np.polynomial.legendre.leggauss(5)
    for e in range(ne):
        dofs = [3 * e, 3 * e + 1, 3 * e + 3, 3 * e + 4, 3 * e + 2, 3 * e + 5]
        ke, me = np.zeros((6, 6)), np.zeros((6, 6))
        for x, wq in zip(gx, gw):
            xi, J = 0.5 * (x + 1.0), 0.5 * h * wq
            N = np.array([1 - 3 * xi ** 2 + 2 * xi ** 3, h * (xi - 2 * xi ** 2 + xi ** 3), 3 * xi ** 2 - 2 * xi ** 3,
                          h * (xi ** 3 - xi ** 2), 0.0, 0.0])
            dN = np.array([6 * xi ** 2 - 6 * xi, h * (1 - 4 * xi + 3 * xi ** 2), 6 * xi - 6 * xi ** 2,
                           h * (3 * xi ** 2 - 2 * xi), 0.0, 0.0]) / h
            d2N = np.array([12 * xi - 6, h * (6 * xi - 4), 6 - 12 * xi, h * (6 * xi - 2), 0.0, 0.0]) / h ** 2
            Nt = np.array([0, 0, 0, 0, 1 - xi, xi])
            dNt = np.array([0, 0, 0, 0, -1.0, 1.0]) / h
            ke += J * (ei * np.outer(d2N, d2N) + gj * np.outer(dNt, dNt))
            me += J * (m * np.outer(N, N) - s * (np.outer(N, Nt) + np.outer(Nt, N)) + i_a * np.outer(Nt, Nt)
                       + i_r * np.outer(dN, dN))
        K[np.ix_(dofs, dofs)] += ke
        M[np.ix_(dofs, dofs)] += me
    lam = sla.eigh(K[3:, 3:], M[3:, 3:], eigvals_only=True)
    return np.sqrt(lam[:n]) / (2 * math.pi)


def test_coupled_frequencies_match_an_independent_beam_fe_within_2_percent():
    """The spar wing's clamped frequencies at the default mesh (structure.spar_elements = 10)
    against the independent FE above (converged: 100 and 200 elements agree to 1.2e-4): the first
    four coupled bending-torsion modes within 2 % (measured: +0.03, -0.14, -0.70, -1.32 %;
    the lumped rib inertia and the Timoshenko shear give the small negative remainder)."""
    cfg = film_cfg()
    sp, p = cfg.wing.structure.spar, cfg.wing.structure.plate
    c, t, L = cfg.wing.chord_m, p.thickness_m, cfg.wing.half_span_m
    a_s = math.pi / 4 * (sp.outer_diameter_m ** 2 - (sp.outer_diameter_m - 2 * sp.wall_thickness_m) ** 2)
    i_s = math.pi / 64 * (sp.outer_diameter_m ** 4 - (sp.outer_diameter_m - 2 * sp.wall_thickness_m) ** 4)
    g = p.youngs_modulus_pa / (2 * (1 + p.poisson_ratio))
    ei = sp.youngs_modulus_pa * i_s + p.youngs_modulus_pa * t ** 3 / (12 * (1 - p.poisson_ratio ** 2)) * c
    gj = sp.shear_modulus_pa * 2 * i_s + g * c * t ** 3 / 3
    rt = p.density_kg_m3 * t
    args = (L, ei, gj, sp.density_kg_m3 * a_s + rt * c, rt * c * c / 2,
            rt * (c ** 3 / 3 + c * t * t / 12) + sp.density_kg_m3 * 2 * i_s, sp.density_kg_m3 * i_s + rt * c * t ** 3 / 12)
    ref = _bending_torsion_fe(*args, ne=200)
    assert np.allclose(_bending_torsion_fe(*args, ne=100), ref, rtol=1e-3), "the reference is converged"
    modes = [f for f in clamped_frequencies(cfg, "spar", 8) if not f["mode"].startswith(("chordwise", "axial"))][:4]
    hz = np.array([f["hz"] for f in modes])
    assert modes[0]["mode"] == "bending 1" and modes[1]["mode"] == "torsion 1"
    assert np.all(np.abs(hz / ref - 1) < 0.02), f"spar {hz} vs independent FE {ref}"
    # the flapping harmonics (4, 8, 12 Hz) are clear of the first mode
    assert hz[0] > 3 * 4.0 * 1.5


# ---------------------------------------------------------------------------------------------
# Newton-matrix terms: they change the iterations, not the solution


def test_newton_matrix_terms_change_the_iterations_not_the_solution():
    """Clamped film wing under strip loads with the air's apparent mass (rho pi c^2/4 on the
    normal acceleration of each strip's mid-chord point, Eq. 2, ~5 x the film's mass) plus a
    30 Hz forcing, applied at every Newton residual. With the load object's mass and damping
    terms Newton converges; scaled to 70 % (a rougher Newton matrix) the tip deflection and twist
    histories are the same to 1e-6 of their peaks (the terms cancel in the residual); without
    them Newton cannot converge (the loads' acceleration dependence exceeds the structure's mass)."""
    cfg = film_cfg()
    L, c = cfg.wing.half_span_m, cfg.wing.chord_m
    y = (np.arange(8) + 0.5) * L / 8
    m_a = cfg.flow.density_kg_m3 * math.pi * c * c / 4 * (L / 8)

    def run(scale):
        SC = exu.SystemContainer()
        mbs = SC.AddSystem()
        w = add_wing(mbs, cfg, 1, mbs.AddObject(ii.ObjectGround()), np.eye(4), y, gravity=False,
                     newton_added_mass=scale is not None)
        if scale is not None:
            w._set_matrices(scale * w._Ma, scale * w._Da)
        mbs.Assemble()
        force = np.tile([0.0, 0.0, 0.05], (8, 1)) * (y[:, None] / L)

        def pre_newton(mbs, t, it, dit):
            st = w.section_state(mbs)
            a_n = np.sum(0.5 * (st.a_le + st.a_te) * st.e_n, 1)
            f = -0.5 * m_a * a_n[:, None] * st.e_n          # half at the LE, half at the TE: mid-chord
            s = math.sin(2 * math.pi * 30 * t)
            w.apply_strip_loads(mbs, f + force * s, f - 0.4 * force * s, same_iterate=True)

        mbs.SetPreNewtonResidualUserFunction(pre_newton)
        rows = []
        mbs.SetPostStepUserFunction(lambda mbs, t: rows.append((w.tip_deflection_m(mbs), w.tip_twist_deg(mbs))) or True)
        ss = exu.SimulationSettings()
        ti = ss.timeIntegration
        ti.numberOfSteps, ti.endTime, ti.verboseMode = 60, 0.06, 0
        ti.newton.relativeTolerance, ti.newton.absoluteTolerance = 1e-8, 1e-10
        ti.newton.useModifiedNewton = False
        ss.solution.file.write = False
        exu.config.printToConsole = False
        try:
            mbs.SolveDynamic(ss)
        finally:
            exu.config.printToConsole = True
        return np.array(rows)

    a, b = run(1.0), run(0.7)
    peak = np.abs(a).max(0)
    assert peak[0] > 1e-4 and peak[1] > 0.1, "the wing moves"
    assert np.all(np.abs(a - b).max(0) < 1e-6 * peak), np.abs(a - b).max(0) / peak
    with pytest.raises(exu.SolverError):
        run(None)


# ---------------------------------------------------------------------------------------------
# the rig: wind-off balances, load cell split, rigid limit


class _Energy:
    def attach(self, mbs, rig, cfg):
        self.rig = rig

    def record(self, mbs, t):
        r = self.rig
        return dict(ke=r.kinetic_energy(mbs), pe=r.gravitational_energy(mbs), el=r.elastic_energy(mbs),
                    power=r.motor_power_W(mbs))


def test_wind_off_load_cell_and_motor_work_on_the_rig():
    """Film wing on the crank-rocker rig, wind off, gravity on, structural damping off (its
    dissipation is not read out), one cycle at 1 ms: load cell = -sum m a of all moving bodies
    (1e-6 of the peak) and motor work = change of kinetic + elastic + gravitational energy (1 %;
    measured 0.04 %)."""
    cfg = film_cfg(**{"aero.model": "none", "structure.damping_ratio": 0.0, "solver.cycles": 1.0,
                      "solver.evaluate_cycles": 1.0, "solver.step_s": 1e-3, "solver.relative_tolerance": 1e-8})
    c = simulate_rig(cfg, _Energy())
    scale = np.abs(c["inertial_vertical_N"]).max()
    assert scale > 1.0
    for k in ("vertical", "horizontal"):
        assert np.abs(c[f"loadcell_{k}_N"] - c[f"inertial_{k}_N"]).max() <= 1e-6 * scale
    e = c["ke"] + c["pe"] + c["el"]
    e = e - e[0]
    work = np.concatenate([[0.0], np.cumsum(0.5 * (c["power"][1:] + c["power"][:-1]) * np.diff(c["time_s"]))])
    assert np.abs(e).max() > 0.1
    assert np.abs(work - e).max() <= 0.01 * np.abs(e).max()


def test_load_cell_is_aerodynamic_plus_inertial():
    """Film wing, MST-Stall, pitch 20, 0.75 cycle at 1 ms and Newton 1e-8: load cell = strip
    loads + inertial part (-sum m a, from the bodies' own states) at every step, to 1e-5 of the
    peak (the Newton tolerance level: the apparent-mass terms in Newton's matrix cancel)."""
    cfg = film_cfg(**{"solver.cycles": 0.75, "solver.evaluate_cycles": 0.75, "solver.step_s": 1e-3,
                      "solver.relative_tolerance": 1e-8, "aero.strips": 12})
    c = simulate.run(cfg).columns
    for lc, aero, inert in (("loadcell_vertical_N", "lift_N", "inertial_vertical_N"),
                            ("loadcell_horizontal_N", "thrust_N", "inertial_horizontal_N")):
        resid = c[lc] - c[aero] - c[inert]
        peak = np.abs(c[lc]).max()
        assert peak > 1.0 and np.abs(resid[1:]).max() < 1e-5 * peak, f"{lc}: {np.abs(resid[1:]).max() / peak:.2e}"


@pytest.mark.slow
def test_rigid_limit_equals_the_prescribed_analysis():
    """A spar 1000 x stiffer (first bending ~770 Hz) on the sinusoid drive gives the prescribed
    rigid analysis' lift and thrust, mean and amplitude within 1 % (as the rigid wing does,
    tests/test_coupling.py; measured: 0.2 % amplitude, 0.06 % mean)."""
    base = {"solver.cycles": 2.0, "aero.strips": 12, "output.plots": False, "solver.step_s": 1e-3,
            "solver.relative_tolerance": 1e-6, "motion.drive": "sinusoid"}
    cfg = film_cfg(**base, **{"wing.structure.spar.youngs_modulus_pa": 1.09e14, "wing.structure.spar.shear_modulus_pa": 4.3e12})
    rig = simulate.run(cfg).columns
    pre_cfg = RunConfig().with_overrides({**base, "structure.model": "none"})
    pre = simulate.run(pre_cfg).columns
    for key in ("lift_N", "thrust_N"):
        m_r, lo_r, hi_r = cycle_stats(rig["time_s"], rig[key], cfg.period_s, 1.0)
        m_p, lo_p, hi_p = cycle_stats(pre["time_s"], pre[key], cfg.period_s, 1.0)
        a_r, a_p = 0.5 * (hi_r - lo_r), 0.5 * (hi_p - lo_p)
        assert abs(m_r - m_p) < 0.01 * max(abs(m_p), a_p), f"{key} mean {m_r} vs {m_p}"
        assert abs(a_r - a_p) < 0.01 * a_p, f"{key} amplitude {a_r} vs {a_p}"


# ---------------------------------------------------------------------------------------------
# exuflap info and bad input


def test_info_lists_the_spar_modes_labelled():
    """``exuflap info`` of the film wing file with the spar model lists its clamped modes with
    labels, lowest first, from the spar model, and its mass."""
    out = subprocess.run([sys.executable, "-m", "exuflap", "info", FILM, "--set", "structure.model=spar", "--json"],
                         capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    assert d["frequencies_model"] == "spar"
    modes = [f["mode"] for f in d["frequencies_hz"]]
    hz = [f["hz"] for f in d["frequencies_hz"]]
    assert modes[:2] == ["bending 1", "torsion 1"] and hz == sorted(hz)
    assert hz[0] == pytest.approx(24.25, rel=0.01) and hz[1] == pytest.approx(39.7, rel=0.01)
    assert d["mass_kg"] == pytest.approx(0.01655, rel=1e-3)


@pytest.mark.parametrize("key,value,match", [
    ("structure.spar_elements", 0, "structure.spar_elements.*>= 1"),
    ("structure.spar_elements", 2.5, "structure.spar_elements.*whole number"),
    ("wing.structure.spar.wall_thickness_m", 0.004, "wall_thickness_m.*outer_diameter_m / 2"),
    ("structure.model", "spars", "did you mean 'spar'"),
])
def test_bad_input_names_the_key(key, value, match):
    with pytest.raises(UserError, match=match):
        film_cfg(**{key: value})


def test_iterative_coupling_needs_its_re_solves():
    """The spar model's one-solve default would turn the iterative coupling into an explicit
    one: refused, naming solver.max_iterations; with re-solves allowed it is taken."""
    from exuflap import case

    with pytest.raises(UserError, match="solver.max_iterations"):
        case.prepare(film_cfg(**{"solver.coupling": "iterative"}))
    assert case.prepare(film_cfg(**{"solver.coupling": "iterative", "solver.max_iterations": 20})).solver.max_iterations == 20


def test_solver_defaults_of_the_spar_model():
    """The spar model wants one Newton solve per step (regimes from the second iterate) at the
    project's step; a given value wins (exuflap.case.resolve)."""
    from exuflap import case

    s = case.resolve(film_cfg()).solver
    assert s.max_iterations == 1 and s.step_s == 0.00390625
    assert case.resolve(film_cfg(**{"solver.max_iterations": 20})).solver.max_iterations == 20


@pytest.mark.slow
def test_build_study_roll_wrapped_tube():
    """runs/spar-build-study.toml, its roll-wrapped tube (torsion 76.5 Hz): mean vertical load
    cell 5.329 N and tip twist range 12.8 deg (docs/validation.md section 7, the spar model's
    default numerics) within 1 % / 10 %; the pultruded tube of the wing file twists 46 deg there."""
    from exuflap.sweeps import load_sweep

    _, _, _, cases = load_sweep(ROOT / "runs" / "spar-build-study.toml")
    over, cfg = cases[1]
    assert over["wing.structure.spar.shear_modulus_pa"] == 1.8e10
    c = simulate.run(cfg).columns
    mean = cycle_stats(c["time_s"], c["loadcell_vertical_N"], cfg.period_s, 1.0)[0]
    _, lo, hi = cycle_stats(c["time_s"], c["tip_twist_deg"], cfg.period_s, 1.0)
    assert mean == pytest.approx(5.329, rel=0.01)
    assert hi - lo == pytest.approx(12.8, rel=0.1)


def test_tapered_planform_ribs_take_their_local_chord_and_swept_or_curved_edges_are_refused():
    """An unswept tapered film wing (tip chord 0.1 m): the built wing's mass = tube + film over
    the planform (rho t S/2, 1e-12), each rib's mass follows the local chord over its strip, the
    TE points lie on the planform's trailing edge; an elliptic (curved) or swept leading edge is
    exit 2 naming wing.planform.kind."""
    cfg = film_cfg(**{"wing.planform.kind": "tapered", "wing.planform.tip_chord_m": 0.1})
    L, c0 = cfg.wing.half_span_m, cfg.wing.chord_m
    sp, p = cfg.wing.structure.spar, cfg.wing.structure.plate
    a_s = math.pi / 4 * (0.006 ** 2 - 0.004 ** 2)
    m = sp.density_kg_m3 * a_s * L + p.density_kg_m3 * p.thickness_m * 0.5 * (c0 + 0.1) * L
    assert SparWing.wing_mass_kg(cfg) == pytest.approx(m, rel=1e-12)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    y = np.linspace(0.05, L, 5)
    w = add_wing(mbs, cfg, 1, mbs.AddObject(ii.ObjectGround()), np.eye(4), y, gravity=False)
    mbs.Assemble()
    assert w.mass_kg == pytest.approx(m, rel=1e-12)
    rt = p.density_kg_m3 * p.thickness_m
    s_n = w.s_nodes
    h = L / 10
    for k in range(1, 10):     # interior ribs: the trapezoid strip [s - h/2, s + h/2]
        assert w.rib_m[k] == pytest.approx(rt * h * (c0 + (0.1 - c0) * s_n[k] / L), rel=1e-12)
    p_le, p_te = w.edge_points(mbs, y)
    assert np.allclose(p_te[:, 0] - p_le[:, 0], c0 + (0.1 - c0) * y / L, atol=1e-12)
    for over in ({"wing.planform.kind": "elliptic"},
                 {"wing.planform.kind": "tapered", "wing.planform.tip_chord_m": 0.1, "wing.planform.tip_le_offset_m": 0.05}):
        with pytest.raises(UserError, match="wing.planform.kind.*spar"):
            SparWing.check_config(film_cfg(**over))
