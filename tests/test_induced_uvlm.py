"""Issue 15's goal as recorded figures: exuflap's prescribed analysis with the lifting line
(aero.induced = "lifting-line", mst-spec 10) and with the uniform option against the 3-D UVLM
reference of benchmarks/uvlm/uvlm_cases.csv (PteraSoftware, rigid rectangular plates, attached,
full suction, no friction; its own convergence study and extrapolation).

Like with like (benchmarks/uvlm/compare_exuflap.py): MST, eta_s = 1, no friction, no camber,
stall limits +-89 deg, sinusoid drive, 20 strips per wing, fixed-k lag (stateless: one cycle at
64 steps gives the harmonics exactly). Errors: (exuflap - UVLM) / |UVLM|; a mean lift near zero
(|CL| < 0.1 CL1) against CL1, a mean thrust near zero (|CT| < 0.1 of the induced-drag scale
(CL^2 + CL1^2/2)/(pi AR)) against that scale (the reference's own rules).
"""
import csv
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from exuflap import simulate
from exuflap.config import RunConfig

CSV = Path(__file__).resolve().parents[1] / "benchmarks" / "uvlm" / "uvlm_cases.csv"
sys.path.insert(0, str(CSV.parent))

import static_offset as so  # noqa: E402

# the lifting line's misses of the 10 % goal, (case, figure): recorded error (mst-spec 10.7,
# 10.9): k = 0.5 first harmonics (the 2-D one-pole lag C'_inf is 6-7 % below Theodorsen at
# k = 0.5, mst-spec 6.4; the UVLM's oscillating lift carries its solver's offset, below), and
# the net-drag pitched cases, whose thrust is the mean lift's induced drag less a small
# flapping thrust: the UVLM's unsteady solver gives a wing at rest 7-11 % more lift and 9-14 %
# more drag than its steady solver (uvlm_static.csv); against the reference less that offset
# they are within 2.5 % (test_against_the_reference_less_its_static_offset). F2's CT is 7 % of
# its drag scale, its UVLM corrections +-45 %.
MISSES = {("F2", "CT"): 0.603, ("F6", "CL1"): -0.126, ("F7", "CT"): 0.112, ("H3", "CL1"): -0.105,
          ("H4", "CT"): 0.177}
# the uniform option's known flapping-thrust excess (thrust-producing flapping cases)
UNIFORM_CT = {"F1": 0.650, "F3": 0.365, "F4": 0.380, "F5": 0.428, "F6": 0.262, "F8": 0.395}


def _cases():
    with open(CSV, newline="") as fh:
        rows = list(csv.DictReader(fh))
    text = ("case_id", "kind", "spanwise_spacing", "wake", "extrapolation")
    return [{k: (v if k in text else float(v)) for k, v in r.items()} for r in rows]


def _run(case, induced):
    steady = case["kind"] == "steady"
    f = case["frequency_hz"] if not steady else 1.0
    cfg = RunConfig().with_overrides({
        "wing.half_span_m": case["half_span_m"], "wing.chord_m": case["chord_m"], "wing.root_offset_m": 0.0,
        "wing.aero.eta_s": 1.0, "wing.aero.cd_friction": 0.0, "wing.aero.alpha0_deg": 0.0, "wing.aero.cm_ac": 0.0,
        "wing.aero.alpha_stall_max_deg": 89.0, "wing.aero.alpha_stall_min_deg": -89.0,
        "flow.speed_m_s": case["speed_m_s"], "flow.density_kg_m3": case["density_kg_m3"],
        "motion.kind": "plunge" if case["kind"] == "plunge" else "flap", "motion.drive": "sinusoid",
        "motion.frequency_hz": f, "motion.pitch_deg": case["pitch_deg"], "motion.wing_pitch_deg": 0.0,
        "motion.flap_mean_deg": case["flap_mean_deg"], "motion.flap_amplitude_deg": case["flap_amplitude_deg"],
        "motion.plunge_amplitude_m": case["plunge_amplitude_m"],
        "aero.model": "mst", "aero.lag": "fixed-k", "aero.strips": 20, "aero.induced": induced,
        "structure.model": "none", "solver.cycles": 1.0, "solver.evaluate_cycles": 1.0,
        "solver.step_s": 1.0 / f / 64, "output.plots": False})
    cols = simulate.run(cfg).columns
    cl, ct = np.asarray(cols["CL"])[:-1], np.asarray(cols["CT"])[:-1]
    wt = 2.0 * math.pi * f * np.asarray(cols["time_s"])[:-1]
    cl1 = math.hypot(2.0 * np.mean(cl * np.cos(wt)), 2.0 * np.mean(cl * np.sin(wt)))
    return cl.mean(), cl1, ct.mean()


