"""The aeroelastic coupling: strips on the Exudyn rig (issue 4, part 3).

Short runs (2 flap cycles, 1 ms steps) of the paper's rectangular wing; statistics over the last
cycle. Tolerances are stated in every assertion.
"""
import numpy as np
import pytest

from exuflap import simulate
from exuflap.config import RunConfig, load_run
from support import mean_and_amplitude

ROOT = __import__("pathlib").Path(__file__).resolve().parents[1]


def _cfg(**over):
    # Verification numerics (1 ms step, Newton tolerance 1e-6), not the faster run defaults:
    # these tests compare models and schemes at the solver's tolerance.
    base = {"solver.cycles": 2.0, "aero.strips": 12, "output.plots": False,
            "solver.step_s": 1e-3, "solver.relative_tolerance": 1e-6}
    base.update(over)
    return RunConfig().with_overrides(base)



@pytest.fixture(scope="module")
def rigid_sinusoid():
    cfg = _cfg(**{"structure.model": "rigid", "motion.drive": "sinusoid"})
    return cfg, simulate.run(cfg).columns


@pytest.fixture(scope="module")
def prescribed():
    cfg = _cfg(**{"structure.model": "none", "motion.drive": "sinusoid"})
    return cfg, simulate.run(cfg).columns


def test_rigid_wing_on_rig_equals_prescribed_analysis(rigid_sinusoid, prescribed):
    """A rigid wing on the rig, sinusoid drive = the prescribed rigid analysis (within 1 %)."""
    _assert_equals_prescribed(rigid_sinusoid, prescribed)


def _assert_equals_prescribed(rig_run, prescribed_run):
    """Mean and amplitude of lift and thrust within 1 % of the prescribed rigid analysis."""
    (cfg_r, rig), (cfg_p, pre) = rig_run, prescribed_run
    for key in ("lift_N", "thrust_N"):
        m_r, a_r = mean_and_amplitude(cfg_r, rig, key)
        m_p, a_p = mean_and_amplitude(cfg_p, pre, key)
        scale = max(abs(m_p), a_p)
        assert abs(m_r - m_p) < 0.01 * scale, f"{key} mean {m_r} vs prescribed {m_p} (1 % of {scale})"
        assert abs(a_r - a_p) < 0.01 * a_p, f"{key} amplitude {a_r} vs prescribed {a_p} (1 %)"


@pytest.mark.slow
def test_stiff_beam_wing_equals_prescribed_analysis(prescribed):
    """A beam wing 1000x stiffer than the default (first bending ~450 Hz) = rigid analysis, 1 %."""
    base = RunConfig().wing.structure.plate.youngs_modulus_pa
    cfg = _cfg(**{"structure.model": "beam", "motion.drive": "sinusoid",
                  "wing.structure.plate.youngs_modulus_pa": 1000.0 * base})
    _assert_equals_prescribed((cfg, simulate.run(cfg).columns), prescribed)


def test_loadcell_is_aero_plus_inertial(rigid_sinusoid):
    """Load cell = aerodynamic + inertial (-sum m a_cm, computed from the bodies' own states).

    The inertial part is computed independently of the load cell, so the identity holds to the
    Newton tolerance (relative 1e-6 of the residual), not by construction: 1e-5 of the peak force.
    """
    cfg, c = rigid_sinusoid
    for lc, aero, inert in (("loadcell_vertical_N", "lift_N", "inertial_vertical_N"),
                            ("loadcell_horizontal_N", "thrust_N", "inertial_horizontal_N")):
        resid = c[lc] - c[aero] - c[inert]
        peak = np.abs(c[lc]).max()
        assert np.abs(resid[1:]).max() < 1e-5 * peak, f"{lc}: max |lc - aero - inertial| {np.abs(resid).max()}"


def test_inertial_part_has_zero_cycle_mean(rigid_sinusoid):
    """In periodic motion the inertial force's cycle mean vanishes (< 0.2 % of its amplitude)."""
    cfg, c = rigid_sinusoid
    for key in ("inertial_vertical_N", "inertial_horizontal_N"):
        mean, amp = mean_and_amplitude(cfg, c, key)
        assert abs(mean) < 2e-3 * max(amp, 1e-9) + 1e-9, f"{key}: cycle mean {mean} vs amplitude {amp}"


def _main_harmonic(cfg, c, key):
    """Index of the dominant harmonic of the last cycle (1 = flapping frequency)."""
    T = cfg.period_s
    t = c["time_s"]
    sel = t >= t[-1] - T + 1e-12
    x = c[key][sel][:-1] if np.isclose(t[sel][0] + T, t[-1]) else c[key][sel]
    spec = np.abs(np.fft.rfft(x - x.mean()))
    return int(np.argmax(spec[1:8]) + 1)


