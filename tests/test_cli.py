"""The command line and the Python API: run (real prescribed cases), info, identify, plot,
help texts, ``python -m exuflap`` exit codes, determinism.

Real runs use structure.model = 'none' (the prescribed analysis, no Exudyn), tiny.
"""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import exuflap
from exuflap.cli import main
from exuflap.results import Result, read_csv

ROOT = Path(__file__).resolve().parents[1]
FAST = ["--set", "structure.model=none", "--set", "motion.drive=sinusoid", "--set", "aero.strips=6",
        "--set", "solver.cycles=2"]


def test_run_default_out_and_outputs_consistent(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["run", *FAST]) == 0
    out = tmp_path / "out" / "default"  # default --out without a run file
    assert {"timeseries.csv", "summary.json", "cycle.png"} <= {p.name for p in out.iterdir()}
    cols = read_csv(out / "timeseries.csv")
    s = json.loads((out / "summary.json").read_text())
    for k in ("time_s", "flap_angle_deg", "lift_N", "thrust_N", "CL", "CT",
              "attached_fraction", "dynamic_stall_fraction", "separated_fraction"):
        assert k in cols, k
    cfg = Result.read(out).config
    # interface.md: CL = lift / (q S), S of both wings
    qs = cfg.dynamic_pressure_pa * cfg.wing.area_m2
    assert np.allclose(cols["CL"], cols["lift_N"] / qs, rtol=1e-12, atol=1e-15)
    # regime fractions partition the strips
    assert np.allclose(cols["attached_fraction"] + cols["dynamic_stall_fraction"] + cols["separated_fraction"], 1.0)
    # summary mean = independent rectangle-rule mean over the last period (equal to the trapezoid
    # rule up to (v0 - vn) / 2n, zero for a periodic signal)
    n = int(round(cfg.period_s / cfg.solver.step_s))
    v = cols["lift_N"][-(n + 1):]
    assert s["mean"]["lift_N"] == pytest.approx(np.mean(v[1:]), abs=abs(v[0] - v[-1]) / (2 * n) + 1e-12)
    assert s["timing"]["steps"] == len(cols["time_s"]) - 1
    assert s["timing"]["simulated_s"] == pytest.approx(cfg.end_time_s, abs=1e-12)
    assert "mean lift_N" in capsys.readouterr().out


def test_run_twice_and_python_api_bit_identical(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["run", *FAST, "--set", "motion.pitch_deg=10", "--out", "a", "--no-plots"]) == 0
    assert main(["run", *FAST, "--set", "motion.pitch_deg=10", "--out", "b", "--no-plots"]) == 0
    a, b = (tmp_path / x / "timeseries.csv" for x in "ab")
    assert a.read_bytes() == b.read_bytes()
    assert not (tmp_path / "a" / "cycle.png").exists()  # --no-plots
    res = exuflap.run(None, tmp_path / "c", plots=False, structure__model="none", motion__drive="sinusoid",
                      aero__strips=6, solver__cycles=2, overrides={"motion.pitch_deg": 10})
    assert res.config.motion.pitch_deg == 10.0
    assert (tmp_path / "c" / "timeseries.csv").read_bytes() == a.read_bytes()
    # and the config in summary.json reruns the same case
    s = json.loads((tmp_path / "a" / "summary.json").read_text())
    cfg = exuflap.config.from_dict(exuflap.RunConfig, s["config"])
    exuflap.run(cfg, tmp_path / "d", plots=False)
    assert (tmp_path / "d" / "timeseries.csv").read_bytes() == a.read_bytes()


def test_run_file_and_out_stem(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "case7.toml").write_text('[structure]\nmodel = "none"\n[motion]\ndrive = "sinusoid"\n'
                                          '[aero]\nstrips = 4\n[solver]\ncycles = 1.0\n[output]\nplots = false\n')
    assert main(["run", "case7.toml", "--set", "flow.speed_m_s=7"]) == 0
    s = json.loads((tmp_path / "out" / "case7" / "summary.json").read_text())
    assert s["config"]["flow"]["speed_m_s"] == 7.0 and s["config"]["aero"]["strips"] == 4


