"""UVLM reference for exuflap's strip theory: PteraSoftware 5.1 on rigid flat-plate wings.

A development tool, run by hand in its own virtual environment (see README.md here); exuflap
never imports it and its tests read only the CSV files it writes.

Geometry and kinematics are exuflap's prescribed rig (structure.model = "none"):
- two rectangular flat-plate wings (no camber, no thickness), root leading edges on the flapping
  axis, chord along it; PteraSoftware's geometry axes (x aft, y right, z up) are the rig's body
  axes, and the free stream meets them at alpha = pitch_deg (the rig's mean pitch of the
  flapping axis): exuflap's tunnel frame is the geometry frame turned nose-up by the pitch;
- ``flap``: both wings rotate about the body x axis, the right one by +beta, the left one by
  its mirror image, beta = flap_mean + flap_amplitude sin(2 pi f t) (exuflap Eq. 20);
- ``plunge``: both wings heave along the body z axis, z = h0 sin(2 pi f t) (exuflap's
  plunge_m, along the rig normal);
- ``steady``: pitch only (PteraSoftware's steady ring-vortex solver).

Loads: the sum of the panel forces (geometry axes), projected on the tunnel axes: lift along
e_L = (-sin a, 0, cos a) (perpendicular to the free stream, up), thrust along -e_U,
e_U = (cos a, 0, sin a) the free-stream direction. Coefficients on q S, S = 2 b c (both wings).
The last cycle's samples (steps_per_cycle of them, uniform in time) give the mean, and the
first harmonic CL(t) ~ CL_mean + CL1 sin(omega t + phase) (phase relative to the flap-angle
or plunge-displacement sine); the cycle before it gives the periodicity check.

The reference value of each output is a first-order Richardson extrapolation from the
"medium" resolution with, one at a time, twice the steps per cycle, twice the chordwise and
twice the spanwise panels (README.md: the convergence study that supports it).

Usage (in the UVLM venv, from the repository root):
    python benchmarks/uvlm/run_uvlm.py cases                 # every case's reference runs, then uvlm_cases.csv
    python benchmarks/uvlm/run_uvlm.py cases --only F3 H1    # some cases (runs already recorded are kept)
    python benchmarks/uvlm/run_uvlm.py study F3 F6           # the convergence study levels
    python benchmarks/uvlm/run_uvlm.py study F3 --levels coarse --wake free
    python benchmarks/uvlm/run_uvlm.py reference             # uvlm_cases.csv from the recorded runs
    python benchmarks/uvlm/run_uvlm.py list                  # the case table
    python benchmarks/uvlm/run_uvlm.py static                # the unsteady solver at rest (uvlm_static.csv)
Every run is a row of uvlm_convergence.csv (key: case, resolution, wake; replaced when rerun);
the medium run also writes its last cycle to uvlm_timeseries.csv and the right wing's section
loads over it to uvlm_span.csv.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
RHO = 1.225
U_PAPER = 6.0
C_PAPER = 0.19355           # the paper's wing: AR 5.58, half span 0.54 m
B_PAPER = 0.54
ROOT_GAP_M = 1e-6           # type-5 symmetry needs the wing off its mirror plane (README: 1e-4 m cost 2.5 % lift)


def _k_to_f(k, chord, speed):
    """Frequency (Hz) of reduced frequency k = pi f c / U."""
    return k * speed / (math.pi * chord)


def _case(cid, kind, ar, k=None, amp=0.0, pitch=0.0, mean=0.0, freq=None, chord=C_PAPER,
          speed=U_PAPER, note=""):
    half_span = ar * chord / 2.0
    if freq is None:
        freq = _k_to_f(k, chord, speed) if k else 0.0
    return dict(case_id=cid, kind=kind, aspect_ratio=ar, half_span_m=half_span, chord_m=chord,
                speed_m_s=speed, density_kg_m3=RHO, frequency_hz=freq,
                reduced_frequency=math.pi * freq * chord / speed,
                flap_mean_deg=mean if kind == "flap" else 0.0,
                flap_amplitude_deg=amp if kind == "flap" else 0.0,
                plunge_amplitude_m=amp * chord if kind == "plunge" else 0.0,
                pitch_deg=pitch, note=note)


AR_P = 2 * B_PAPER / C_PAPER   # 5.580
# amp: degrees for flap, h0/c for plunge
CASES = [
    _case("S1", "steady", AR_P, pitch=5.0, note="paper wing, steady: lift slope"),
    _case("F1", "flap", AR_P, k=0.1, amp=30.0, pitch=5.0, note="paper wing, low k, large amplitude"),
    _case("F2", "flap", AR_P, k=0.2, amp=15.0, pitch=10.0, note="paper wing"),
    _case("F3", "flap", AR_P, freq=4.0, amp=10.0, pitch=5.0, note="paper wing at its 4 Hz, reduced amplitude"),
    _case("F4", "flap", AR_P, freq=4.0, amp=33.13, mean=3.16, pitch=0.0,
          note="paper wing, paper's flap motion, zero pitch (hard: high k, large amplitude)"),
    _case("F5", "flap", 4.0, k=0.3, amp=20.0, pitch=0.0, note="AR 4, zero pitch"),
    _case("F6", "flap", 8.0, k=0.5, amp=25.0, pitch=5.0, note="AR 8, high k, large amplitude (hard)"),
    _case("F7", "flap", 6.0, k=0.3, amp=5.0, pitch=15.0, note="AR 6, small amplitude, high pitch"),
    _case("F8", "flap", 4.0, k=0.5, amp=35.0, pitch=10.0, note="AR 4, highest k and amplitude (hard)"),
    _case("H1", "plunge", AR_P, k=0.2, amp=0.2, pitch=0.0, note="paper wing, plunge"),
    _case("H2", "plunge", AR_P, freq=4.0, amp=0.1, pitch=5.0, note="paper wing at 4 Hz, plunge, pitched"),
    _case("H3", "plunge", 8.0, k=0.5, amp=0.15, pitch=0.0, note="AR 8 plunge, Garrick check"),
    _case("H4", "plunge", 4.0, k=0.1, amp=0.5, pitch=10.0, note="AR 4, low k, large plunge, pitched"),
]
CASES_BY_ID = {c["case_id"]: c for c in CASES}

# Resolution per wing: chordwise panels, spanwise panels (cosine spacing: both ends
# clustered), steps per cycle, cycles. "final" is the one the case table uses (README:
# convergence evidence).
RESOLUTIONS = {
    "coarse": dict(nc=4, ns=10, spc=32, cycles=3),
    "medium": dict(nc=6, ns=16, spc=48, cycles=3),
    "fine": dict(nc=8, ns=24, spc=64, cycles=3),
    "xfine": dict(nc=12, ns=24, spc=96, cycles=3),
    # one parameter at a time from "medium": which one the remaining change comes from
    "medium-spc96": dict(nc=6, ns=16, spc=96, cycles=3),
    "medium-nc12": dict(nc=12, ns=16, spc=48, cycles=3),
    "medium-ns32": dict(nc=6, ns=32, spc=48, cycles=3),
    "medium-5cycles": dict(nc=6, ns=16, spc=48, cycles=5),
}
STUDY_LEVELS = ["coarse", "medium", "fine", "medium-spc96", "medium-nc12", "medium-ns32", "medium-5cycles"]


def _low_k_cycles(case, res):
    """Cycles actually run: enough wake for the start-up (Wagner) transient to be gone
    from the last cycle (at least 15 chords of travel before it), never fewer than asked;
    the previous cycle's figures in the output check it."""
    k = case["reduced_frequency"]
    chords_per_cycle = math.pi / k if k > 0 else 0.0
    need = 1 + math.ceil(15.0 / chords_per_cycle) if k > 0 else 0
    return max(res["cycles"], need)


