"""The lifting line's compiled kernels (``aero.kernel = "compiled"``, exuflap.aero.induced_compiled)
against the numpy path they replace: influence matrices, factorizations and solutions, strip
loads and a rig run agree to round-off; the key's bad input and a missing numba are told."""
import math

import numpy as np
import pytest

from exuflap.aero import induced as ind
from exuflap.aero import induced_compiled
from exuflap.aero.finite_wing import StripGeometry
from exuflap.aero.kinematics import StripKinematics
from exuflap.aero.lag import FilterState
from exuflap.aero.params import AeroOptions, AeroParams
from exuflap.aero.strips import Flow, StripSet
from exuflap.config import RunConfig
from exuflap.errors import UserError

# numba is part of the test install (README: .[test,dask,fast]); without it these tests fail
# rather than skip, as any other missing dependency would
AIR = np.array([6.0, 0.0, 0.0])


def _pair(n=10, beta=0.4, pitch=0.3, rate=3.0):
    from tests.test_aero_induced import flapped_pair
    g, c, w = flapped_pair(n, beta, pitch)
    return g, c, w, rate * g["v"]


def _layouts(n):
    """(chains, mirror) of the layouts the rig and the tests use: two wings, one wing with its
    mirror image, single-strip wings, and a wing split in three chains."""
    return [(((0, n), (n, 2 * n)), False), (((0, n),), True), ((), False), (((0, 3), (3, 4), (4, 2 * n)), False)]


def _rel(a, b):
    return float(np.abs(a - b).max() / np.abs(b).max())


def test_influence_matrices_equal_the_numpy_path():
    """Every layout, with and without strip velocities, a point on a leg (the core acts): the
    stacked [A^3/4 - own, A^n, A^c] agree to 1e-12 of their largest entry."""
    n = 10
    g, c, w, v = _pair(n)
    q_on_leg = g["q"].copy()
    q_on_leg[n] = g["q"][1] + 0.5 * w[1] * np.array([0.0, 1.0, 0.0])      # a left strip on a right leg
    for chains, mirror in _layouts(n):
        if mirror:
            cc, ww, geos = c[:n], w[:n], [StripGeometry(g["q"][:n], g["e_c"][:n], g["e_n"][:n], velocity=v[:n]),
                                          StripGeometry(g["q"][:n], g["e_c"][:n], g["e_n"][:n])]
        else:
            cc, ww = c, w
            geos = [StripGeometry(g["q"], g["e_c"], g["e_n"], velocity=v), StripGeometry(g["q"], g["e_c"], g["e_n"]),
                    StripGeometry(q_on_leg, g["e_c"], g["e_n"], velocity=v)]
        ref = ind.Horseshoes(cc, ww, chains=chains, mirror=mirror)
        fast = ind.Horseshoes(cc, ww, chains=chains, mirror=mirror, compiled=True)
        assert fast.compiled is not None and ref.compiled is None
        for geo in geos:
            a, b = fast.influence(geo, AIR).stacked, ref.influence(geo, AIR).stacked
            assert np.all(np.isfinite(a))
            assert _rel(a, b) < 1e-12, (chains, mirror)


