"""The lifting-line option of the kernel (aero.induced = "lifting-line", mst-spec 10): the 2-D
limit (Theodorsen / Garrick of mst-spec 6.4-6.5 exactly as the uniform option), the steady
elliptic wing (Prandtl in the lifting-line limit), MST = MST-Stall in attached flow, what
stalled strips shed, held regimes, copies, input checks; and on the rig: rigid wing = the
prescribed analysis, half rig = full rig, a flexible wing's couplings and its aero Jacobian."""
import math

import numpy as np
import pytest

from exuflap import simulate
from exuflap.aero import induced as ind
from exuflap.aero.finite_wing import StripGeometry
from exuflap.aero.kinematics import StripKinematics
from exuflap.aero.params import AeroOptions, AeroParams
from exuflap.aero.strips import Flow, StripSet, regimes_of
from exuflap.config import RunConfig
from exuflap.errors import UserError
from exuflap.results import cycle_stats

RHO = 1.225
WIDE = AeroParams(eta_s=1.0, cd_friction=0.0, alpha0=0.0, alpha_stall_max=1.5, alpha_stall_min=-1.5)


def straight_wing(n, width, chord, y0=0.0):
    """Both wings of a straight unswept wing in the x-y plane (right root to tip, then left),
    quarter-chord points on the y axis; returns (q, e_c, e_n, width, chord) for 2n strips."""
    y = y0 + (np.arange(n) + 0.5) * width
    yy = np.r_[y, -y]
    m = 2 * n
    q = np.stack([np.zeros(m), yy, np.zeros(m)], axis=1)
    return q, np.tile([1.0, 0.0, 0.0], (m, 1)), np.tile([0.0, 0.0, 1.0], (m, 1)), np.full(m, width), np.full(m, chord)


def plunge_cycle(strip_set, q, e_c, e_n, k, h0, U=1.0, c=1.0, samples=64):
    """Loads over one cycle of a uniform plunge h = h0 sin(wt), h down positive (mst-spec 2),
    fixed-k (stateless): per sample (normal, chordwise) of every strip."""
    m = q.shape[0]
    omega = 2.0 * k * U / c
    out = []
    for i in range(samples):
        t = 2.0 * math.pi * i / (samples * omega)
        hd = h0 * omega * math.cos(omega * t)
        hdd = -h0 * omega * omega * math.sin(omega * t)
        kin = StripKinematics(np.full(m, U), np.full(m, hd), np.full(m, hdd), np.zeros(m), np.zeros(m))
        geo = StripGeometry(q, e_c, e_n, velocity=np.tile([0.0, 0.0, -hd], (m, 1)))
        ld = strip_set.loads(kin, geometry=geo)
        out.append((ld.normal_N, ld.chordwise_N, omega * t))
    return out


@pytest.mark.parametrize("model", ["mst", "mst-stall"])
def test_two_dimensional_limit_is_theodorsen_and_garrick(model):
    """A straight wing 10^5 chords long in harmonic plunge (h0 = 0.001 c, fixed-k, full suction):
    at mid-span the lifting line's loads equal the uniform option's at AR = inf within 1e-4 (the
    tips' downwash there is ~c/span), i.e. mst-spec 6.4's MST-inf lift |C_l/alpha_h| and 6.5's
    Garrick thrust with C'_inf, to the tables' four digits."""
    n, width, c, U, h0 = 4, 1.25e4, 1.0, 1.0, 1e-3
    q, e_c, e_n, w, ch = straight_wing(n, width, c)
    flow = Flow(U, RHO, 1.81e-5)
    table = {0.1: (5.641, 0.1036), 0.2: (4.651, 0.2954), 0.5: (3.551, 1.0584), 1.0: (4.150, 3.441)}
    for k, (cl_alpha, ct_garrick) in table.items():
        freq = k * U / (math.pi * c)
        sets = {ind_: StripSet(ch, w, flow, math.inf, freq, 0.0, WIDE,
                               AeroOptions(model=model, induced=ind_), wings=((0, n), (n, 2 * n)))
                for ind_ in ("uniform", "lifting-line")}
        res = {key: plunge_cycle(s, q, e_c, e_n, k, h0, U, c) for key, s in sets.items()}
        mid = 0                                            # the root strip of the right wing
        qc = 0.5 * RHO * U * U * c * width
        for key in res:
            N = np.array([r[0][mid] for r in res[key]]) / qc
            F = np.array([r[1][mid] for r in res[key]]) / qc
            ph = np.array([r[2] for r in res[key]])
            amp = math.hypot(2 * np.mean(N * np.cos(ph)), 2 * np.mean(N * np.sin(ph)))
            alpha_h = h0 * 2.0 * k * U / c / U
            res[key] = (N, F, amp / alpha_h, F.mean() / h0 ** 2)
        Nu, Fu, clu, ctu = res["uniform"]
        Nl, Fl, cll, ctl = res["lifting-line"]
        assert np.max(np.abs(Nl - Nu)) < 1e-4 * np.max(np.abs(Nu)), f"k {k}: normal force"
        assert np.max(np.abs(Fl - Fu)) < 1e-4 * np.max(np.abs(Fu)), f"k {k}: chordwise force"
        assert cll == pytest.approx(cl_alpha, rel=5e-4), f"k {k}: |C_l/alpha_h| {cll:.4f} vs {cl_alpha}"
        assert ctl == pytest.approx(ct_garrick, rel=2e-3), f"k {k}: C_T/(h0/c)^2 {ctl:.4f} vs {ct_garrick}"