def _airfoil(ps):
    return ps.geometry.airfoil.Airfoil(name="naca0012")   # zero camber: the solver uses the mean camber line only


def build_airplane(ps, case, nc, ns):
    b, c = case["half_span_m"], case["chord_m"]
    xs = [ps.geometry.wing_cross_section.WingCrossSection(
              airfoil=_airfoil(ps), num_spanwise_panels=ns, chord=c, Lp_Wcsp_Lpp=(0.0, 0.0, 0.0),
              control_surface_symmetry_type="symmetric", spanwise_spacing="cosine"),
          ps.geometry.wing_cross_section.WingCrossSection(
              airfoil=_airfoil(ps), num_spanwise_panels=None, chord=c,
              Lp_Wcsp_Lpp=(0.0, b - ROOT_GAP_M, 0.0),
              control_surface_symmetry_type="symmetric", spanwise_spacing=None)]
    mean = case["flap_mean_deg"] if case["kind"] == "flap" else 0.0
    # symmetric with the mirror plane (y = 0) off the wing's own xz plane: PteraSoftware makes
    # a separate reflected wing ("type 5"), which can then flap as the mirror image
    wing = ps.geometry.wing.Wing(
        wing_cross_sections=xs, name="right", Ler_Gs_Cgs=(0.0, ROOT_GAP_M, 0.0),
        angles_Gs_to_Wn_ixyz=(mean, 0.0, 0.0), symmetric=True, symmetryNormal_G=(0.0, 1.0, 0.0),
        symmetryPoint_G_Cg=(0.0, 0.0, 0.0), num_chordwise_panels=nc, chordwise_spacing="uniform")
    return ps.geometry.airplane.Airplane(wings=[wing], name=case["case_id"],
                                         s_ref=2 * b * c, c_ref=c, b_ref=2 * b)


