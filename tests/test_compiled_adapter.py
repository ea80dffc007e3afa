"""The coupling's compiled residual path (``aero.kernel = "compiled"``) against the numpy path it
replaces: section states from strip rows (exuflap.aero.section_kernels), the ffrf wing's strip
rows and load application (exuflap.rig.wings.ffrf_kernels), and the default rig case with the
uniform model and with the lifting line."""
import numpy as np
import pytest

from exuflap.aero import induced_compiled
from exuflap.aero.sections import FIELDS, sections_from_rows
from exuflap.config import RunConfig

# numba is part of the test install (README: .[test,dask,fast]); without it these tests fail


def _rows(rng, n):
    """(3n, 9) strip rows of a twisted, moving wing: LE points, TE points a chord behind with
    a pitch, span tangents with their rates."""
    X = rng.normal(scale=0.3, size=(3 * n, 9))
    X[n:2 * n, 0] = X[:n, 0] + 0.2 + 0.02 * rng.normal(size=n)
    X[2 * n:, 1] += 1.0
    return X


@pytest.mark.parametrize("nw", [1, 2])
def test_section_states_equal_the_numpy_path(nw):
    rng = np.random.default_rng(3 + nw)
    rows, sides = [_rows(rng, 7) for _ in range(nw)], [1, -1][:nw]
    ref = sections_from_rows(rows, sides)
    got = sections_from_rows(rows, sides, compiled=induced_compiled.kernels())
    for k in FIELDS:
        a, b = getattr(got, k), getattr(ref, k)
        assert a.shape == b.shape, k
        assert np.abs(a - b).max() <= 1e-13 * max(1.0, np.abs(b).max()), k
    # the frames are unit and orthogonal; theta_dot is the TE's normal velocity over the chord
    assert np.allclose(np.einsum("ij,ij->i", got.e_n, got.e_n), 1.0, atol=1e-14)
    assert np.abs(np.einsum("ij,ij->i", got.e_n, got.e_c)).max() < 1e-14
    c = np.linalg.norm(got.p_te - got.p_le, axis=1)
    assert np.allclose(got.theta_dot, -np.einsum("ij,ij->i", got.v_te - got.v_le, got.e_n) / c, rtol=1e-13)


def _ffrf_rig(kernel):
    import exudyn as exu

    from exuflap.rig.solver import strip_stations
    from exuflap.rig.stand import build_rig

    cfg = RunConfig().with_overrides({"aero.kernel": kernel})
    mbs = exu.SystemContainer().AddSystem()
    rig = build_rig(mbs, cfg, strip_stations(cfg))
    mbs.Assemble()
    return mbs, rig


def test_ffrf_strip_rows_and_loads_equal_the_numpy_path():
    """One moving, deformed state (random coordinates and rates) in two rigs: the compiled strip
    rows (and their row map B) and the frame force, torque and modal forces of the same strip
    loads, with load derivatives in Newton's matrix, equal the numpy path's to round-off."""
    rigs = {k: _ffrf_rig(k) for k in ("numpy", "compiled")}
    n_ode2 = len(rigs["numpy"][0].systemData.GetODE2Coordinates())
    rng = np.random.default_rng(11)
    state = [rng.normal(scale=s, size=n_ode2) for s in (1e-3, 1e-1, 10.0)]
    out = {}
    for k, (mbs, rig) in rigs.items():
        sd = mbs.systemData
        sd.SetODE2Coordinates(state[0])
        sd.SetODE2Coordinates_t(state[1])
        sd.SetODE2Coordinates_tt(state[2])
        w = rig.wings[0]
        assert (w._wing_kernels is not None) == (k == "compiled")
        if k == "numpy":       # load derivatives in Newton's matrix: their terms enter the forces too
            M, D = (np.random.default_rng(s).normal(size=(w.n_modes, w.n_modes)) for s in (1, 2))
        w.set_aero_matrices(M, D)
        rows = w.strip_rows(mbs)
        B = w._last_B.copy()
        f = np.random.default_rng(5).normal(size=(2, w.n, 3))
        w.apply_strip_loads(mbs, f[0], f[1], same_iterate=True)
        out[k] = (rows, B, np.asarray(mbs.GetLoadParameter(w.load_frame_force, "loadVector")),
                  np.asarray(mbs.GetLoadParameter(w.load_frame_torque, "loadVector")),
                  np.asarray(mbs.GetObjectParameter(w.modal_force_object, "forceVector")))
    assert np.abs(out["numpy"][0]).max() > 1.0           # a state that moves every row
    for a, b in zip(out["compiled"], out["numpy"]):
        assert np.abs(a - b).max() <= 1e-12 * np.abs(b).max()