def static_elliptic(aspect_ratio, alpha, n=40, model="mst-stall"):
    """CL of a static elliptic wing (cosine strips) at incidence alpha with the lifting line."""
    th = np.linspace(0.5 * math.pi, 0.0, n + 1)
    yn = np.cos(th)
    ym, w = 0.5 * (yn[1:] + yn[:-1]), np.diff(yn)
    c = 8.0 / (math.pi * aspect_ratio) * np.sqrt(1.0 - ym ** 2)
    yy, ww, cc = np.r_[ym, -ym], np.r_[w, w], np.r_[c, c]
    m = 2 * n
    e_c = np.tile([math.cos(alpha), 0.0, -math.sin(alpha)], (m, 1))
    e_n = np.tile([math.sin(alpha), 0.0, math.cos(alpha)], (m, 1))
    q = np.stack([np.zeros(m), yy, np.zeros(m)], axis=1)
    U = 1.0
    kin = StripKinematics(np.full(m, U * math.cos(alpha)), np.full(m, U * math.sin(alpha)), np.zeros(m),
                          np.zeros(m), np.zeros(m))
    s = StripSet(cc, ww, Flow(U, RHO, 1.81e-5), aspect_ratio, 1.0, alpha, WIDE,
                 AeroOptions(model=model, induced="lifting-line"), wings=((0, n), (n, m)))
    ld = s.loads(kin, geometry=StripGeometry(q, e_c, e_n))
    f = ld.normal_N[:, None] * e_n - ld.chordwise_N[:, None] * e_c
    return f[:, 2].sum() / (0.5 * RHO * U * U * (cc * ww).sum())


def test_steady_elliptic_wing_prandtl_limit():
    """Steady elliptic wing with the option (three-quarter-chord rule, mst-spec 10.6): the
    kernel's CL is the lifting line's linear solution (Richardson of 40/80 strips per wing) up
    to the large-angle terms; it is Prandtl's 2 pi alpha AR/(AR+2) less the lifting-surface
    correction, which falls like AR^-2: -7.2 % at AR 6, within 0.1 % at AR 200 (Prandtl's limit).
    The -7.2 % is the lifting surface's own lift, not an error of the option: an independent
    vortex-lattice lifting surface gives -6.8 % (test_aero_induced, mst-spec 10.6)."""
    alpha = math.radians(2.0)
    for ar, lo, hi in ((6.0, -0.08, -0.06), (200.0, -1e-3, 1e-3)):
        prandtl = 2.0 * math.pi * ar / (ar + 2.0) * math.sin(alpha)
        cl = [static_elliptic(ar, alpha, n) for n in (40, 80)]
        rich = 2.0 * cl[1] - cl[0]
        assert lo < rich / prandtl - 1.0 < hi, (ar, rich / prandtl - 1.0)
    # the kernel's value is the pure lifting line's (test_aero_induced) at small angle
    from tests.test_aero_induced import steady_lift_slope
    pure = steady_lift_slope(6.0, 40, "weissinger", planform="elliptic", spacing="cosine")
    small = math.radians(0.01)
    assert static_elliptic(6.0, small) / math.sin(small) == pytest.approx(pure, rel=1e-6)