def build_problem(ps, case, nc, ns, spc, cycles):
    ap = build_airplane(ps, case, nc, ns)
    period = 1.0 / case["frequency_hz"]
    mvs = []
    for w in ap.wings:
        xsm = [ps.movements.wing_cross_section_movement.WingCrossSectionMovement(base_wing_cross_section=x)
               for x in w.wing_cross_sections]
        if case["kind"] == "flap":
            # about the body x axis: the rotation point is the wing's root LE moved back onto y = 0
            wm = ps.movements.wing_movement.WingMovement(
                base_wing=w, wing_cross_section_movements=xsm,
                ampAngles_Gs_to_Wn_ixyz=(case["flap_amplitude_deg"], 0.0, 0.0),
                periodAngles_Gs_to_Wn_ixyz=(period, 0.0, 0.0),
                rotationPointOffset_Gs_Ler=(0.0, -ROOT_GAP_M, 0.0))
        else:
            wm = ps.movements.wing_movement.WingMovement(
                base_wing=w, wing_cross_section_movements=xsm,
                ampLer_Gs_Cgs=(0.0, 0.0, case["plunge_amplitude_m"]),
                periodLer_Gs_Cgs=(0.0, 0.0, period))
        mvs.append(wm)
    am = ps.movements.airplane_movement.AirplaneMovement(base_airplane=ap, wing_movements=mvs)
    op = ps.operating_point.OperatingPoint(rho=case["density_kg_m3"], vCg__E=case["speed_m_s"],
                                           alpha=case["pitch_deg"], beta=0.0)
    opm = ps.movements.operating_point_movement.OperatingPointMovement(base_operating_point=op)
    mv = ps.movements.movement.Movement(airplane_movements=[am], operating_point_movement=opm,
                                        delta_time=period / spc, num_steps=cycles * spc + 1)
    return ps.problems.UnsteadyProblem(movement=mv, only_final_results=False)


def _tunnel_axes(alpha_deg):
    a = math.radians(alpha_deg)
    e_u = np.array([math.cos(a), 0.0, math.sin(a)])    # free-stream direction (downstream)
    e_l = np.array([-math.sin(a), 0.0, math.cos(a)])   # lift direction
    return e_u, e_l