@pytest.mark.parametrize("cmd", ["run", "sweep", "info", "identify", "plot", "compare"])
def test_help_has_an_example(cmd, capsys):
    assert main([cmd, "--help"]) == 0
    out = capsys.readouterr().out
    assert "example:" in out and f"exuflap {cmd}" in out


def test_python_m_exuflap_exit_codes(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    ok = subprocess.run([sys.executable, "-m", "exuflap", "--help"], cwd=tmp_path, env=env,
                        capture_output=True, text=True, timeout=60)
    assert ok.returncode == 0 and "example:" in ok.stdout
    bad = subprocess.run([sys.executable, "-m", "exuflap", "run", "--set", "flow.speed=1"], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2
    assert bad.stderr.strip().count("\n") == 0 and "did you mean 'speed_m_s'" in bad.stderr
    assert "Traceback" not in bad.stderr and not (tmp_path / "out").exists()


# ---------------------------------------------------------------------------------------------
# info


def _info_json(argv, capsys):
    assert main(["info", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_info_wing_file(tmp_path, capsys):
    w = tmp_path / "w.toml"
    w.write_text('name = "w"\nhalf_span_m = 0.5\nchord_m = 0.18\n[structure.plate]\nthickness_m = 0.004\n'
                 'density_kg_m3 = 200.0\n')
    d = _info_json([str(w)], capsys)
    assert d["area_m2"] == pytest.approx(2 * 0.5 * 0.18, rel=1e-12)
    assert d["aspect_ratio"] == pytest.approx(1.0 ** 2 / (2 * 0.5 * 0.18), rel=1e-12)
    if d["mass_kg"] is not None:  # one wing, plate only: rho t b c
        assert d["mass_kg"] == pytest.approx(200.0 * 0.004 * 0.5 * 0.18, rel=1e-9)
    f = d["frequencies_hz"]
    assert [x["hz"] for x in f] == sorted(x["hz"] for x in f)
    assert all(set(x) == {"mode", "hz"} and x["hz"] > 0 for x in f)
    if not f:
        assert any("frequencies" in n for n in d["notes"])  # degrades with a clear note


def test_info_run_file_mechanism_and_table(tmp_path, capsys):
    r = tmp_path / "r.toml"
    r.write_text("[motion]\nflap_amplitude_deg = 30.0\n")
    d = _info_json([str(r), "--set", "wing.chord_m=0.2"], capsys)
    assert d["chord_m"] == 0.2 and d["aspect_ratio"] == pytest.approx(2 * 0.54 / 0.2, rel=1e-12)
    ll = d["link_lengths_m"]
    assert ll is not None
    links = sorted([ll["crank_m"], ll["coupler_m"], ll["rocker_m"], ll["ground_m"]])
    assert ll["crank_m"] == links[0] and links[0] + links[3] < links[1] + links[2]  # Grashof crank-rocker
    # the default synthesis ('harmonic', Eq. 20's "mean value and amplitude"): the flap angle's
    # time mean is theta_0 and its first harmonic theta_1; 'extremes' swings theta_0 +- theta_1
    h = d["flap_harmonics_deg"]
    assert h["mean_deg"] == pytest.approx(3.16, abs=1e-6) and h["amplitude_deg"][0] == pytest.approx(30.0, abs=1e-6)
    h = _info_json([str(r), "--set", "rig.synthesis=extremes"], capsys)["flap_harmonics_deg"]
    assert h["max_deg"] == pytest.approx(3.16 + 30.0, abs=1e-6) and h["min_deg"] == pytest.approx(3.16 - 30.0, abs=1e-6)
    assert main(["info", str(r)]) == 0
    out = capsys.readouterr().out
    assert "aspect ratio" in out and "crank" in out


# ---------------------------------------------------------------------------------------------
# identify, plot


def test_identify_recovers_the_parameters_of_a_known_polar(tmp_path, capsys):
    from exuflap.aero import identify as ident
    from exuflap.aero.params import AeroOptions

    truth = ident.params_from_wing_table({"eta_s": 0.3, "cd_friction": 0.02})
    a = np.arange(-20.0, 30.5, 1.0)
    _, cl, cd, _ = ident.steady_polar(np.radians(a), 5.58, truth, AeroOptions(model="mst"))
    np.savetxt(tmp_path / "s.csv", np.column_stack([a, cl, cd]), delimiter=",", header="alpha_deg,CL,CD", comments="")
    (tmp_path / "w.toml").write_text('name = "w"\nhalf_span_m = 0.54\nchord_m = 0.1935483870967742\n')
    assert main(["identify", str(tmp_path / "s.csv"), "--wing", str(tmp_path / "w.toml"),
                 "--write", str(tmp_path / "fit.toml")]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["params"]["eta_s"] == pytest.approx(0.3, abs=1e-3)
    assert d["params"]["cd_friction"] == pytest.approx(0.02, abs=1e-4)
    w = exuflap.load_wing(tmp_path / "fit.toml")  # the written wing file is a valid wing file
    assert w.aero.eta_s == pytest.approx(0.3, abs=1e-3)
    assert main(["identify", str(tmp_path / "missing.csv"), "--wing", str(tmp_path / "w.toml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "missing.csv" in err
    # the Python API by the same names: the same fit, the same user error
    api = exuflap.identify(tmp_path / "s.csv", wing=tmp_path / "w.toml", write=tmp_path / "fit2.toml")
    assert api["params"] == d["params"] and (tmp_path / "fit2.toml").read_text() == (tmp_path / "fit.toml").read_text()
    with pytest.raises(exuflap.UserError, match="missing.csv"):
        exuflap.identify(tmp_path / "missing.csv", wing=tmp_path / "w.toml")


def test_plot_redraws_run_and_sweep(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["run", *FAST, "--out", "r", "--no-plots"]) == 0
    assert not (tmp_path / "r" / "cycle.png").exists()
    assert main(["plot", "r"]) == 0
    assert (tmp_path / "r" / "cycle.png").read_bytes()[:4] == b"\x89PNG"
    s = tmp_path / "s.toml"
    s.write_text('[structure]\nmodel = "none"\n[motion]\ndrive = "sinusoid"\n[aero]\nstrips = 4\n'
                 '[solver]\ncycles = 1.0\nstep_s = 5e-3\n[output]\nplots = false\n[sweep]\nmotion.pitch_deg = [0.0, 20.0]\n')
    assert main(["sweep", str(s), "--out", "sw", "--quiet"]) == 0
    (tmp_path / "sw" / "sweep.png").unlink()
    assert main(["plot", "sw"]) == 0
    assert (tmp_path / "sw" / "sweep.png").exists()
    (tmp_path / "sw" / "sweep.png").unlink()
    assert exuflap.plot("sw") == [Path("sw") / "sweep.png"]   # Python API, same name
    assert (tmp_path / "sw" / "sweep.png").read_bytes()[:4] == b"\x89PNG"


def test_info_without_a_file_is_the_default_case(capsys):
    """`exuflap info` with no file describes the built-in default case, as `exuflap run` runs it
    and `exuflap.info()` returns it: the paper's AR 5.58 wing and the ffrf plate's first bending
    mode (docs/validation.md section 2: 14.19 Hz)."""
    import exuflap

    d = _info_json([], capsys)
    assert d["source"] == "built-in default case" and d["file"] is None
    assert d["aspect_ratio"] == pytest.approx(5.58, rel=1e-9)
    assert d["frequencies_hz"][0]["mode"] == "bending 1"
    assert d["frequencies_hz"][0]["hz"] == pytest.approx(14.19, abs=0.01)
    assert d["frequencies_hz"] == exuflap.info()["frequencies_hz"]


def test_version_names_what_exuflap_runs_on(capsys):
    """`exuflap --version`: exit 0, one line with exuflap's and Exudyn's versions and the compiled
    Exudyn module that runs (summary.json's versions, exuflap.versions() in Python)."""
    assert main(["--version"]) == 0
    out = capsys.readouterr().out
    v = exuflap.versions()
    assert out.count("\n") == 1 and out.startswith(f"exuflap {exuflap.__version__} (exudyn {v['exudyn']} ")
    assert v["exudyn_module"] in ("exudynCPPfast", "exudynCPP") and v["exudyn_module"] in out