def _flapping_state(n=12, beta=0.4, pitch=0.3, rate=3.0):
    from tests.test_aero_induced import flapped_pair
    g, c, w = flapped_pair(n, beta, pitch)
    U = 6.0
    v = rate * g["v"]
    rel = np.array([U, 0.0, 0.0]) - v
    m = 2 * n
    kin = StripKinematics(np.einsum("ij,ij->i", rel, g["e_c"]), np.einsum("ij,ij->i", rel, g["e_n"]),
                          np.zeros(m), np.zeros(m), np.zeros(m))
    return kin, StripGeometry(g["q"], g["e_c"], g["e_n"], velocity=v), c, w, U


@pytest.mark.parametrize("lag", ["fixed-k", "filter"])
def test_mst_equals_mst_stall_in_attached_flow(lag):
    """With the lifting line both models take the Kutta-Joukowski components of the bound
    vortex (mst-spec 10.4): identical attached loads (1e-12) on a flapped, pitched, moving pair."""
    kin, geo, c, w, U = _flapping_state()
    n = kin.n // 2
    loads = [StripSet(c, w, Flow(U, RHO), 5.58, 4.0, 0.3, WIDE, AeroOptions(model=m, lag=lag, induced="lifting-line"),
                      wings=((0, n), (n, 2 * n))).loads(kin, geometry=geo) for m in ("mst", "mst-stall")]
    assert np.all(loads[0].regime == 0) and np.all(loads[1].regime == 0)
    for name in ("normal_N", "chordwise_N", "moment_le_Nm"):
        a, b = getattr(loads[0], name), getattr(loads[1], name)
        assert np.allclose(a, b, rtol=1e-12, atol=1e-15), name


def test_stalled_strips_shed_their_lift_and_regimes_come_from_attached_flow():
    """A pitched pair whose tips stall (MST, stall limit 8 deg): the regime test takes the
    attached-flow solution (the switch equals that of a set that cannot stall), separated strips
    shed the lift of their cross-flow force (Eq. 10.10) and their neighbours see it; holding the
    state's own switch gives the same loads, and the lazily computed switch of a held evaluation
    equals the unheld one."""
    kin, geo, c, w, U = _flapping_state(pitch=0.3, rate=4.0)
    n = kin.n // 2
    p = AeroParams(eta_s=1.0, cd_friction=0.0, alpha_stall_max=math.radians(8.0), alpha_stall_min=math.radians(-8.0),
                   cd_cross_upper=2.0, cd_cross_lower=2.0)
    opts = AeroOptions(model="mst", lag="filter", induced="lifting-line")
    s = StripSet(c, w, Flow(U, RHO), 5.58, 4.0, 0.3, p, opts, wings=((0, n), (n, 2 * n)))
    ld = s.loads(kin, geometry=geo)
    assert 0 < np.count_nonzero(ld.regime == 2) < 2 * n, "some strips stall, not all"
    free = StripSet(c, w, Flow(U, RHO), 5.58, 4.0, 0.3, WIDE, opts, wings=((0, n), (n, 2 * n))).loads(kin, geometry=geo)
    assert np.allclose(ld.switch[0], free.switch[0], rtol=1e-12), "switch = the attached-flow solution's"
    assert not np.allclose(ld.alpha_eff, free.alpha_eff), "the separated strips' shedding changes the others"
    held = s.loads(kin, geometry=geo, hold=ld.switch)
    for name in ("normal_N", "chordwise_N", "moment_le_Nm"):
        assert np.array_equal(getattr(held, name), getattr(ld, name)), name
    assert np.allclose(tuple(held.switch)[0], ld.switch[0], rtol=1e-12)
    assert np.array_equal(regimes_of(held.switch, p, opts), ld.regime)
    # the separated strips' circulation is Eq. 10.10 (solve 2's rows)
    ll = s.lifting_line
    from exuflap.aero import attached
    a_tot, a_dot = attached.kinematic_angle(kin, s.chord, s._K)
    cd_c, V_n, V_hat = attached.cross_flow(kin, s.chord * kin.theta_dot, p, opts)
    wgt = (ld.regime != 2).astype(float)
    gam_sep = ind.shed_separated(cd_c, s.chord, kin.V_x, V_n, V_hat)
    st = ll.solve(geo, a_tot, a_dot, None, wgt, gam_sep)
    sep = ld.regime == 2
    assert np.allclose(st.circulation[sep], gam_sep[sep], rtol=1e-12)