def test_pitch0_vertical_at_flapping_frequency_horizontal_at_twice():
    """Paper Sec. 3.2, Fig. 4-a: at pitch 0 the vertical force's main frequency is f, the
    horizontal force's is 2 f (crank-rocker drive, rigid wing)."""
    cfg = _cfg(**{"structure.model": "rigid", "motion.pitch_deg": 0.0})
    c = simulate.run(cfg).columns
    assert _main_harmonic(cfg, c, "loadcell_vertical_N") == 1
    assert _main_harmonic(cfg, c, "loadcell_horizontal_N") == 2


@pytest.mark.slow
def test_implicit_and_iterative_agree_and_explicit_converges():
    """Flexible (beam) wing: implicit and the paper's iterative coupling agree within 0.5 %;
    explicit coupling's error against implicit shrinks as the step shrinks (first order).

    Model 'mst': with MST-Stall's dynamic band the default balsa wing falls into a torsional
    limit cycle at its first torsion mode (~68 Hz with the air's apparent mass), driven by the
    pitch-rate term of the band test (Eq. 18) switching strips in and out of the band; that
    self-excited, switching response is not a smooth solution to compare schemes on
    (docs/validation.md).
    """
    def run(coupling, h):
        cfg = _cfg(**{"structure.model": "beam", "solver.coupling": coupling, "solver.step_s": h,
                      "aero.model": "mst"})
        c = simulate.run(cfg).columns
        return cfg, c

    cfg_i, imp = run("implicit", 1e-3)
    cfg_t, itr = run("iterative", 1e-3)
    for key in ("loadcell_vertical_N", "loadcell_horizontal_N"):
        m_i, a_i = mean_and_amplitude(cfg_i, imp, key)
        m_t, a_t = mean_and_amplitude(cfg_t, itr, key)
        assert abs(a_t - a_i) < 0.005 * a_i, f"{key} amplitude implicit {a_i} iterative {a_t} (0.5 %)"
        assert abs(m_t - m_i) < 0.005 * a_i, f"{key} mean implicit {m_i} iterative {m_t} (0.5 % of amp)"
    errs = []
    for h in (2e-3, 5e-4):
        cfg_e, exp = run("explicit", h)
        cfg_r, ref = run("implicit", h)
        a_e = mean_and_amplitude(cfg_e, exp, "loadcell_vertical_N")[1]
        a_r = mean_and_amplitude(cfg_r, ref, "loadcell_vertical_N")[1]
        errs.append(abs(a_e - a_r) / a_r)
    assert errs[1] < 0.5 * errs[0], f"explicit error does not shrink with the step: {errs}"


def test_paper_run_files_load_and_default_case_is_pitch20():
    """runs/paper-pitch20.toml is the built-in default case; pitch00 differs only in pitch."""
    p20 = load_run(ROOT / "runs" / "paper-pitch20.toml")
    p00 = load_run(ROOT / "runs" / "paper-pitch00.toml")
    default = RunConfig()
    strip = lambda c: {**c.to_dict(), "wing": {**c.to_dict()["wing"], "file": None}}  # noqa: E731
    assert strip(p20) == strip(default)
    assert p00.motion.pitch_deg == 0.0
    assert strip(p00.with_overrides({"motion.pitch_deg": 20.0})) == strip(default)



def _run_coupled(cfg, **opts):
    from exuflap.coupling import StripCoupling
    from exuflap.rig.solver import simulate_rig

    cols, (_, mbs, _) = simulate_rig(cfg, StripCoupling(cfg, **opts), return_system=True)
    it = mbs.sys["dynamicSolver"].it
    return cols, it.newtonStepsCount, it.discontinuousIterationsCount