def _airplane_loads(airplane, e_u, e_l, qs, qc):
    """(CL, CT, check) of one step; section lift/thrust per unit span / (q c) of the right wing."""
    total = np.zeros(3)
    for w in airplane.wings:
        for p in np.ravel(w.panels):
            total += p.forces_GP1
    # PteraSoftware's wind axes: x upstream, z down (cross-checked here on every step)
    fw = np.asarray(airplane.forces_W, dtype=float)
    check = max(abs(fw[0] - (-total @ e_u)), abs(-fw[2] - total @ e_l)) / max(1e-12, np.abs(fw).max())
    right = airplane.wings[0]
    panels = right.panels                       # [chordwise, spanwise]
    sec_l, sec_t = [], []
    for j in range(panels.shape[1]):
        f = sum(panels[i, j].forces_GP1 for i in range(panels.shape[0]))
        p0 = panels[0, j]
        width = np.linalg.norm(p0.Frpp_GP1_CgP1 - p0.Flpp_GP1_CgP1)
        sec_l.append(f @ e_l / width / qc)
        sec_t.append(-f @ e_u / width / qc)
    return total @ e_l / qs, -total @ e_u / qs, check, np.array(sec_l), np.array(sec_t)


def _span_stations(airplane):
    """Panel-strip centres (distance from the body x axis) and widths of the right wing."""
    right = airplane.wings[0]
    p = right.panels
    r = lambda v: math.hypot(v[1], v[2])   # noqa: E731
    y = np.array([0.5 * (r(p[0, j].Flpp_GP1_CgP1) + r(p[0, j].Frpp_GP1_CgP1)) for j in range(p.shape[1])])
    dy = np.array([np.linalg.norm(p[0, j].Frpp_GP1_CgP1 - p[0, j].Flpp_GP1_CgP1) for j in range(p.shape[1])])
    return y, dy


def harmonics(values, omega_t):
    """Mean, first-harmonic amplitude and phase (deg) of samples over one period:
    v ~ mean + amp sin(omega t + phase)."""
    v = np.asarray(values)
    n = len(v)
    mean = v.mean()
    a1 = 2.0 / n * np.sum(v * np.cos(omega_t))
    b1 = 2.0 / n * np.sum(v * np.sin(omega_t))
    return mean, math.hypot(a1, b1), math.degrees(math.atan2(a1, b1))