def test_tiled_copies_share_the_geometry():
    """The aero Jacobian's copies (StripSet.tiled) on one geometry: each copy's loads equal a
    separate evaluation of that copy (1e-12), filter memory and held regimes included."""
    from exuflap.aero.lag import FilterState
    kin, geo, c, w, U = _flapping_state()
    n = kin.n // 2
    s = StripSet(c, w, Flow(U, RHO), 5.58, 4.0, 0.3, AeroParams(),
                 AeroOptions(lag="filter", induced="lifting-line"), wings=((0, n), (n, 2 * n)))
    base = s.loads(kin, geometry=geo)
    rng = np.random.default_rng(3)
    kins = [StripKinematics(kin.V_x, kin.v_n_le + rng.normal(0, 0.2, kin.n), rng.normal(0, 5, kin.n),
                            kin.theta_dot, kin.theta_ddot) for _ in range(3)]
    st = FilterState(base.lag_y, base.lag_input, 1e-3)
    singles = [s.loads(k_, lag_state=st, hold=base.switch, geometry=geo) for k_ in kins]
    cat = lambda f: np.concatenate([getattr(k_, f) for k_ in kins])  # noqa: E731
    tk = StripKinematics(cat("V_x"), cat("v_n_le"), cat("v_n_le_dot"), cat("theta_dot"), cat("theta_ddot"))
    many = s.tiled(3).loads(tk, lag_state=FilterState(np.tile(base.lag_y, 3), np.tile(base.lag_input, 3), 1e-3),
                            hold=tuple(None if h is None else np.tile(h, 3) for h in base.switch), geometry=geo)
    m = kin.n
    for j, one in enumerate(singles):
        for name in ("normal_N", "chordwise_N", "moment_le_Nm", "lag_y"):
            assert np.allclose(getattr(many, name)[j * m:(j + 1) * m], getattr(one, name), rtol=1e-12, atol=1e-14), name


def test_influence_reuse_stays_within_its_tolerance():
    """mst-spec 10.8: a smooth change of the geometry within the reuse tolerances (both wings
    turned about the flapping axis and moved as rigid bodies, no point by more than half the
    tolerance; every velocity changed by half of it) reuses the influence matrices, and the loads
    stay within 0.5 x REUSE_TOLERANCE of the exact ones (of the peak normal force; 0.29 x here,
    the legs' turn with the velocity is what moves them: on the coupling's own calls the loads
    stay within 0.03 x, benchmarks/aero_kernel.py's replay); a change that is not smooth along
    the span (every point moved at random by half the tolerance) fails the neighbours' test and
    rebuilds: the loads are then exact."""
    from exuflap.aero import lifting_line
    from exuflap.aero.geometry import rot_axis
    tol = lifting_line.REUSE_TOLERANCE
    kin, geo, c, w, U = _flapping_state()
    n = kin.n // 2

    def fresh():
        return StripSet(c, w, Flow(U, RHO), 5.58, 4.0, 0.3, WIDE, AeroOptions(induced="lifting-line"),
                        wings=((0, n), (n, 2 * n)))

    d = 0.25 * tol * w.min()
    turn = d / np.abs(geo.quarter_chord).max()          # rad: no point moves more than d
    rot = [rot_axis(np.array([1.0, 0.0, 0.0]), s * turn) for s in (1.0, -1.0)]

    def turned(a):
        return np.concatenate([a[:n] @ rot[0].T, a[n:] @ rot[1].T])
    smooth = (turned(geo.quarter_chord) + d, turned(geo.e_c), turned(geo.e_n),
              geo.velocity + 0.5 * tol * U * np.array([0.3, -0.5, 0.8]))
    rng = np.random.default_rng(5)
    rough = (geo.quarter_chord + 2.0 * d * rng.uniform(-1, 1, (kin.n, 3)), geo.e_c, geo.e_n, geo.velocity)
    for (q, e_c, e_n, v), reused in ((smooth, True), (rough, False)):
        g2 = StripGeometry(q, e_c, e_n, velocity=v)
        s = fresh()
        s.loads(kin, geometry=geo)
        first = s.lifting_line._last[1]
        got = s.loads(kin, geometry=g2)
        assert (s.lifting_line._last[1] is first) == reused
        exact = fresh().loads(kin, geometry=g2)
        err = np.abs(got.normal_N - exact.normal_N).max() / np.abs(exact.normal_N).max()
        assert err < (0.5 * tol if reused else 1e-12), (reused, err)


