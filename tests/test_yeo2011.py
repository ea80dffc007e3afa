"""runs/yeo2011-rigid.toml (Yeo, Atkins & Shyy 2011, case C: rounded-tip rigid wing, Fourier
flap angle, three span stations) and its planform study runs/yeo2011-rect.toml (rectangle of
the same span and area): they run from the command line with station columns, summary and
station plot; the station loads are the recorded predictions (docs/validation.md), and the two
planforms differ as their local chords say. No measured data are used (predict, don't fit)."""
import json
from pathlib import Path

import numpy as np
import pytest

from exuflap.cli import main
from exuflap.config import load_run, to_dict
from exuflap.results import read_csv

RUNS = Path(__file__).resolve().parents[1] / "runs"
STATIONS = [0.036, 0.107, 0.170]
# mean and peak-to-peak (N/m) of station{i}_normal_N_per_m over the last cycle, from
# `exuflap run runs/yeo2011-rigid.toml` / `runs/yeo2011-rect.toml` (docs/validation.md)
RECORDED = {"yeo2011-rigid": [(0.0, 0.3019), (-0.0003, 0.8495), (0.0051, 0.9659)],
            "yeo2011-rect": [(0.0, 0.2552), (-0.0002, 0.7868), (0.0122, 1.2359)]}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = {}
    for name in RECORDED:
        d = tmp_path_factory.mktemp(name)
        assert main(["run", str(RUNS / f"{name}.toml"), "--out", str(d)]) == 0
        out[name] = (json.loads((d / "summary.json").read_text()), read_csv(d / "timeseries.csv"), d)
    return out


@pytest.mark.parametrize("name", list(RECORDED))
def test_station_columns_summary_and_plot(runs, name):
    summary, cols, d = runs[name]
    assert summary["stations_m"] == STATIONS
    for i in range(3):
        assert f"station{i + 1}_normal_N_per_m" in cols
        assert f"station{i + 1}_twist_deg" not in cols            # rigid: no twist
    assert (d / "stations.png").stat().st_size > 10_000
    for i, (mean, p2p) in enumerate(RECORDED[name]):
        k = f"station{i + 1}_normal_N_per_m"
        got = summary["max"][k] - summary["min"][k]
        assert got == pytest.approx(p2p, rel=0.01), f"{name} {k}: peak-to-peak {got:.4f} N/m"
        assert summary["mean"][k] == pytest.approx(mean, abs=0.002), f"{name} {k}: mean"


def test_planform_study_differs_where_the_chords_differ(runs):
    """Same span, area, AR and motion: the rectangle (chord 0.0578 m everywhere) carries less
    than the Yeo wing inboard (its chord 0.0717 / 0.0638 m at stations 1, 2) and more near the
    tip (0.0454 m at station 3), and its total lift amplitude is larger (more area outboard,
    where the plunge velocity is)."""
    (sy, _, _), (sr, _, _) = runs["yeo2011-rigid"], runs["yeo2011-rect"]
    p2p = lambda s, k: s["max"][k] - s["min"][k]  # noqa: E731
    ratio = [p2p(sr, f"station{i}_normal_N_per_m") / p2p(sy, f"station{i}_normal_N_per_m") for i in (1, 2, 3)]
    assert ratio[0] < 0.9 and ratio[1] < 1.0 and ratio[2] > 1.2, ratio
    assert p2p(sr, "lift_N") > 1.05 * p2p(sy, "lift_N")
    assert sy["config"]["wing"]["planform"]["kind"] == "table" and sr["config"]["wing"]["planform"]["kind"] == \
        "rectangular"


def test_the_two_run_files_differ_only_in_the_wing():
    a, b = (to_dict(load_run(RUNS / f"{n}.toml")) for n in RECORDED)
    wa, wb = a.pop("wing"), b.pop("wing")
    assert a == b
    ya, yb = load_run(RUNS / "yeo2011-rigid.toml").wing, load_run(RUNS / "yeo2011-rect.toml").wing
    assert yb.half_span_m == ya.half_span_m and yb.area_m2 == pytest.approx(ya.area_m2, rel=1e-12)
    assert wa["aero"] == wb["aero"]


def test_yeo_motion_is_the_fit_in_degrees():
    """The run file's series is Yeo et al.'s fit (README, radians) in degrees."""
    rad = [0.0354, 4.10e-5, 0.3793, -0.0322, -1.95e-6, -8.90e-7, -0.0035, 0.00046, -3.60e-6]
    cfg = load_run(RUNS / "yeo2011-rigid.toml")
    assert np.allclose(np.radians(cfg.motion.flap_fourier_deg), rad, rtol=1e-9, atol=0)
    assert (cfg.flow.speed_m_s, cfg.motion.frequency_hz, cfg.motion.pitch_deg) == (2.9, 3.3, 0.0)
    assert cfg.aero.model == "mst-stall" and cfg.structure.model == "none"


def test_rigid_wing_on_the_rig_gives_the_prescribed_station_loads():
    """The rounded-tip planform on the rig (rigid wing, sinusoid drive with the series): its
    station loads over the last cycle equal the prescribed analysis' within 1 % of their range
    (the section-frame kinematics are the same; the rig ramps in over its first half cycle)."""
    from exuflap import simulate

    cfg = load_run(RUNS / "yeo2011-rigid.toml").with_overrides(
        {"aero.strips": 12, "solver.cycles": 2.0, "output.plots": False})
    a = simulate.run(cfg).columns
    b = simulate.run(cfg.with_overrides({"structure.model": "rigid"})).columns
    n = int(round(cfg.period_s / cfg.solver.step_s))
    for i in (1, 2, 3):
        k = f"station{i}_normal_N_per_m"
        x, y = a[k][-n:], b[k][-n:]
        assert np.max(np.abs(x - y)) < 0.01 * np.ptp(x), k