def run_case(case, res_name, wake="prescribed"):
    import pterasoftware as ps

    res = dict(RESOLUTIONS[res_name])
    nc, ns, spc = res["nc"], res["ns"], res["spc"]
    b, c = case["half_span_m"], case["chord_m"]
    q = 0.5 * case["density_kg_m3"] * case["speed_m_s"] ** 2
    qs, qc = q * 2 * b * c, q * c
    e_u, e_l = _tunnel_axes(case["pitch_deg"])
    t0 = time.perf_counter()
    row = {k: v for k, v in case.items() if k != "note"}
    if case["kind"] == "steady":
        op = ps.operating_point.OperatingPoint(rho=case["density_kg_m3"], vCg__E=case["speed_m_s"],
                                               alpha=case["pitch_deg"], beta=0.0)
        ap = build_airplane(ps, case, nc, ns)
        prob = ps.problems.SteadyProblem(airplanes=[ap], operating_point=op)
        solver = ps.steady_ring_vortex_lattice_method.SteadyRingVortexLatticeMethodSolver(prob)
        solver.run(calculate_streamlines=False)
        cl, ct, check, sl, st = _airplane_loads(solver.airplanes[0], e_u, e_l, qs, qc)
        row.update(chordwise_panels=nc, spanwise_panels=ns, spanwise_spacing="cosine",
                   steps_per_cycle=0, cycles=0, wake="steady", CL_mean=cl, CL1_amp=0.0,
                   CL1_phase_deg=0.0, CT_mean=ct, CT1_amp=0.0, CL_mean_prev=cl, CL1_amp_prev=0.0,
                   CT_mean_prev=ct, axes_check=check, wall_s=time.perf_counter() - t0)
        y, dy = _span_stations(solver.airplanes[0])
        span = dict(y=y / b, dy=dy / b, cl_mean=sl, cl1=0 * sl, ct_mean=st)
        return row, None, span
    cycles = _low_k_cycles(case, res)
    prob = build_problem(ps, case, nc, ns, spc, cycles)
    solver = ps.unsteady_ring_vortex_lattice_method.UnsteadyRingVortexLatticeMethodSolver(prob)
    solver.run(prescribed_wake=(wake == "prescribed"), calculate_streamlines=False, show_progress=False)
    wall = time.perf_counter() - t0
    n = cycles * spc + 1
    dt = 1.0 / case["frequency_hz"] / spc
    omega = 2 * math.pi * case["frequency_hz"]
    cls, cts, checks, secl, sect = [], [], [], [], []
    first = n - 2 * spc
    for step in range(first, n):
        cl, ct, check, sl, st = _airplane_loads(prob.steady_problems[step].airplanes[0], e_u, e_l, qs, qc)
        cls.append(cl)
        cts.append(ct)
        checks.append(check)
        secl.append(sl)
        sect.append(st)
    steps = np.arange(first, n)
    wt = omega * steps * dt
    last = slice(len(steps) - spc, len(steps))
    prev = slice(len(steps) - 2 * spc, len(steps) - spc)
    cls, cts = np.array(cls), np.array(cts)
    m, a, ph = harmonics(cls[last], wt[last])
    mp, ap_, _ = harmonics(cls[prev], wt[prev])
    tm, ta, _ = harmonics(cts[last], wt[last])
    tmp, _, _ = harmonics(cts[prev], wt[prev])
    row.update(chordwise_panels=nc, spanwise_panels=ns, spanwise_spacing="cosine",
               steps_per_cycle=spc, cycles=cycles, wake=wake, CL_mean=m, CL1_amp=a,
               CL1_phase_deg=ph, CT_mean=tm, CT1_amp=ta, CL_mean_prev=mp, CL1_amp_prev=ap_,
               CT_mean_prev=tmp, axes_check=max(checks), wall_s=wall)
    phase = (steps[last] % spc) / spc          # t / T within the cycle (the last sample is t = 0 mod T)
    if case["kind"] == "flap":
        ang = case["flap_mean_deg"] + case["flap_amplitude_deg"] * np.sin(wt[last])
    else:
        ang = case["plunge_amplitude_m"] * np.sin(wt[last])
    ts = dict(phase=phase, motion=ang, CL=cls[last], CT=cts[last])
    secl, sect = np.array(secl)[last], np.array(sect)[last]
    cl1 = np.array([harmonics(secl[:, j], wt[last])[1] for j in range(secl.shape[1])])
    y, dy = _span_stations(prob.steady_problems[0].airplanes[0])
    span = dict(y=y / b, dy=dy / b, cl_mean=secl.mean(axis=0), cl1=cl1, ct_mean=sect.mean(axis=0))
    return row, ts, span


# ------------------------------------------------------------------------------------------
# CSV files (merged by key, so cases can be (re)run one at a time)

RUN_COLS = ["case_id", "kind", "aspect_ratio", "half_span_m", "chord_m", "speed_m_s", "density_kg_m3",
            "frequency_hz", "reduced_frequency", "flap_mean_deg", "flap_amplitude_deg",
            "plunge_amplitude_m", "pitch_deg", "chordwise_panels", "spanwise_panels", "spanwise_spacing",
            "steps_per_cycle", "cycles", "wake", "CL_mean", "CL1_amp", "CL1_phase_deg", "CT_mean",
            "CT1_amp", "CL_mean_prev", "CL1_amp_prev", "CT_mean_prev", "axes_check", "wall_s"]
PARAM_COLS = RUN_COLS[:13]
OUTPUTS = ("CL_mean", "CL1_amp", "CL1_phase_deg", "CT_mean")
# The reference: first-order Richardson extrapolation from "medium", one parameter halved at a
# time (README: the errors are additive and first order; the fine run checks the model).
BASE = "medium"
HALVED = {"steps_per_cycle": "medium-spc96", "chordwise_panels": "medium-nc12",
          "spanwise_panels": "medium-ns32"}