@pytest.mark.slow
@pytest.mark.parametrize("induced", ["uniform", "lifting-line"])
def test_default_rig_case_equals_the_numpy_path(induced):
    """The default case (ffrf, implicit coupling with its aero Jacobian), one cycle: load cells,
    motor torque and tip twist with aero.kernel = 'compiled' within 1e-8 of their peak of the
    numpy path's (the same Newton iterates; measured 2e-11)."""
    from exuflap.simulate import simulate_columns

    cols = {k: simulate_columns(RunConfig().with_overrides({"aero.kernel": k, "aero.induced": induced,
                                                             "solver.cycles": 1.0}))
            for k in ("numpy", "compiled")}
    for key in ("loadcell_vertical_N", "loadcell_horizontal_N", "motor_torque_Nm", "tip_twist_deg"):
        a, b = np.asarray(cols["compiled"][key]), np.asarray(cols["numpy"][key])
        assert np.abs(a - b).max() <= 1e-8 * np.abs(b).max(), key


SPAR = {"structure.model": "spar", "wing.file": "wings/rect-ar558-spar-film.toml"}


def test_spar_section_states_and_node_forces_equal_the_numpy_path():
    """The spar wing's batched section states (Rodrigues node rotations, hat interpolation,
    section frames and rates) and its node forces of the same strip loads, one moving, twisted
    state in two rigs: compiled = numpy to round-off."""
    import exudyn as exu

    from exuflap.case import resolve
    from exuflap.rig.solver import strip_stations
    from exuflap.rig.stand import build_rig
    from exuflap.rig.wings import section_states

    out = {}
    for k in ("numpy", "compiled"):
        cfg = resolve(RunConfig().with_overrides({**SPAR, "aero.kernel": k}))
        mbs = exu.SystemContainer().AddSystem()
        rig = build_rig(mbs, cfg, strip_stations(cfg))
        mbs.Assemble()
        sd = mbs.systemData
        rng = np.random.default_rng(17)
        nq = len(sd.GetODE2Coordinates())
        sd.SetODE2Coordinates(rng.normal(scale=0.3, size=nq))       # rotations of ~0.5 rad
        sd.SetODE2Coordinates_t(rng.normal(scale=3.0, size=nq))
        sd.SetODE2Coordinates_tt(rng.normal(scale=300.0, size=nq))
        assert (rig.wings[0]._wing_kernels is not None) == (k == "compiled")
        st = section_states(rig.wings, mbs)
        w = rig.wings[1]
        f = np.random.default_rng(5).normal(size=(2, w.n, 3))
        w.apply_strip_loads(mbs, f[0], f[1], same_iterate=True)
        out[k] = [getattr(st, name) for name in FIELDS] + list(w._iterate) + [
            np.asarray(mbs.GetObjectParameter(w.load_object, "forceVector"))]
    for a, b in zip(out["compiled"], out["numpy"]):
        assert a.shape == b.shape
        assert np.abs(a - b).max() <= 1e-12 * max(1.0, np.abs(b).max())


@pytest.mark.slow
def test_spar_rig_case_equals_the_numpy_path():
    """The spar-and-film wing, half a cycle past the ramp: load cells and tip twist with the
    compiled section states and node forces within 1e-8 of their peak of the numpy path's."""
    from exuflap.case import resolve
    from exuflap.simulate import simulate_columns

    cols = {k: simulate_columns(resolve(RunConfig().with_overrides({**SPAR, "aero.kernel": k, "solver.cycles": 1.0})))
            for k in ("numpy", "compiled")}
    for key in ("loadcell_vertical_N", "loadcell_horizontal_N", "tip_twist_deg"):
        a, b = np.asarray(cols["compiled"][key]), np.asarray(cols["numpy"][key])
        assert np.abs(a - b).max() <= 1e-8 * np.abs(b).max(), key


def _uniform_case(n=40, seed=2):
    """Strips in every regime: angles from -60 to 60 deg, pitch rates and accelerations."""
    from exuflap.aero.kinematics import StripKinematics

    rng = np.random.default_rng(seed)
    U = 6.0
    a = np.radians(np.linspace(-60.0, 60.0, n))
    kin = StripKinematics(U * np.cos(a) + rng.normal(0, 0.5, n), U * np.sin(a), rng.normal(0, 20.0, n),
                          rng.normal(0, 5.0, n), rng.normal(0, 300.0, n))
    return kin, np.full(n, 0.19) * (1 + 0.1 * rng.random(n)), np.full(n, 0.027), U


@pytest.mark.parametrize("opts", [
    {}, {"lag": "filter"}, {"downwash": "w0"}, {"cross_flow": "swapped"}, {"blend_rad": 0.05},
    {"friction": "reynolds", "lag": "filter", "blend_rad": 0.02}, {"downwash": "w0", "induced": "lifting-line"},
    {"lag": "filter", "induced": "lifting-line", "blend_rad": 0.03}])