def test_aero_jacobian_changes_newton_iterations_not_results():
    """The strip loads' derivatives in Newton's matrix are cancelled in every residual: the same
    load-cell series as without them to 1e-5 of the largest load-cell force (the Newton
    tolerance is 1e-6 of the whole residual), the same tip deflection to 1e-5 of its peak, and
    at most 55 % of the Newton iterations (ffrf wing, 1.2 cycles, 2 ms steps, a fresh Jacobian
    every step in both). Measured: 549 against 1120 (0.49); with the modal derivatives alone,
    before the floating frame's motion was in them too, 685 (0.61)."""
    cfg = _cfg(**{"solver.cycles": 1.2, "solver.step_s": 2e-3})
    c0, n0, _ = _run_coupled(cfg, aero_jacobian=False)
    c1, n1, _ = _run_coupled(cfg, aero_jacobian=True)
    assert n1 < 0.55 * n0, f"Newton iterations {n1} (aero Jacobian) vs {n0} (plain)"
    f_peak = max(np.abs(c0["loadcell_vertical_N"]).max(), np.abs(c0["loadcell_horizontal_N"]).max())
    for key in ("loadcell_vertical_N", "loadcell_horizontal_N", "tip_deflection_m"):
        peak = f_peak if key.startswith("loadcell") else np.abs(c0[key]).max()
        assert np.abs(c1[key] - c0[key]).max() < 1e-5 * peak, f"{key}: max diff {np.abs(c1[key] - c0[key]).max()}"


def test_ffrf_jacobian_rows_are_the_generalized_forces_of_the_strip_forces():
    """The ffrf wing's aero-Jacobian rows (modal_force, and modal_forces of stacked copies, the
    same) are the generalized forces of the strip point forces on the Jacobian's modes (the
    modal coordinates, the floating frame's translations and rotations): the virtual power of
    the forces at the point velocities each mode gives (mode_row_changes), for arbitrary forces
    at a moving state. The frame rows are then the resultant and its moment about the frame's
    origin."""
    import exudyn as exu

    from exuflap.rig.solver import simulate_rig

    cfg = _cfg(**{"solver.cycles": 0.6, "solver.evaluate_cycles": 0.5, "solver.step_s": 2e-3})
    _, (_, mbs, rig) = simulate_rig(cfg, None, return_system=True)
    w = rig.wings[0]
    rows = w.strip_rows(mbs)
    n, dq = w.n, 1e-3
    d_vel, _ = w.mode_row_changes(dq)
    rng = np.random.default_rng(3)
    f = rng.normal(size=(4, 2, n, 3))                   # 4 copies of (f_le, f_te)
    Q = w.modal_forces(f[:, 0], f[:, 1])
    assert Q.shape == (4, w.n_modes) and d_vel.shape[0] == w.n_modes
    for c in range(4):
        assert np.allclose(Q[c], w.modal_force(f[c, 0], f[c, 1]), rtol=1e-12, atol=1e-12)
        fc = np.concatenate([f[c, 0], f[c, 1]])         # LE then TE points, as the rows
        power = np.einsum("mpi,pi->m", d_vel[:, :2 * n, 3:6], fc) / dq
        assert np.allclose(Q[c], power, rtol=1e-9, atol=1e-9 * np.abs(Q[c]).max())
    p0 = np.asarray(mbs.GetNodeOutput(w.node_rigid, exu.OutputVariableType.Position))
    R = np.asarray(mbs.GetNodeOutput(w.node_rigid, exu.OutputVariableType.RotationMatrix)).reshape(3, 3)
    assert np.abs(R - w.mount.rotation0).max() > 0.05     # the frame has turned: the rows differ from the reference
    fc = np.concatenate([f[0, 0], f[0, 1]])
    assert np.allclose(Q[0, -6:-3], fc.sum(0)) and np.allclose(Q[0, -3:], np.cross(rows[:2 * n, 0:3] - p0, fc).sum(0))


def test_extrapolated_regimes_fewer_resolves_same_cycle_means():
    """The first regime guess of a step extrapolated from the last accepted steps (quadratic
    through three) needs fewer re-solves than the predictor state's regimes. Both accept only self-consistent steps;
    where a strip's switch angle crosses a stall limit within a step, the held regimes of both
    neighbouring steps can be self-consistent, so the switch can move by one step: the cycle
    means agree to 0.5 % (measured 0.17 %; 12 strips per wing, 2 ms steps), not to the Newton
    tolerance. (The difference does not vanish with the step: 0.37 / 0.28 / 0.27 % at 1 / 0.5 /
    0.25 ms -- it is the held-regime scheme's freedom at a stall limit, not a time-step error.)"""
    cfg = _cfg(**{"solver.cycles": 1.2, "solver.step_s": 2e-3})
    c0, _, d0 = _run_coupled(cfg, predict_regimes=False)
    c1, _, d1 = _run_coupled(cfg, predict_regimes=True)
    assert d1 < 0.8 * d0, f"discontinuous iterations {d1} (extrapolated) vs {d0} (predictor state)"
    for key in ("loadcell_vertical_N", "loadcell_horizontal_N"):
        m0, m1 = mean_and_amplitude(cfg, c0, key)[0], mean_and_amplitude(cfg, c1, key)[0]
        amp = mean_and_amplitude(cfg, c0, key)[1]
        assert abs(m1 - m0) < 5e-3 * max(abs(m0), 0.01 * amp), f"{key} mean {m1} vs {m0}"