REFERENCE_LEVELS = [BASE] + list(HALVED.values())
CASE_COLS = (PARAM_COLS + ["chordwise_panels", "spanwise_panels", "spanwise_spacing", "steps_per_cycle",
                           "cycles", "wake", "extrapolation"] + list(OUTPUTS)
             + [f"{o}_base" for o in OUTPUTS]
             + [f"{o}_change_{short}" for o in OUTPUTS for short in ("steps", "chordwise", "spanwise")]
             + ["CL_mean_prev", "CL1_amp_prev", "CT_mean_prev", "axes_check", "wall_s"])


def reference_row(runs):
    """Extrapolated outputs of one case from its REFERENCE_LEVELS runs (dict level -> row):
    X = X_base + sum over halved parameters of 2 (X_halved - X_base), i.e. X(h) = X + a h for
    each parameter h (steps: 1/steps per cycle, panels: 1/count), added up."""
    base = runs[BASE]
    row = {k: base[k] for k in PARAM_COLS}
    row.update({k: base[k] for k in ("chordwise_panels", "spanwise_panels", "spanwise_spacing",
                                     "steps_per_cycle", "cycles", "wake", "CL_mean_prev",
                                     "CL1_amp_prev", "CT_mean_prev")})
    steady = base["kind"] == "steady"
    row["extrapolation"] = ("richardson-1st-order: x2 chordwise, x2 spanwise panels" if steady else
                            "richardson-1st-order: x2 steps per cycle, x2 chordwise, x2 spanwise panels")
    row["axes_check"] = max(float(r["axes_check"]) for r in runs.values())
    row["wall_s"] = sum(float(r["wall_s"]) for r in runs.values())
    for o in OUTPUTS:
        xb = float(base[o])
        x = xb
        for param, short in zip(HALVED, ("steps", "chordwise", "spanwise")):
            lev = HALVED[param]
            if steady and param == "steps_per_cycle":
                row[f"{o}_change_{short}"] = 0.0
                continue
            d = float(runs[lev][o]) - xb
            if o == "CL1_phase_deg":
                d = (d + 180.0) % 360.0 - 180.0
            row[f"{o}_change_{short}"] = 2.0 * d
            x += 2.0 * d
        row[o] = x
        row[f"{o}_base"] = xb
    return row


def _fmt(v):
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def merge_csv(path, rows, key_cols, cols):
    old = []
    if path.exists():
        with open(path, newline="") as fh:
            old = list(csv.DictReader(fh))
    keys = {tuple(_fmt(r[k]) for k in key_cols) for r in rows}
    kept = [r for r in old if tuple(r[k] for k in key_cols) not in keys]
    out = kept + [{c: _fmt(r[c]) for c in cols} for r in rows]
    order = {c["case_id"]: i for i, c in enumerate(CASES)}
    def _key(v):
        try:
            return (0, float(v), "")
        except ValueError:
            return (1, 0.0, v)
    out.sort(key=lambda r: (order.get(r["case_id"], 99),) + tuple(_key(r.get(k, "")) for k in key_cols[1:]))
    _write(path, out, cols)


SPAN_COLS = ["case_id", "y_over_b", "dy_over_b", "cl_section_mean", "cl_section_amp", "ct_section_mean"]


def _write(path, rows, cols):
    tmp = path.with_suffix(".tmp")
    with open(tmp, "w", newline="") as fh:
        wr = csv.DictWriter(fh, fieldnames=cols, lineterminator="\n")
        wr.writeheader()
        wr.writerows(rows)
    tmp.replace(path)


