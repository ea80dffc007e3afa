"""The committed UVLM reference (benchmarks/uvlm: PteraSoftware 5.1, rigid flat plates) and
exuflap's uniform MST against it.

The reference is checked without PteraSoftware, by physics it must obey: the issue-15 case
ranges, a periodic last cycle, zero mean lift of an up-down symmetric motion, the steady
lift slope and span efficiency of a rectangular wing, and finite-wing plunge thrust below
Garrick's 2-D value. The comparison with exuflap (benchmarks/uvlm/compare_exuflap.py, fixed-k
lag, 20 strips) is a recorded figure with a tolerance: a kernel change that moves it shows
here (the README of benchmarks/uvlm has the table and the commands).
"""
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.special import hankel2

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks" / "uvlm"))

import compare_exuflap as ce  # noqa: E402
import static_offset as so  # noqa: E402

CASES = ce.load_cases()
BY_ID = {c["case_id"]: c for c in CASES}
UNSTEADY = [c for c in CASES if c["kind"] != "steady"]


def theodorsen(k):
    h1, h0 = hankel2(1, k), hankel2(0, k)
    return h1 / (h1 + 1j * h0)


def test_case_table_covers_the_issue_ranges():
    flap = [c for c in UNSTEADY if c["kind"] == "flap"]
    plunge = [c for c in UNSTEADY if c["kind"] == "plunge"]
    assert len(UNSTEADY) >= 10 and len(flap) >= 6 and len(plunge) >= 3
    k = [c["reduced_frequency"] for c in UNSTEADY]
    assert min(k) == pytest.approx(0.1, abs=0.01) and max(k) == pytest.approx(0.5, abs=0.01)
    amp = [c["flap_amplitude_deg"] for c in flap]
    assert min(amp) <= 5.0 and max(amp) >= 35.0
    pitch = [c["pitch_deg"] for c in UNSTEADY]
    assert min(pitch) == 0.0 and max(pitch) == 15.0
    ar = [c["aspect_ratio"] for c in UNSTEADY]
    assert min(ar) == 4.0 and max(ar) == 8.0
    # the paper's wing is there: AR 5.58, half span 0.54 m, 6 m/s, 4 Hz
    paper = [c for c in flap if c["half_span_m"] == pytest.approx(0.54) and c["frequency_hz"] == 4.0]
    assert paper and all(c["speed_m_s"] == 6.0 for c in paper)
    for c in CASES:   # k = pi f c / U, AR = 2 b / c as recorded
        assert c["reduced_frequency"] == pytest.approx(math.pi * c["frequency_hz"] * c["chord_m"] / c["speed_m_s"], rel=1e-5)
        assert c["aspect_ratio"] == pytest.approx(2 * c["half_span_m"] / c["chord_m"], rel=1e-5)


def test_every_case_is_resolved_periodic_and_on_consistent_axes():
    for c in UNSTEADY:
        # base resolution of the extrapolation (README), its steps, chordwise and spanwise
        # panels each doubled once; the extrapolation corrects, it does not make the figure
        assert c["chordwise_panels"] >= 6 and c["spanwise_panels"] >= 16 and c["steps_per_cycle"] >= 48, c["case_id"]
        assert c["wake"] == "prescribed" and c["extrapolation"].startswith("richardson")
        # CT on the scale of its parts: a net-drag case (F2) is a small difference of two
        ct_scale = max(abs(c["CT_mean"]), (c["CL_mean"] ** 2 + c["CL1_amp"] ** 2 / 2) / (math.pi * c["aspect_ratio"]))
        for o, scale in (("CT_mean", ct_scale), ("CL1_amp", c["CL1_amp"])):
            total = sum(c[f"{o}_change_{p}"] for p in ("steps", "chordwise", "spanwise"))
            assert total == pytest.approx(c[o] - c[f"{o}_base"], abs=2e-5 * scale)   # 6 digits in the file
            assert abs(total) < 0.15 * scale, (c["case_id"], o)
        # the cycle before the last one gives the same loads: the start-up has died out
        assert c["CT_mean_base"] == pytest.approx(c["CT_mean_prev"], abs=5e-3 * ct_scale), c["case_id"]
        assert c["CL_mean_base"] == pytest.approx(c["CL_mean_prev"], abs=5e-3 * max(abs(c["CL_mean"]), c["CL1_amp"]))
        assert c["CL1_amp_base"] == pytest.approx(c["CL1_amp_prev"], rel=5e-3), c["case_id"]
    # own projection of the panel forces == PteraSoftware's wind axes (x upstream, z down)
    assert max(c["axes_check"] for c in CASES) < 1e-9