def test_accepted_steps_carry_the_loads_of_their_own_state():
    """Implicit coupling at the run defaults (1/256 s, Newton 1e-4; ffrf, MST-Stall, 20 strips):
    at every accepted step a fresh evaluation of the strips at the converged state (no regimes
    held) gives the same regimes as the held ones, and the same strip normal forces to 1e-12
    relative -- the re-solve of a step whose regimes changed really ran with the new regimes'
    loads. At least one step must have needed a re-solve, or the check proves nothing."""
    from exuflap.coupling import StripCoupling
    from exuflap.rig.solver import simulate_rig

    class Checked(StripCoupling):
        bad, steps = [], 0

        def record(self, mbs, t):
            if t > 0.0:
                held = self._last[0]
                fresh = self.evaluate(mbs, t)      # same state, same lag memory, nothing held
                scale = np.abs(held.normal_N).max() + 1e-30
                if (not np.array_equal(fresh.regime, held.regime)
                        or np.abs(fresh.normal_N - held.normal_N).max() > 1e-12 * scale):
                    self.bad.append(t)
                Checked.steps += 1
            return super().record(mbs, t)

    cfg = RunConfig().with_overrides({"solver.cycles": 1.0, "output.plots": False})
    _, (_, mbs, _) = simulate_rig(cfg, Checked(cfg), return_system=True)
    assert mbs.sys["dynamicSolver"].it.discontinuousIterationsCount > 0
    assert Checked.steps == round(cfg.end_time_s / cfg.solver.step_s)
    assert Checked.bad == [], f"steps whose loads are not their own state's: t = {Checked.bad[:5]}"


def test_newmark_and_generalized_alpha_agree_on_the_default_case():
    """solver.integrator: Newmark and generalized-alpha give the default case's mean load-cell
    forces within 1 % of each other (both second order; they differ in numerical damping)."""
    out = {}
    for integ in ("generalized-alpha", "newmark"):
        cfg = RunConfig().with_overrides({"solver.integrator": integ, "solver.step_s": 2e-3,
                                          "aero.strips": 10, "output.plots": False})
        cols = simulate.run(cfg).columns
        out[integ] = [mean_and_amplitude(cfg, cols, k)[0] for k in ("loadcell_vertical_N", "loadcell_horizontal_N")]
    for a, b in zip(out["generalized-alpha"], out["newmark"]):
        assert abs(a - b) < 0.01 * abs(a), f"mean load cell: generalized-alpha {a} vs Newmark {b}"


def test_jacobian_update_auto_is_every_step_where_the_residuals_carry_the_strip_loads():
    """solver.jacobian_update 'auto': a fresh Jacobian every step for the implicit coupling with
    the air on (its residuals evaluate the strips), on demand wind off, for the explicit and
    iterative couplings and for the ANCF plate (its model's solver default); the explicit
    values win. And it pays: the rigid wing on the rig, 1 cycle at the run defaults, needs at
    most 60 % of the on-demand Newton iterations (measured 784 against 1728 in 4 cycles)."""
    from exuflap.case import resolve
    from exuflap.rig.solver import jacobian_every_step

    base = RunConfig()
    coupling = object()        # any coupling without the aero Jacobian (a rigid-wing run's)
    assert jacobian_every_step(base, coupling)
    assert not jacobian_every_step(base, None)
    for over in ({"aero.model": "none"}, {"solver.coupling": "explicit"}, {"solver.coupling": "iterative"},
                 {"solver.jacobian_update": "on-demand"}):
        assert not jacobian_every_step(base.with_overrides(over), coupling), over
    assert jacobian_every_step(base.with_overrides({"aero.model": "none", "solver.jacobian_update": "every-step"}),
                               coupling)
    ancf = resolve(base.with_overrides({"structure.model": "ancf"}))
    assert ancf.solver.jacobian_update == "on-demand" and not jacobian_every_step(ancf, coupling)
    cfg = RunConfig().with_overrides({"structure.model": "rigid", "solver.cycles": 1.0, "aero.strips": 12,
                                      "output.plots": False})
    _, n_auto, _ = _run_coupled(cfg)
    _, n_demand, _ = _run_coupled(cfg.with_overrides({"solver.jacobian_update": "on-demand"}))
    assert n_auto < 0.6 * n_demand, (n_auto, n_demand)