def _errors(case, got):
    cl, cl1, ct = got
    ref_l = case["CL1_amp"] if abs(case["CL_mean"]) < 0.1 * case["CL1_amp"] else abs(case["CL_mean"])
    scale = (case["CL_mean"] ** 2 + case["CL1_amp"] ** 2 / 2) / (math.pi * case["aspect_ratio"])
    ref_t = scale if abs(case["CT_mean"]) < 0.1 * scale else abs(case["CT_mean"])
    out = {"CL": (cl - case["CL_mean"]) / ref_l, "CT": (ct - case["CT_mean"]) / ref_t}
    if case["CL1_amp"] > 0.0:
        out["CL1"] = (cl1 - case["CL1_amp"]) / case["CL1_amp"]
    return out


@pytest.fixture(scope="module")
def table():
    return {c["case_id"]: (c, _errors(c, _run(c, "lifting-line")), _errors(c, _run(c, "uniform")))
            for c in _cases()}


@pytest.mark.slow
def test_lifting_line_within_ten_percent_of_the_uvlm(table):
    """With the lifting line, mean lift, first-harmonic lift and mean thrust are within 10 % of
    the UVLM in every case and figure but the recorded misses (pinned to +-1.5 points), among
    them every thrust-producing flapping case's thrust (the uniform option: +26 .. +65 %)."""
    assert len(table) >= 13, "the reference has 13 cases"
    for cid, (case, ll, _) in table.items():
        for fig, err in ll.items():
            if (cid, fig) in MISSES:
                assert err == pytest.approx(MISSES[cid, fig], abs=0.015), f"{cid} {fig}: {100 * err:+.1f} %"
            else:
                assert abs(err) <= 0.10, f"{cid} {fig}: lifting line {100 * err:+.1f} % of the UVLM"
    for cid in UNIFORM_CT:
        case = table[cid][0]
        assert case["kind"] == "flap" and case["CT_mean"] > 0.0
        assert abs(table[cid][1]["CT"]) <= 0.10, f"{cid}: flapping thrust with the lifting line"


@pytest.mark.slow
def test_uniform_option_known_excess(table):
    """The uniform option's recorded flapping-thrust excess (issue 15: +43 .. +58 % reported;
    here +26 .. +65 %, pinned to +-1.5 points) and its steady lift +12.7 % (2 pi AR/(AR+2)
    against a lifting surface), both gone with the lifting line (S1 within 2 %)."""
    for cid, want in UNIFORM_CT.items():
        assert table[cid][2]["CT"] == pytest.approx(want, abs=0.015), cid
    assert table["S1"][2]["CL"] == pytest.approx(0.127, abs=0.01)
    assert abs(table["S1"][1]["CL"]) < 0.02 and abs(table["S1"][1]["CT"]) < 0.02


# the lifting line against the reference less its wing's static offset (mst-spec 10.9):
# recorded (case: mean-lift error, mean-thrust error on the case table's scale), +-1.5 points
LESS_OFFSET = {"F1": (0.010, -0.043), "F3": (0.027, -0.107), "H2": (0.012, -0.036), "F2": (0.037, -0.015), "F6": (-0.030, -0.090),
               "F7": (0.038, 0.019), "H4": (0.029, -0.020)}


@pytest.mark.slow
def test_against_the_reference_less_its_static_offset(table):
    """The pitched cases against the UVLM less what its unsteady solver adds to the same wing at
    rest (benchmarks/uvlm/static_offset.py): the lifting line's mean lift within 4 % where it is
    3-8 % below the reference itself, and the net-drag cases' thrust (F2, F7, H4: three of the
    five misses) within 2.5 %: their excess was the reference's offset in induced drag. Recorded."""
    off = {cid: o for o in so.offsets().values() for cid in o["like"]}
    for cid, (want_l, want_t) in LESS_OFFSET.items():
        case, ll, _ = table[cid]
        o = off[cid]
        cl = case["CL_mean"] * (1.0 + ll["CL"])                  # the lifting line's own figures
        scale = (case["CL_mean"] ** 2 + case["CL1_amp"] ** 2 / 2) / (math.pi * case["aspect_ratio"])
        near = abs(case["CT_mean"]) < 0.1 * scale
        ct = case["CT_mean"] + ll["CT"] * (scale if near else abs(case["CT_mean"]))
        cl_ref, ct_ref = case["CL_mean"] - o["dCL"], case["CT_mean"] - o["dCT"]
        err_l = cl / cl_ref - 1.0
        err_t = (ct - ct_ref) / (scale if abs(ct_ref) < 0.1 * scale else abs(ct_ref))
        assert err_l == pytest.approx(want_l, abs=0.015), (cid, err_l)
        assert err_t == pytest.approx(want_t, abs=0.015), (cid, err_t)
        assert abs(err_l) < 0.04 and abs(ll["CL"]) > 0.03
        if (cid, "CT") in MISSES:                               # the net-drag misses
            assert abs(err_t) < 0.025 and abs(ll["CT"]) > 0.04, (cid, err_t, ll["CT"])