def test_option_is_recorded_with_the_results(tmp_path):
    """summary.json's options name the induced-velocity model (interface.md), both values."""
    import json

    import exuflap
    for induced in ("uniform", "lifting-line"):
        cfg = RunConfig().with_overrides({"structure.model": "none", "aero.induced": induced, "solver.cycles": 1.0,
                                          "aero.strips": 6, "output.plots": False})
        exuflap.run(cfg, tmp_path / induced)
        assert json.loads((tmp_path / induced / "summary.json").read_text())["options"]["induced"] == induced


def test_lifting_line_input_errors():
    kin, geo, c, w, U = _flapping_state()
    s = StripSet(c, w, Flow(U, RHO), 5.58, 4.0, 0.3, AeroParams(), AeroOptions(induced="lifting-line"))
    with pytest.raises(ValueError, match="needs the geometry"):
        s.loads(kin)
    with pytest.raises(ValueError, match="induced.*'uniform', 'lifting-line'"):
        AeroOptions(induced="weissinger")
    with pytest.raises(UserError, match="aero.induced.*section-frame"):
        simulate.run(RunConfig().with_overrides({"structure.model": "none", "aero.kinematics": "scalar",
                                                 "aero.induced": "lifting-line", "solver.cycles": 1.0}))


# ---------------------------------------------------------------------------------------------
# On the rig (the default wing, MST-Stall: its tips stall, so stalled shedding is exercised)

def _cfg(**over):
    base = {"solver.cycles": 1.5, "aero.strips": 10, "output.plots": False, "solver.step_s": 1e-3,
            "solver.relative_tolerance": 1e-6, "aero.induced": "lifting-line"}
    base.update(over)
    return RunConfig().with_overrides(base)


def _stats(cfg, cols, key):
    mean, lo, hi = cycle_stats(cols["time_s"], cols[key], cfg.period_s, 1.0)
    return mean, 0.5 * (hi - lo)


@pytest.fixture(scope="module")
def rigid_runs():
    out = {}
    for name, over in (("prescribed", {"structure.model": "none"}), ("full", {"structure.model": "rigid"}),
                       ("half", {"structure.model": "rigid", "rig.layout": "half"})):
        cfg = _cfg(**{"motion.drive": "sinusoid", **over})
        out[name] = (cfg, simulate.run(cfg).columns)
    return out


@pytest.mark.slow
def test_rig_with_lifting_line_equals_prescribed_analysis(rigid_runs):
    """Rigid wings on the rig (sinusoid drive) with the lifting line = the prescribed analysis
    (mean and amplitude of lift and thrust within 0.2 %; the half rig with its mirror image =
    the full rig within 0.1 %); the option is recorded with the results."""
    cp, pre = rigid_runs["prescribed"]
    for name in ("full", "half"):
        cr, rig = rigid_runs[name]
        for key in ("lift_N", "thrust_N"):
            m_r, a_r = _stats(cr, rig, key)
            m_p, a_p = _stats(cp, pre, key)
            assert abs(m_r - m_p) < 2e-3 * max(abs(m_p), a_p) and abs(a_r - a_p) < 2e-3 * a_p, (name, key)
    for key in ("lift_N", "thrust_N"):
        assert _stats(*rigid_runs["half"], key) == pytest.approx(_stats(*rigid_runs["full"], key), rel=1e-3)
    assert float(np.max(rigid_runs["full"][1]["separated_fraction"])) > 0.2, "the tips stall"