def write_series(case_id, ts, span):
    rows = []
    if ts is not None:
        for i in range(len(ts["phase"])):
            rows.append(dict(case_id=case_id, t_over_T=ts["phase"][i], motion=ts["motion"][i],
                             CL=ts["CL"][i], CT=ts["CT"][i]))
        merge_csv(HERE / "uvlm_timeseries.csv", rows, ["case_id", "t_over_T"],
                  ["case_id", "t_over_T", "motion", "CL", "CT"])
    rows = [dict(case_id=case_id, y_over_b=span["y"][j], dy_over_b=span["dy"][j],
                 cl_section_mean=span["cl_mean"][j], cl_section_amp=span["cl1"][j],
                 ct_section_mean=span["ct_mean"][j])
            for j in range(len(span["y"]))]
    old = [r for r in _read(HERE / "uvlm_span.csv") if r["case_id"] == case_id]
    if old and len(old) != len(rows):     # another panel count: the case's old stations go
        kept = [r for r in _read(HERE / "uvlm_span.csv") if r["case_id"] != case_id]
        _write(HERE / "uvlm_span.csv", kept, SPAN_COLS)
    merge_csv(HERE / "uvlm_span.csv", rows, ["case_id", "y_over_b"], SPAN_COLS)


def _read(path):
    if not path.exists():
        return []
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _study(case, levels, wake="prescribed", force=False, series_level=BASE):
    """Run the levels of one case not yet in uvlm_convergence.csv (all with ``force``)."""
    done = {(r["resolution"], r["wake"]) for r in _read(HERE / "uvlm_convergence.csv")
            if r["case_id"] == case["case_id"]}
    for lev in levels:
        if (lev, wake) in done and not force:
            continue
        row, ts, span = run_case(case, lev, wake=wake)
        row["resolution"] = lev
        merge_csv(HERE / "uvlm_convergence.csv", [row], ["case_id", "resolution", "wake"],
                  ["resolution"] + RUN_COLS)
        if lev == series_level:
            write_series(case["case_id"], ts, span)
        print(f"{case['case_id']} {lev} {wake}: CL {row['CL_mean']:.4f} CL1 {row['CL1_amp']:.4f} "
              f"({row['CL1_phase_deg']:.1f}) CT {row['CT_mean']:.5f} prevCT {row['CT_mean_prev']:.5f} "
              f"axes {row['axes_check']:.1e} wall {row['wall_s']:.0f} s", flush=True)


def write_reference():
    runs = {}
    for r in _read(HERE / "uvlm_convergence.csv"):
        if r["wake"] in ("prescribed", "steady"):
            runs.setdefault(r["case_id"], {})[r["resolution"]] = r
    rows = [reference_row(runs[c["case_id"]]) for c in CASES
            if all(lev in runs.get(c["case_id"], {}) for lev in REFERENCE_LEVELS)]
    merge_csv(HERE / "uvlm_cases.csv", rows, ["case_id"], CASE_COLS)
    for r in rows:
        print(f"{r['case_id']}: CL {r['CL_mean']:.4f} CL1 {r['CL1_amp']:.4f} ({r['CL1_phase_deg']:.1f} deg) "
              f"CT {r['CT_mean']:.5f}  [base CT {float(r['CT_mean_base']):.5f}]", flush=True)


# The unsteady solver at rest against the steady solver (README: "The unsteady solver's static
# offset"): each pitched case's wing, pitch and frequency with a plunge of 1e-7 chords (a wing at
# rest in the unsteady solver), and the steady solver on the same wing; the quasi-steady plunge
# (k 0.02) checks the oscillating lift the same way. uvlm_static.csv, one row per run.
STATIC = [  # (id, cases whose wing, pitch and frequency it has, case)
    ("R-F3", "F3 H2", _case("R-F3", "plunge", AR_P, freq=4.0, amp=1e-7, pitch=5.0)),
    ("R-F1", "F1", _case("R-F1", "plunge", AR_P, k=0.1, amp=1e-7, pitch=5.0)),
    ("R-F2", "F2", _case("R-F2", "plunge", AR_P, k=0.2, amp=1e-7, pitch=10.0)),
    ("R-F6", "F6", _case("R-F6", "plunge", 8.0, k=0.5, amp=1e-7, pitch=5.0)),
    ("R-F7", "F7", _case("R-F7", "plunge", 6.0, k=0.3, amp=1e-7, pitch=15.0)),
    ("R-H4", "H4", _case("R-H4", "plunge", 4.0, k=0.1, amp=1e-7, pitch=10.0)),
    ("Q", "", _case("Q", "plunge", AR_P, k=0.02, amp=1.0, pitch=0.0)),
]
STATIC_LEVELS = {"R-F3": ["medium", "medium-nc12", "medium-ns32", "medium-spc96"],
                 "R-F1": ["medium", "medium-nc12"], "Q": ["medium", "medium-nc12"]}
