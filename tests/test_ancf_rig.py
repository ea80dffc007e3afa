"""The ANCF plate wing on the rig: the paper's pitch-20 case against the ffrf wing, the load-cell split.

The same plate wing (wings/rect-ar558.toml, the 6 mm balsa-like plate) as the linear floating
frame (ffrf: Craig-Bampton modes of the plate FE) and as the geometrically nonlinear ANCF
plate: the deformation of this case is moderate (tip deflection ~8 % of the span, tip twist
< 0.2 deg), so the two must agree. Both at the ANCF wing's step (1/1024 s): the comparison is
of the structure models, not of the steps (the ffrf wing's vertical amplitude at 1/256 s is
1.6 % above its own at 1/1024 s, docs/validation.md section 9). Half rig (the symmetric
case: the same loads, half the cost), 2 cycles, the last one evaluated.
"""
import numpy as np
import pytest

from pathlib import Path

from exuflap import simulate
from exuflap.results import cycle_stats
from exuflap.config import load_run
from exuflap.sweeps import load_sweep

RUNS = Path(__file__).resolve().parents[1] / "runs"

STEP = 0.0009765625


@pytest.fixture(scope="module")
def pitch20():
    """The default plate's two cases of runs/ancf-reference-sweep.toml (E 2.8 GPa, ffrf and
    ancf): the sweep file's first row of docs/validation.md section 9's table (a)."""
    _, _, flat, cases = load_sweep(RUNS / "ancf-reference-sweep.toml")
    assert len(cases) == 6 and flat["structure.model"] == ["ffrf", "ancf"]
    out = {}
    for over, cfg in cases:
        if over["wing.structure.plate.youngs_modulus_pa"] == 2.8e9:
            assert cfg.solver.step_s == STEP and cfg.rig.layout == "half" and cfg.motion.pitch_deg == 20.0
            out[over["structure.model"]] = (cfg, simulate.run(cfg).columns)
    return out


def _mean_amp(cfg, cols, key):
    mean, lo, hi = cycle_stats(cols["time_s"], cols[key], cfg.period_s, 1.0)
    return mean, 0.5 * (hi - lo)


def test_ancf_equals_ffrf_in_the_paper_pitch20_case(pitch20):
    """Mean load cells within 2 % (measured 0.1-0.2 %), vertical load-cell amplitude within 3 %
    (measured 1.9 %), tip deflection amplitude within 5 %: moderate deformation, linear modes
    still right."""
    (cf, f), (ca, a) = pitch20["ffrf"], pitch20["ancf"]
    for key in ("loadcell_vertical_N", "loadcell_horizontal_N"):
        mf, af = _mean_amp(cf, f, key)
        ma, aa = _mean_amp(ca, a, key)
        assert ma == pytest.approx(mf, rel=0.02), key
        if key == "loadcell_vertical_N":
            assert aa == pytest.approx(af, rel=0.03)
    _, df = _mean_amp(cf, f, "tip_deflection_m")
    _, da = _mean_amp(ca, a, "tip_deflection_m")
    assert da == pytest.approx(df, rel=0.05) and df > 0.05


def test_ancf_loadcell_is_aero_plus_inertial(pitch20):
    """Load cell = aerodynamic + inertial (-T^T M q_tt of the plate, from its own coordinates,
    and the mechanism's bodies), to the Newton tolerance (solver.relative_tolerance 1e-4 of the
    step's initial residual, which the zero start of the accelerations and multipliers makes
    large): 2e-3 of the peak force at every step. Measured: at most 1.04e-3 of the peak (a
    handful of steps above 5e-4, the median 1.8e-5); with the tolerance at 1e-5 at most 1.4e-4
    (the median 3e-6), so the gap is Newton's stopping error, not the model's (on Euler-parameter
    link nodes, before the Lie-group ones: 8.6e-4)."""
    cfg, c = pitch20["ancf"]
    for lc, aero, inert in (("loadcell_vertical_N", "lift_N", "inertial_vertical_N"),
                            ("loadcell_horizontal_N", "thrust_N", "inertial_horizontal_N")):
        resid = c[lc] - c[aero] - c[inert]
        peak = np.abs(c[lc]).max()
        assert np.abs(resid[1:]).max() < 2e-3 * peak, f"{lc}: max |lc - aero - inertial| {np.abs(resid).max()}"


def test_newton_terms_do_not_change_the_plate_wings_solution(monkeypatch):
    """The air's apparent mass and damping in Newton's matrix (the load object, for skins lighter
    than ADDED_MASS_RATIO x the air's apparent mass) cancel in every residual, so switched on for
    the 6 mm plate (which does without them) the solution stays the same. This plate's system
    has only constant mass matrices (ANCF plate, links on rotation-vector nodes), which Exudyn
    computes once unless told otherwise: with the load object's matrix written during the solve
    the terms did not cancel, and 1 cycle's mean vertical load cell moved by 19 %, the tip
    deflection's by 57 % (median difference 1.3e-2 of the peak; measured before the solver
    recomputed the mass matrix at every residual). Now: means within 0.2 % / 0.4 %, median 5e-4
    of the peak (Newton's stopping error from the start's large residuals; the periodic state of
    cycles 4-6 agrees to 2e-4)."""
    import exuflap.rig.wings.ancf as ancf

    cfg = load_run(str(RUNS / "paper-pitch20.toml"), {"structure.model": "ancf", "rig.layout": "half",
                                                      "solver.cycles": 1.0, "solver.step_s": STEP,
                                                      "output.plots": False, "output.states": False})
    off = simulate.run(cfg).columns
    monkeypatch.setattr(ancf, "ADDED_MASS_RATIO", 100.0)
    on = simulate.run(cfg).columns
    for key, tol in (("loadcell_vertical_N", 0.01), ("loadcell_horizontal_N", 0.01), ("tip_deflection_m", 0.02)):
        assert np.mean(on[key]) == pytest.approx(np.mean(off[key]), rel=tol), key
        assert np.median(np.abs(on[key] - off[key])) < 2e-3 * np.abs(off[key]).max(), key