def test_mst_stall_strip_loads_equal_the_numpy_path(opts):
    """MST-Stall's compiled loads (strip_kernels) = flow_terms + section_loads to 1e-12 of the
    peak, every regime present: free and held regimes, the filter's steady start, its stepped
    memory (dt > 0 and dt = 0) and a given state, the lifting line's state; the switch angles
    and diagnostics too."""
    from exuflap.aero.finite_wing import StripGeometry
    from exuflap.aero.lag import FilterState
    from exuflap.aero.params import AeroOptions, AeroParams
    from exuflap.aero.strips import Flow, StripSet

    kin, c, w, U = _uniform_case()
    n = kin.n
    geo = None
    if opts.get("induced") == "lifting-line":
        y = np.concatenate([np.linspace(0.01, 0.5, n // 2), -np.linspace(0.01, 0.5, n // 2)])
        q = np.stack([0.05 + 0 * y, y, 0 * y], 1)
        geo = StripGeometry(q, np.tile([1.0, 0, 0], (n, 1)), np.tile([0, 0, 1.0], (n, 1)),
                            velocity=np.tile([0, 0, 1.0], (n, 1)))
    wings = ((0, n // 2), (n // 2, n)) if geo is not None else None
    sets = {k: StripSet(c, w, Flow(U, 1.225), 5.58, 4.0, 0.3, AeroParams(), AeroOptions(kernel=k, **opts), wings=wings)
            for k in ("numpy", "compiled")}
    assert sets["compiled"]._compiled is not None and sets["numpy"]._compiled is None
    states = [None]
    if opts.get("lag") == "filter" and geo is None:
        states += [FilterState(np.full(n, 0.1), np.full(n, 0.05), 1e-3), (np.full(n, 0.1), np.full(n, 0.05), 0.0),
                   np.linspace(-0.2, 0.2, n)]
    elif opts.get("lag") == "filter":
        states += [FilterState(np.full(n, 0.1), np.full(n, 0.05), 1e-3)]
    for state in states:
        free = {k: s.loads(kin, lag_state=state, geometry=geo) for k, s in sets.items()}
        assert set(np.unique(free["numpy"].regime)) == {0, 1, 2}, "every regime"
        hold = tuple(np.array(h) + 0.01 for h in free["numpy"].switch)       # regimes not the own
        held = {k: s.loads(kin, lag_state=state, hold=hold, geometry=geo) for k, s in sets.items()}
        # the lifting line's own compiled solve differs from LAPACK's by round-off (1e-12)
        tol = 1e-12 if geo is None else 1e-10
        for what in (free, held):
            a, b = what["compiled"], what["numpy"]
            assert np.array_equal(a.regime, b.regime)
            pairs = [(getattr(a, k), getattr(b, k)) for k in ("normal_N", "chordwise_N", "moment_le_Nm", "alpha_tot",
                                                               "alpha_eff", "gamma", "lag_input")]
            assert (a.lag_y is None) == (b.lag_y is None)
            if b.lag_y is not None:
                pairs.append((a.lag_y, b.lag_y))
            pairs += [(np.asarray(sa), np.asarray(sb)) for sa, sb in zip(a.switch, b.switch)]
            for x, y in pairs:
                assert np.abs(x - y).max() <= tol * np.abs(y).max()


def test_runs_without_numba():
    """The README's run command installs no numba: without it the wing models are found (their
    compiled twins are not imported), a run works, and asking for the compiled kernels is one
    error line naming the key (exit 2). numba is blocked in a fresh interpreter."""
    import subprocess
    import sys

    prog = ("import sys; sys.modules['numba'] = None\n"
            "from exuflap.rig.wings import model_names\n"
            "assert 'ffrf' in model_names() and 'spar' in model_names()\n"
            "from exuflap.cli import main\n"
            "sys.exit(main(sys.argv[1:]))\n")
    common = ["run", "--set", "solver.cycles=0.3", "--set", "solver.evaluate_cycles=0.1", "--set", "output.plots=false",
              "--set", "output.states=false"]
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        ok = subprocess.run([sys.executable, "-c", prog, *common, "--out", f"{tmp}/a"], capture_output=True, text=True,
                            timeout=300)
        assert ok.returncode == 0, ok.stderr[-2000:]
        bad = subprocess.run([sys.executable, "-c", prog, *common, "--set", "aero.kernel=compiled", "--out", f"{tmp}/b"],
                             capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2
    assert "aero.kernel" in bad.stderr and "Traceback" not in bad.stderr