STATIC_COLS = ["static_id", "like_cases", "solver", "aspect_ratio", "pitch_deg", "reduced_frequency",
               "plunge_amplitude_m", "chord_m", "resolution", "CL_mean", "CL1_amp", "CT_mean"]


def run_static(force=False):
    """Every STATIC run not yet in uvlm_static.csv: the unsteady solver at its levels and, for the
    wings at rest, the steady solver at medium and the two panel halvings."""
    path = HERE / "uvlm_static.csv"
    done = {(r["static_id"], r["solver"], r["resolution"]) for r in _read(path)}
    for sid, like, case in STATIC:
        steady = dict(case, case_id=sid, kind="steady", frequency_hz=0.0, reduced_frequency=0.0,
                      plunge_amplitude_m=0.0)
        jobs = [("unsteady", case, lev) for lev in STATIC_LEVELS.get(sid, ["medium", "medium-nc12", "medium-ns32"])]
        if sid != "Q":
            jobs += [("steady", steady, lev) for lev in ("medium", "medium-nc12", "medium-ns32")]
        for solver, c, lev in jobs:
            if (sid, solver, lev) in done and not force:
                continue
            row, _, _ = run_case(c, lev)
            out = dict(static_id=sid, like_cases=like, solver=solver, aspect_ratio=case["aspect_ratio"],
                       pitch_deg=case["pitch_deg"], reduced_frequency=case["reduced_frequency"],
                       plunge_amplitude_m=case["plunge_amplitude_m"], chord_m=case["chord_m"], resolution=lev,
                       CL_mean=row["CL_mean"], CL1_amp=row["CL1_amp"], CT_mean=row["CT_mean"])
            rows = [r for r in _read(path) if (r["static_id"], r["solver"], r["resolution"]) != (sid, solver, lev)]
            _write(path, rows + [{k: _fmt(out[k]) for k in STATIC_COLS}], STATIC_COLS)
            print(f"{sid} {solver} {lev}: CL {out['CL_mean']:.5f} CL1 {out['CL1_amp']:.5f} CT {out['CT_mean']:.6f}",
                  flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("cases", help="the reference levels of the cases, then uvlm_cases.csv")
    p.add_argument("--only", nargs="*")
    p.add_argument("--force", action="store_true", help="rerun levels already in uvlm_convergence.csv")
    p = sub.add_parser("study", help="more levels of some cases (uvlm_convergence.csv)")
    p.add_argument("case_ids", nargs="+")
    p.add_argument("--levels", nargs="*", default=STUDY_LEVELS)
    p.add_argument("--wake", default="prescribed", choices=("prescribed", "free"))
    p.add_argument("--force", action="store_true")
    sub.add_parser("reference", help="uvlm_cases.csv from the runs in uvlm_convergence.csv")
    sub.add_parser("list")
    p = sub.add_parser("static", help="the unsteady solver at rest against the steady solver (uvlm_static.csv)")
    p.add_argument("--force", action="store_true")
    args = ap.parse_args(argv)
    if args.cmd == "static":
        run_static(force=args.force)
        return 0
    if args.cmd == "list":
        for c in CASES:
            print(json.dumps(c))
        return 0
    if args.cmd == "cases":
        for c in CASES:
            if not args.only or c["case_id"] in args.only:
                _study(c, REFERENCE_LEVELS, force=args.force)
        write_reference()
        return 0
    if args.cmd == "reference":
        write_reference()
        return 0
    for cid in args.case_ids:
        _study(CASES_BY_ID[cid], args.levels, wake=args.wake, force=args.force)
    return 0


if __name__ == "__main__":
    sys.exit(main())
