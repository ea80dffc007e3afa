"""Prescribed rigid-motion analysis (exuflap.prescribed): steady anchors, an independent scalar
re-implementation of the plate plunge, run files and the paper's up/downstroke observation,
section-frame vs scalar readings, symmetry."""
import math
from pathlib import Path

import numpy as np
import pytest

from exuflap.aero import lag
from exuflap.aero.identify import steady_polar
from exuflap.aero_config import aero_inputs_from_config, theta_bar_from_config
from exuflap.config import RunConfig, load_run
from exuflap.prescribed import simulate_prescribed

ROOT = Path(__file__).resolve().parents[1]
RUN_MST = ROOT / "runs" / "plate-plunge-mst.toml"
RUN_STALL = ROOT / "runs" / "plate-plunge-mst-stall.toml"


def last_cycle(out, cfg):
    """Indices of the last full cycle (the endpoint, a repeat of the cycle start, excluded)."""
    n = int(round(cfg.period_s / cfg.solver.step_s))
    return slice(len(out["time_s"]) - 1 - n, len(out["time_s"]) - 1)


def test_run_files_load():
    for path, model in ((RUN_MST, "mst"), (RUN_STALL, "mst-stall")):
        cfg = load_run(path)
        assert cfg.aero.model == model and cfg.structure.model == "none" and cfg.motion.kind == "plunge"
        assert cfg.flow.speed_m_s == 3.7 and cfg.motion.wing_pitch_deg == 6.0 and cfg.motion.pitch_deg == 0.0
        assert cfg.wing.aspect_ratio == pytest.approx(6.0) and cfg.wing.chord_m == 0.03
        assert cfg.wing.aero.cd_cross_upper == cfg.wing.aero.cd_cross_lower == 2.65
        p, o = aero_inputs_from_config(cfg)
        assert p.eta_s == 0.18 and math.degrees(p.alpha_dynamic_max) == pytest.approx(17.34), "2 x 8.67 deg"
        assert o.model == model


@pytest.mark.parametrize("model", ["mst", "mst-stall"])
def test_steady_plate_matches_polar(model):
    """Plunge amplitude 0: CL, CT equal the steady polar at 6 deg (mst-spec 6.1 table CL 0.4833,
    CD 0.1114 for MST; within 0.5 %), pitch moment = -c/4 x normal force (attached, N_c at c/4)."""
    cfg = load_run(RUN_MST, {"aero.model": model, "motion.plunge_amplitude_m": 0.0, "solver.cycles": 0.2,
                                   "solver.evaluate_cycles": 0.2})
    out = simulate_prescribed(cfg)
    _, p_cl, p_cd, _ = steady_polar(np.radians(6.0), 6.0, aero_inputs_from_config(cfg)[0],
                                    aero_inputs_from_config(cfg)[1])
    assert np.allclose(out["CL"], p_cl, rtol=1e-12) and np.allclose(out["CT"], -p_cd, rtol=1e-12)
    if model == "mst":
        assert out["CL"][0] == pytest.approx(0.4833, rel=5e-3) and -out["CT"][0] == pytest.approx(0.1114, rel=5e-3)
    assert np.all(out["attached_fraction"] == 1.0)
    q_s = cfg.dynamic_pressure_pa * cfg.wing.area_m2
    cn = p_cl * math.cos(math.radians(6)) + p_cd * math.sin(math.radians(6))
    assert out["pitch_moment_Nm"][0] == pytest.approx(-0.25 * 0.03 * cn * q_s, rel=1e-10)