def test_factorizations_and_solutions_equal_lapack():
    """Real and complex gains, one and several right-hand sides, real and complex: the compiled
    LU solutions agree with LAPACK's to 1e-11 (their own residual 1e-13); a singular system
    raises LinAlgError on both paths."""
    n = 10
    g, c, w, v = _pair(n)
    geo = StripGeometry(g["q"], g["e_c"], g["e_n"], velocity=v)
    ref = ind.Horseshoes(c, w, chains=((0, n), (n, 2 * n))).influence(geo, AIR)
    fast = ind.Horseshoes(c, w, chains=((0, n), (n, 2 * n)), compiled=True).influence(geo, AIR)
    rng = np.random.default_rng(7)
    gain = math.pi * c * rng.uniform(0.5, 1.0, 2 * n)
    rhs = rng.standard_normal((2 * n, 3))
    for gn in (gain, gain * (0.8 - 0.15j)):
        mat = np.eye(2 * n) - gn[:, None] * ref.collocation
        for r in (rhs[:, 0], rhs, rhs + 1j * rhs[:, ::-1]):
            x = fast.solve(gn, r)
            assert x.shape == np.shape(r)
            assert _rel(x, ref.solve(gn, r)) < 1e-11
            assert _rel(mat @ x, np.asarray(r)) < 1e-13
    singular = ind.Influence(np.vstack([np.eye(3), np.zeros((6, 3))]), induced_compiled.kernels())
    for infl in (singular, ind.Influence(singular.stacked)):
        with pytest.raises(np.linalg.LinAlgError, match="singular"):
            infl.solve(np.ones(3), np.ones(3))


def _strip_case(n=10):
    g, c, w, v = _pair(n)
    U = 6.0
    rel = np.array([U, 0.0, 0.0]) - v
    m = 2 * n
    rng = np.random.default_rng(11)
    kin = StripKinematics(np.einsum("ij,ij->i", rel, g["e_c"]), np.einsum("ij,ij->i", rel, g["e_n"]),
                          rng.normal(0.0, 20.0, m), rng.normal(0.0, 5.0, m), rng.normal(0.0, 300.0, m))
    return kin, StripGeometry(g["q"], g["e_c"], g["e_n"], velocity=v), c, w, U


@pytest.mark.parametrize("model, blend", [("mst", 0.0), ("mst-stall", 0.0), ("mst-stall", 0.05)])
@pytest.mark.parametrize("lag, start", [("fixed-k", False), ("filter", False), ("filter", True)])
def test_strip_loads_equal_the_numpy_path(model, blend, lag, start):
    """StripSet.loads with aero.kernel 'compiled' = 'numpy' to 1e-11 of the peak: free and held
    regimes (MST-Stall's tips separate here: the compiled solve eliminates the strips that shed
    a given circulation; with a blended switch some shed a weighted one), the filter's memory
    and its steady start, a reused influence and the aero Jacobian's tiled copies."""
    kin, geo, c, w, U = _strip_case()
    n = kin.n // 2
    sets = {k: StripSet(c, w, Flow(U, 1.225), 5.58, 4.0, 0.3, AeroParams(),
                        AeroOptions(model=model, lag=lag, induced="lifting-line", kernel=k, blend_rad=blend),
                        wings=((0, n), (n, 2 * n)))
            for k in ("numpy", "compiled")}
    state = FilterState(np.full(kin.n, 0.1), np.full(kin.n, 0.05), 1e-3) if lag == "filter" and not start else None
    free = {k: s.loads(kin, lag_state=state, geometry=geo) for k, s in sets.items()}
    if model == "mst-stall":
        assert np.any(free["numpy"].regime == 2), "some strips separate"
        from exuflap.aero import mst_stall
        wt = mst_stall.circulation_weight(free["numpy"].switch, AeroParams(), sets["numpy"].options)
        # sharp switches: separated strips shed a given circulation (eliminated); blended: weighted
        assert np.any(wt == 0.0) if blend == 0.0 else np.any((wt > 0.0) & (wt < 0.5))
    hold = tuple(None if h is None else np.array(h) for h in free["numpy"].switch)
    nudged = StripGeometry(geo.quarter_chord + 1e-6, geo.e_c, geo.e_n, velocity=geo.velocity)   # reused
    held = {k: s.loads(kin, lag_state=state, hold=hold, geometry=nudged) for k, s in sets.items()}
    tk = StripKinematics(*(np.tile(getattr(kin, f), 2) for f in ("V_x", "v_n_le", "v_n_le_dot", "theta_dot",
                                                                  "theta_ddot")))
    tstate = None if state is None else FilterState(np.tile(state.y, 2), np.tile(state.alpha, 2), state.dt)
    thold = tuple(None if h is None else np.tile(h, 2) for h in hold)
    tiled = {k: s.tiled(2).loads(tk, lag_state=tstate, hold=thold, geometry=geo) for k, s in sets.items()}
    for what in (free, held, tiled):
        a, b = what["compiled"], what["numpy"]
        assert np.array_equal(a.regime, b.regime)
        for name in ("normal_N", "chordwise_N", "moment_le_Nm", "alpha_eff", "lag_input"):
            assert _rel(getattr(a, name), getattr(b, name)) < 1e-11, name