def test_timeseries_and_table_agree():
    import csv

    with open(ce.HERE / "uvlm_timeseries.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    for c in UNSTEADY:
        r = [x for x in rows if x["case_id"] == c["case_id"]]
        assert len(r) == int(c["steps_per_cycle"])
        cl = np.array([float(x["CL"]) for x in r])
        ct = np.array([float(x["CT"]) for x in r])
        wt = 2 * math.pi * np.array([float(x["t_over_T"]) for x in r])
        # the series starts at a whole number of periods: the phase is against sin(omega t)
        m, a, ph = ce.harmonics(cl, wt)    # the series is the base (medium) run's last cycle
        assert m == pytest.approx(c["CL_mean_base"], rel=1e-4, abs=1e-6)
        assert a == pytest.approx(c["CL1_amp_base"], rel=1e-4)
        assert ph == pytest.approx(c["CL1_phase_deg_base"], abs=0.01)
        assert ct.mean() == pytest.approx(c["CT_mean_base"], rel=1e-4, abs=1e-7)


def test_section_loads_integrate_to_the_wing_loads():
    """uvlm_span.csv: the wing's CT and mean CL are the sums of the section values (per unit
    span / (q c)) times the strip widths dy/b (both wings on S = 2 b c), the widths fill the
    half span, and the thrust is tip-weighted in flapping, not in plunge (the issue's premise)."""
    span = ce.load_span()
    for c in CASES:
        s = span[c["case_id"]]
        y, dy = s[:, 0], s[:, 4]
        assert dy.sum() == pytest.approx(1.0, abs=1e-5) and np.all(np.diff(y) > 0)
        for col, key in ((3, "CT_mean_base"), (1, "CL_mean_base")):
            scale = max(abs(c[key]), 1e-3 * c["CL1_amp"], 1e-5)
            assert float(np.sum(s[:, col] * dy)) == pytest.approx(c[key], abs=2e-4 * scale), (c["case_id"], key)
    for cid in ("F3", "F5", "H1", "H3"):
        inner, outer = ce.span_halves(span[cid][:, 0], span[cid][:, 4], span[cid][:, 3])
        share = outer / (inner + outer)
        assert (share > 0.7) if BY_ID[cid]["kind"] == "flap" else (share < 0.5), (cid, share)


def test_up_down_symmetric_motion_has_no_mean_lift():
    """Zero pitch, zero flap mean: the motion half a period later is the mirror image in z."""
    sym = [c for c in UNSTEADY if c["pitch_deg"] == 0.0 and c["flap_mean_deg"] == 0.0]
    assert len(sym) >= 3
    for c in sym:
        assert abs(c["CL_mean"]) < 2e-3 * c["CL1_amp"], c["case_id"]


def test_steady_lift_slope_and_span_efficiency():
    """Rectangular AR 5.58 flat plate at 5 deg: the lifting-surface slope lies below the
    elliptic lifting-line value 2 pi AR / (AR + 2) and within 7 % below Helmbold's; the induced
    drag CDi = CL^2 / (pi AR e) has a span efficiency below the elliptic wing's 1 and near a
    rectangular wing's lifting-line 0.97-0.99 (the extrapolated value; the base run's
    near-field Kutta-Joukowski drag gives 1.005). A lifting surface's slope lies below the
    lifting-line ones (7 % below Helmbold's here)."""
    s = BY_ID["S1"]
    ar = s["aspect_ratio"]
    slope = s["CL_mean"] / math.radians(s["pitch_deg"])
    helmbold = 2 * math.pi * ar / (2 + math.sqrt(ar * ar + 4))
    assert slope < 2 * math.pi * ar / (ar + 2)
    assert 0.9 * helmbold < slope < 0.95 * helmbold
    e = s["CL_mean"] ** 2 / (math.pi * ar * -s["CT_mean"])
    assert 0.96 < e < 1.0


def test_plunge_thrust_below_garrick_and_above_the_quasi_steady_finite_wing():
    """Zero-pitch plunge: Garrick's 2-D thrust 4 pi k^2 (h0/c)^2 |C(k)|^2 is the infinite-span
    limit; a finite wing's induced angle lowers it, at most as much as the steady finite-wing
    factor squared, (AR/(AR+2))^2 (the shed wake of a finite wing lags less than 2-D)."""
    cases = [c for c in UNSTEADY if c["kind"] == "plunge" and c["pitch_deg"] == 0.0]
    assert len(cases) >= 2
    for c in cases:
        k, h = c["reduced_frequency"], c["plunge_amplitude_m"] / c["chord_m"]
        garrick = 4 * math.pi * k * k * h * h * abs(theodorsen(k)) ** 2
        ratio = c["CT_mean"] / garrick
        ar = c["aspect_ratio"]
        assert (ar / (ar + 2)) ** 2 < ratio < 1.0, (c["case_id"], ratio)


# exuflap (MST, aero.induced uniform, fixed-k, 20 strips) minus UVLM, relative (README table):
# CL mean (for zero-pitch cases against the first-harmonic lift), CL1 amplitude, CT mean.
RECORDED = {
    "S1": (+0.127, math.nan, -0.251),
    "F1": (+0.023, +0.163, +0.650),
    "F2": (+0.048, +0.173, +1.737),
    "F3": (+0.043, +0.087, +0.365),
    "F4": (-0.008, +0.039, +0.380),
    "F5": (-0.000, +0.155, +0.428),
    "F6": (+0.015, -0.069, +0.262),
    "F7": (+0.066, +0.150, -0.172),
    "F8": (+0.043, +0.037, +0.395),
    "H1": (-0.000, +0.046, +0.038),
    "H2": (+0.039, +0.001, -0.107),
    "H3": (-0.000, -0.053, -0.064),
    "H4": (+0.054, +0.066, -0.301),
}


def _tol(recorded):
    return 0.01 + 0.01 * abs(recorded)   # F2's +174 % is a small net drag's difference (README)


_ROWS = {}


def _compared(case_id):
    if case_id not in _ROWS:
        _ROWS[case_id] = ce.compare([BY_ID[case_id]], lags=("fixed-k",))[0]
    return _ROWS[case_id]


@pytest.mark.parametrize("case_id", sorted(RECORDED))
def test_uniform_mst_against_uvlm_recorded(case_id):
    row = _compared(case_id)
    cl, cl1, ct = RECORDED[case_id]
    assert row["CL_mean_err"] == pytest.approx(cl, abs=_tol(cl))
    if not math.isnan(cl1):
        assert row["CL1_amp_err"] == pytest.approx(cl1, abs=_tol(cl1))
    assert row["CT_mean_err"] == pytest.approx(ct, abs=_tol(ct))


def test_uniform_mst_flapping_thrust_excess_and_plunge_agreement():
    """The issue-15 pattern, from the same comparison: mean lift close, first-harmonic lift
    within 20 %, mean thrust of every thrust-producing flapping case 25-70 % too high, the
    thrust of zero-pitch plunge within 10 %."""
    rows = {c["case_id"]: _compared(c["case_id"]) for c in UNSTEADY}
    assert all(abs(r["CL_mean_err"]) < 0.08 and abs(r["CL1_amp_err"]) < 0.2 for r in rows.values())
    flap = [r for r in rows.values() if r["kind"] == "flap" and BY_ID[r["case_id"]]["CT_mean"] > 0]
    assert len(flap) >= 5 and all(0.25 < r["CT_mean_err"] < 0.7 for r in flap)
    plunge = [r for r in rows.values() if r["kind"] == "plunge" and BY_ID[r["case_id"]]["pitch_deg"] == 0]
    assert len(plunge) >= 2 and all(abs(r["CT_mean_err"]) < 0.1 for r in plunge)


# the unsteady solver at rest against the steady solver (uvlm_static.csv, run_uvlm.py static),
# offset in mean lift per wing, extrapolated (benchmarks/uvlm/static_offset.py): recorded
STATIC_CL_OFFSET = {"R-F3": 0.084, "R-F1": 0.081, "R-F2": 0.090, "R-F6": 0.076, "R-F7": 0.070, "R-H4": 0.112}


def test_unsteady_solver_at_rest_lifts_more_than_its_steady_solver():
    """A wing at rest has one lift. PteraSoftware's unsteady solver with the wing at rest (a
    plunge of 1e-7 chords, the case's wing, pitch, frequency and resolutions) gives it 7-11 % more
    than the package's steady solver on the same wing (recorded per wing, +-0.5 points), and the
    difference grows with chordwise panels (6 -> 12: the unsteady solver's lift +1.5 .. +1.9 %,
    the steady solver's +0.1 %), so the extrapolation doubles it: an offset of the reference's
    unsteady solver. The steady solver is the one an independent lattice confirms (S1 against
    test_aero_induced.lifting_surface_slope, within 1 %)."""
    rows = so.load_static()
    off = so.offsets(rows)
    for sid, want in STATIC_CL_OFFSET.items():
        o = off[sid]
        assert o["dCL"] / o["CL_steady"] == pytest.approx(want, abs=0.005), (sid, o["dCL"] / o["CL_steady"])
        assert o["dCT"] < 0.0                       # and more induced drag with it
        run = {(r["solver"], r["resolution"]): r["CL_mean"] for r in rows if r["static_id"] == sid}
        grow_u = run["unsteady", "medium-nc12"] / run["unsteady", "medium"] - 1.0
        grow_s = run["steady", "medium-nc12"] / run["steady", "medium"] - 1.0
        assert 0.01 < grow_u < 0.025 and abs(grow_s) < 0.002, (sid, grow_u, grow_s)
    # the steady solver is the independent lattice's lifting surface
    from tests.test_aero_induced import lifting_surface_slope
    s1 = BY_ID["S1"]
    a = math.radians(s1["pitch_deg"])
    cla = [lifting_surface_slope(s1["aspect_ratio"], n, 6, planform="rectangular") for n in (20, 40)]
    assert s1["CL_mean"] == pytest.approx((2.0 * cla[1] - cla[0]) * math.sin(a) * math.cos(a), rel=0.01)
    assert off["R-F3"]["CL_steady"] == pytest.approx(s1["CL_mean"], rel=1e-6)


def test_small_oscillations_keep_the_solvers_lift_at_rest():
    """The pitched small-amplitude cases' mean lift is the unsteady solver's lift at rest (H2,
    plunge h0/c 0.1: +0.3 %; F7, flap 5 deg: -0.6 %; H4, plunge h0/c 0.5 at k 0.1: -0.1 %), not
    its steady solution: the mean of an oscillation adds nothing of that size (second order:
    (alpha_h)^2 ~ 0.7 %), so the reference's excess over the steady solver is the offset."""
    off = so.offsets()
    for cid, sid in (("H2", "R-F3"), ("F7", "R-F7"), ("H4", "R-H4")):
        assert BY_ID[cid]["CL_mean"] == pytest.approx(off[sid]["CL_rest"], rel=0.01), cid
        assert BY_ID[cid]["CL_mean"] / off[sid]["CL_steady"] - 1.0 > 0.04