def _scalar_plate_reference(cfg):
    """Independent few-line DeLaurier MST (mst-spec 2-3, scalar form) of the plate in pure plunge
    (theta fixed, theta_dot = 0), fixed-k. Returns CL(t), CT(t) per unit span (2-D strip x AR)."""
    U, c, rho, ar = cfg.flow.speed_m_s, cfg.wing.chord_m, cfg.flow.density_kg_m3, cfg.wing.aspect_ratio
    a = cfg.wing.aero
    th = math.radians(cfg.motion.wing_pitch_deg)   # pitch 0: theta = theta_bar = wing pitch, theta_a = 0
    w = 2 * math.pi * cfg.motion.frequency_hz
    k = w * c / (2 * U)
    C1, C2 = 0.5 * ar / (2.32 + ar), 0.181 + 0.772 / ar
    F = 1 - C1 * k * k / (k * k + C2 * C2)
    G = -C1 * C2 * k / (k * k + C2 * C2)
    t = np.arange(int(round(cfg.end_time_s / cfg.solver.step_s)) + 1) * cfg.solver.step_s
    z = cfg.motion.plunge_amplitude_m
    hd = -z * w * np.cos(w * t)            # h positive DOWN; z = h0 sin(wt) is up
    hdd = z * w * w * np.sin(w * t)
    alpha = hd * math.cos(th) / U
    alpha_dot = hdd * math.cos(th) / U
    ap = ar / (2 + ar) * (F * alpha + c / (2 * U) * G / k * alpha_dot) - 2 * th / (2 + ar)
    ae = ap + th
    Vx = U * math.cos(th) - hd * math.sin(th)
    V = np.sqrt(Vx ** 2 + (U * ae) ** 2)
    Na = rho * math.pi * c * c / 4 * U * alpha_dot
    att = (ae >= math.radians(a.alpha_stall_min_deg)) & (ae <= math.radians(a.alpha_stall_max_deg))
    N_att = 2 * math.pi * ae * rho * U * V / 2 * c + Na
    F_att = a.eta_s * 2 * math.pi * ae ** 2 * rho * U * V / 2 * c - a.cd_friction * rho * Vx ** 2 / 2 * c
    Vn = hd * math.cos(th) + U * math.sin(th)
    N_sep = a.cd_cross_lower * rho * np.sqrt(Vx ** 2 + Vn ** 2) * Vn / 2 * c + Na / 2   # Vn > 0 here
    assert np.all(Vn[~att] > 0)
    N = np.where(att, N_att, N_sep)
    Fx = np.where(att, F_att, 0.0)
    q = 0.5 * rho * U * U * c
    return (N * math.cos(th) + Fx * math.sin(th)) / q, (Fx * math.cos(th) - N * math.sin(th)) / q


def test_plate_plunge_mst_matches_independent_scalar_implementation():
    """The MST run file against the inline scalar DeLaurier implementation: CL(t), CT(t) to 1e-9."""
    cfg = load_run(RUN_MST)
    out = simulate_prescribed(cfg)
    cl, ct = _scalar_plate_reference(cfg)
    assert np.max(np.abs(out["CL"] - cl)) < 1e-9 and np.max(np.abs(out["CT"] - ct)) < 1e-9


# Regression figures: mean CL, CT of the run files over the last cycle (origin: this
# implementation; the MST figure is confirmed independently by _scalar_plate_reference above).
# Tolerance 1 %.
RECORDED = {"mst": (0.2737, -0.0678), "mst-stall": (0.4875, -0.1143)}


def test_plate_runs_recorded_means_and_paper_observation():
    """Run files: recorded mean CL/CT (regression, 1 %); upstroke (attached in both models): mean
    CL within 1 %; downstroke: MST separates, MST-Stall stays in its dynamic band, mean CL differs
    by > 30 % (the paper's qualitative observation, Sec. 2.4)."""
    res = {}
    for path, model in ((RUN_MST, "mst"), (RUN_STALL, "mst-stall")):
        cfg = load_run(path)
        out = simulate_prescribed(cfg)
        s = last_cycle(out, cfg)
        cl, ct = out["CL"][s].mean(), out["CT"][s].mean()
        want_cl, want_ct = RECORDED[model]
        assert cl == pytest.approx(want_cl, rel=1e-2), f"{model} mean CL {cl:.4f} (recorded {want_cl}, 1 %)"
        assert ct == pytest.approx(want_ct, rel=1e-2), f"{model} mean CT {ct:.4f} (recorded {want_ct}, 1 %)"
        t = out["time_s"][s]
        zdot = np.cos(2 * math.pi * cfg.motion.frequency_hz * t)     # z = h0 sin(wt)
        up, down = zdot > 0, zdot < 0
        res[model] = {"up": out["CL"][s][up].mean(), "down": out["CL"][s][down].mean(),
                      "att_up": out["attached_fraction"][s][up].min(),
                      "sep_down": out["separated_fraction"][s][down].max(),
                      "dyn_down": out["dynamic_stall_fraction"][s][down].max()}
    m, st = res["mst"], res["mst-stall"]
    assert m["att_up"] == 1.0 and st["att_up"] == 1.0, "upstroke attached in both models"
    assert st["up"] == pytest.approx(m["up"], rel=1e-2), "upstroke CL agrees within 1 %"
    assert m["sep_down"] == 1.0 and st["sep_down"] == 0.0 and st["dyn_down"] == 1.0
    assert st["down"] > 1.3 * m["down"], "downstroke: MST-Stall's dynamic-stall lift > 1.3 x MST's separated"


def _flap_cfg(**over):
    base = {"structure.model": "none", "motion.drive": "sinusoid", "motion.kind": "flap",
            "aero.strips": 8, "solver.cycles": 1.0, "solver.step_s": 2.5e-3}
    base.update(over)
    return RunConfig().with_overrides(base)