@pytest.mark.slow
def test_flexible_wing_couplings_and_aero_jacobian_with_lifting_line():
    """Plate (ffrf) wings with the lifting line: the aero Jacobian changes Newton's iterations,
    not the results (load cells within 1e-4 of their peak, fewer Newton steps), and the paper's
    iterative scheme agrees with the implicit one on the mean and amplitude of lift and thrust
    within 0.5 %."""
    from exuflap.coupling import StripCoupling
    from exuflap.rig.solver import simulate_rig

    cfg = _cfg(**{"structure.model": "ffrf", "solver.cycles": 1.2, "solver.step_s": 2e-3})
    out = {}
    for jac in (False, True):
        cols, (_, mbs, _) = simulate_rig(cfg, StripCoupling(cfg, aero_jacobian=jac), return_system=True)
        out[jac] = (cols, mbs.sys["dynamicSolver"].it.newtonStepsCount)
    for key in ("loadcell_vertical_N", "loadcell_horizontal_N"):
        a, b = np.asarray(out[False][0][key]), np.asarray(out[True][0][key])
        assert np.max(np.abs(a - b)) < 1e-4 * np.max(np.abs(a)), key
    assert out[True][1] < out[False][1], "the aero Jacobian saves Newton steps"
    it_cfg = _cfg(**{"structure.model": "ffrf", "solver.cycles": 1.2, "solver.step_s": 2e-3,
                     "solver.coupling": "iterative"})
    it = simulate.run(it_cfg).columns
    for key in ("lift_N", "thrust_N"):
        m, a = _stats(it_cfg, it, key)
        m0, a0 = _stats(cfg, out[True][0], key)
        assert abs(m - m0) < 5e-3 * max(abs(m0), a0) and abs(a - a0) < 5e-3 * a0, (key, m, m0, a, a0)


@pytest.mark.slow
def test_spar_wing_with_lifting_line_half_rig_equals_full_rig():
    """The spar-and-film wing (structure.model = "spar", its modal aero Jacobian in Newton's
    matrix) with the lifting line: the half rig with its mirror image gives the full rig's lift
    and thrust, means within 0.5 %, amplitudes within 2 % (the uniform option's two rigs agree to
    every printed digit; with the lifting line the full rig's wings feel each other, and their
    round-off asymmetry grows to ~1 % of the thrust amplitude in a cycle). Without the aero
    Jacobian Newton does not converge on this 16.5 g wing at its default step once the loads
    depend on every strip's position; the Jacobian is the default."""
    wing = str(__import__("pathlib").Path(__file__).resolve().parents[1] / "wings" / "rect-ar558-spar-film.toml")
    runs = {}
    for layout in ("full", "half"):
        cfg = RunConfig().with_overrides({"wing.file": wing, "structure.model": "spar", "aero.induced": "lifting-line",
                                          "aero.strips": 8, "solver.cycles": 1.0, "solver.evaluate_cycles": 0.5,
                                          "rig.layout": layout, "output.plots": False})
        runs[layout] = (cfg, simulate.run(cfg).columns)
    for key in ("lift_N", "thrust_N"):
        m_h, a_h = _stats_last(*runs["half"], key)
        m_f, a_f = _stats_last(*runs["full"], key)
        assert abs(m_h - m_f) < 5e-3 * max(abs(m_f), a_f) and abs(a_h - a_f) < 2e-2 * a_f, (key, m_h, m_f, a_h, a_f)


def _stats_last(cfg, cols, key):
    mean, lo, hi = cycle_stats(cols["time_s"], cols[key], cfg.period_s, 0.5)
    return mean, 0.5 * (hi - lo)


def test_fixed_k_single_copy_path_equals_the_general_solver():
    """LiftingLineWing.solve has a lean path for one copy of the strips under the fixed-k lag
    (gains kept while the weights stay); a one-column copy takes induced.lifting_line's general
    branch. Both are Eq. 10.9: the same circulation, induced and lag angles (1e-12), with and
    without separated strips' shedding."""
    kin, geo, c, w, U = _flapping_state(pitch=0.3, rate=4.0)
    n = kin.n // 2
    s = StripSet(c, w, Flow(U, RHO), 5.58, 4.0, 0.3, AeroParams(),
                 AeroOptions(model="mst", lag="fixed-k", induced="lifting-line"), wings=((0, n), (n, 2 * n)))
    ll = s.lifting_line
    from exuflap.aero import attached
    a_tot, a_dot = attached.kinematic_angle(kin, s.chord, s._K)
    rng = np.random.default_rng(5)
    wgt = (rng.random(kin.n) > 0.3).astype(float)
    shed = rng.normal(0.0, 0.05, kin.n)
    for weight, shed_fixed in ((None, None), (wgt, shed)):
        one = ll.solve(geo, a_tot, a_dot, None, weight, shed_fixed)
        col = ll.solve(geo, a_tot[:, None], a_dot[:, None], None,
                       None if weight is None else weight[:, None], None if shed_fixed is None else shed_fixed[:, None])
        for name in ("circulation", "alpha_ind"):
            a, b = np.asarray(getattr(one, name)), np.asarray(getattr(col, name))[:, 0]
            assert np.allclose(a, b, rtol=1e-12, atol=1e-12 * np.abs(a).max()), name