@pytest.mark.slow
@pytest.mark.parametrize("lag", ["fixed-k", "filter"])
def test_rig_run_equals_the_numpy_path(lag):
    """The rig case with rigid wings and the lifting line, one cycle, both lags: load cells and
    motor torque with the compiled kernels within 1e-8 of their peak of the numpy path's
    (Newton converges to the same iterates; measured 1e-11), and the key is recorded in
    summary.json's options."""
    from exuflap import simulate

    cols = {}
    for k in ("numpy", "compiled"):
        cfg = RunConfig().with_overrides({"aero.induced": "lifting-line", "aero.kernel": k, "solver.cycles": 1.0,
                                          "aero.lag": lag, "structure.model": "rigid", "output.plots": False})
        res = simulate.run(cfg)
        cols[k] = res.columns
        assert res.options["kernel"] == k
    for key in ("loadcell_vertical_N", "loadcell_horizontal_N", "motor_torque_Nm"):
        a, b = np.asarray(cols["compiled"][key]), np.asarray(cols["numpy"][key])
        assert _rel(a, b) < 1e-8, key


def test_numba_version_is_recorded():
    """summary.json's versions (and ``exuflap --version``) name the numba the compiled kernels
    run on."""
    import numba

    import exuflap
    from exuflap.api import version_text

    assert exuflap.versions()["numba"] == numba.__version__
    assert f"numba {numba.__version__}" in version_text()


def test_kernel_key_bad_input(monkeypatch):
    """An unknown value names the key and the allowed values; 'compiled' without a working numba
    says why and what to install (no traceback: a UserError); Horseshoes(compiled=True) likewise."""
    with pytest.raises(UserError, match=r"aero\.kernel.*'numpy', 'compiled'"):
        RunConfig().with_overrides({"aero.kernel": "cython"})
    with pytest.raises(ValueError, match="kernel.*'numpy', 'compiled'"):
        AeroOptions(kernel="cython")
    from exuflap import aero_config

    cfg = RunConfig().with_overrides({"aero.induced": "lifting-line", "aero.kernel": "compiled"})
    with monkeypatch.context() as m:
        m.setattr(induced_compiled, "available", lambda: False)
        with pytest.raises(UserError, match=r"aero\.kernel.*not installed.*exuflap\[fast\]"):
            aero_config.aero_inputs_from_config(cfg)
        # the uniform model too: the section states and load application compile with it
        with pytest.raises(UserError, match=r"aero\.kernel.*not installed"):
            aero_config.aero_inputs_from_config(RunConfig().with_overrides({"aero.kernel": "compiled"}))
    # installed, but it will not import (e.g. a numba that refuses this numpy): its reason told
    monkeypatch.setattr(induced_compiled, "kernels", lambda: None)
    monkeypatch.setattr(induced_compiled, "unavailable_reason", lambda: "Numba needs NumPy 2.3 or less")
    with pytest.raises(UserError, match=r"aero\.kernel.*cannot be imported.*NumPy 2\.3.*exuflap\[fast\]"):
        aero_config.aero_inputs_from_config(cfg)
    # the air off: no strip evaluations, the key asks for nothing
    aero_config.aero_inputs_from_config(RunConfig().with_overrides({"aero.kernel": "compiled", "aero.model": "none"}))
    with pytest.raises(RuntimeError, match="numba"):
        ind.Horseshoes(np.ones(3), np.ones(3), compiled=True)