def test_flap_section_frame_equals_scalar_at_pitch_zero():
    """Root flapping about an unpitched axis: the section-frame route and DeLaurier's scalar
    reading coincide (same V_x, v_n and cos(beta) projection; mst-spec 2.1) -- to 1e-9 relative."""
    for model in ("mst", "mst-stall"):
        a = simulate_prescribed(_flap_cfg(**{"motion.pitch_deg": 0.0, "motion.wing_pitch_deg": 5.0, "aero.model": model}))
        b = simulate_prescribed(_flap_cfg(**{"motion.pitch_deg": 0.0, "motion.wing_pitch_deg": 5.0, "aero.model": model,
                                             "aero.kinematics": "scalar"}))
        for col in ("lift_N", "thrust_N"):
            scale = np.max(np.abs(a[col]))
            assert np.max(np.abs(a[col] - b[col])) < 1e-9 * scale, f"{model} {col}"
        assert np.array_equal(a["separated_fraction"], b["separated_fraction"])
    # pitched axis: the readings differ (incidence atan(cos beta tan theta) vs theta)
    a = simulate_prescribed(_flap_cfg(**{"motion.pitch_deg": 20.0}))
    b = simulate_prescribed(_flap_cfg(**{"motion.pitch_deg": 20.0, "aero.kinematics": "scalar"}))
    assert abs(a["lift_N"].mean() - b["lift_N"].mean()) > 1e-3 * np.abs(a["lift_N"]).max()


def test_flap_half_cycle_antisymmetry():
    """Symmetric plate (alpha0 0, equal Cd_c, +-stall), no mean flap, unpitched: the state at
    t + T/2 is the x-y mirror image of the state at t, so lift flips sign and thrust repeats
    (fixed-k, memoryless): to 1e-9 of the peak."""
    cfg = _flap_cfg(**{"motion.pitch_deg": 0.0, "motion.flap_mean_deg": 0.0, "aero.model": "mst-stall",
                       "wing.aero.cd_cross_upper": 2.5, "wing.aero.cd_cross_lower": 2.5,
                       "wing.aero.alpha_stall_min_deg": -7.2, "solver.step_s": 1.25e-3})
    out = simulate_prescribed(cfg)
    n = int(round(cfg.period_s / cfg.solver.step_s)) // 2
    L, T = out["lift_N"], out["thrust_N"]
    assert np.max(np.abs(L[n:2 * n] + L[:n])) < 1e-9 * np.max(np.abs(L))
    assert np.max(np.abs(T[n:2 * n] - T[:n])) < 1e-9 * np.max(np.abs(T))
    assert out["separated_fraction"].max() > 0, "the tips stall: the test covers the switch"


def test_flap_filter_close_to_fixed_k_and_aero_none():
    """Default rectangular wing flapping (pitch 20): the filter (exact for each harmonic) and
    fixed-k (fundamental only) give mean lift within 5 % over the last cycle; aero.model 'none'
    gives zero loads; theta_bar is the mean section incidence."""
    cfgs = [_flap_cfg(**{"solver.cycles": 2.0, "aero.lag": lg}) for lg in ("fixed-k", "filter")]
    outs = [simulate_prescribed(c) for c in cfgs]
    s = last_cycle(outs[0], cfgs[0])
    m0, m1 = outs[0]["lift_N"][s].mean(), outs[1]["lift_N"][s].mean()
    assert m1 == pytest.approx(m0, rel=0.05), f"mean lift fixed-k {m0:.3f} N vs filter {m1:.3f} N"
    none = simulate_prescribed(_flap_cfg(**{"aero.model": "none"}))
    assert np.all(none["lift_N"] == 0) and np.all(none["thrust_N"] == 0)
    assert none["flap_angle_deg"].max() == pytest.approx(3.16 + 33.13, abs=0.01)
    tb = theta_bar_from_config(cfgs[0])
    assert math.radians(18.0) < tb < math.radians(20.0), "cos(beta) lowers the mean incidence below 20 deg"


def test_filter_step_used_by_prescribed_is_exact_rate():
    """The prescribed path's filter rate is 2 U C2 / c (mst-spec 5)."""
    assert lag.filter_rate(3.7, 0.03, 6.0) == pytest.approx(2 * 3.7 * (0.181 + 0.772 / 6) / 0.03)


def test_config_level_bad_input():
    """Unknown model names and reversed stall limits are user errors naming the key and choices."""
    from exuflap.errors import UserError
    with pytest.raises(UserError, match="aero.model.*'mst', 'mst-stall', 'none'"):
        load_run(RUN_MST, {"aero.model": "delaurier"})
    with pytest.raises(UserError, match="alpha_stall_min_deg.*must be < 0"):
        load_run(RUN_MST, {"wing.aero.alpha_stall_max_deg": 5.0, "wing.aero.alpha_stall_min_deg": 6.0})
    with pytest.raises(UserError, match="stall limits in the wrong order"):
        load_run(RUN_MST, {"wing.aero.alpha0_deg": 9.0})
