"""The benchmark scripts run and print what their docstrings promise (tiny settings; no timing
is asserted: speed is measured by running them, never in tests)."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


def _lines(script, *args):
    out = subprocess.run([sys.executable, str(ROOT / "benchmarks" / script), *args], cwd=ROOT,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    return [json.loads(line) for line in out.stdout.splitlines() if line.strip()]


def test_aero_kernel_benchmark():
    out = _lines("aero_kernel.py", "--repeat", "1", "--replay-cycles", "0.1")
    rows = [r for r in out if r["benchmark"] == "aero_kernel"]
    assert {(r["lag"], r["strips"]) for r in rows} == {(lag, n) for lag in ("fixed-k", "filter") for n in (20, 200, 20000)}
    assert all(r["unit"] == "strips/s" and r["value"] > 0 for r in rows)
    # the lifting line's cost against the uniform option, both lags, regimes free and held
    ind = [r for r in out if r["benchmark"] == "aero_kernel_induced" and r["regimes"] != "coupling-replay"]
    assert {(r["lag"], r["regimes"]) for r in ind} == {(lag, m) for lag in ("fixed-k", "filter") for m in ("free", "held")}
    assert all(r["ratio"] > 1.0 and r["strips_per_wing"] == 20 and r["separated_strips"] > 0 for r in ind)
    # the implicit coupling's own calls replayed: Newton iterates reuse the influence matrices
    rep = [r for r in out if r["benchmark"] == "aero_kernel_induced" and r["regimes"] == "coupling-replay"]
    assert len(rep) == 1 and rep[0]["calls"] > 10 and 0.0 < rep[0]["influence_built_share"] < 1.0
    # the compiled kernels (aero.kernel, the test install has numba) timed in the same rounds
    assert all(r["lifting_line_compiled_s_per_call"] > 0.0 and r["compiled_ratio"] > 0.0 for r in ind + rep)
    # the compiled uniform kernel: one loop, far cheaper than its numpy path (measured ~1/9)
    assert all(0.0 < r["uniform_compiled_s_per_call"] < 0.5 * r["uniform_s_per_call"]
               and r["compiled_ratio_to_compiled_uniform"] > 1.0 for r in ind + rep)


def test_rig_cycle_benchmark_lines_and_work_counters():
    """Default + prescribed variants and the profile line: the default is its own reference
    (ratio 1), the shares add up to 1, and the work counters are those of the implicit
    coupling: more than one evaluation per step (Newton), fewer than one re-solve per step."""
    rows = _lines("rig_cycle.py", "--variants", "default,prescribed", "--repeat", "1", "--cycles", "1.5",
                  "--no-accuracy")
    var = {r["variant"]: r for r in rows if r["benchmark"] == "rig_cycle"}
    assert set(var) == {"default", "prescribed"} and var["default"]["ratio_to_reference"] == 1.0
    assert var["default"]["wall_s_per_cycle"] > 0 and "cores" in var["default"]["machine"]
    prof = next(r for r in rows if r["benchmark"] == "rig_cycle_profile")
    shares = sum(prof[k] for k in ("share_exudyn", "share_coupling_adapter", "share_kernel", "share_recorder",
                                   "share_states"))
    assert 0.0 < prof["share_states"] < 0.2         # the stored states are recorded, and cheaply
    assert shares == pytest.approx(1.0, abs=0.005)
    assert 2.0 < prof["evaluations_per_step"] < 15.0 and 0.0 <= prof["resolves_per_step"] < 1.0


def test_rig_cycle_no_air_variants_are_the_floor_without_strip_loads():
    """The air-off variants (the floor of Exudyn's own work and the recorder): no strip
    evaluation at all, so the coupling's and the kernel's shares are 0 and Exudyn's is most."""
    rows = _lines("rig_cycle.py", "--variants", "no-air,spar-film-no-air", "--repeat", "1", "--cycles", "1.5",
                  "--no-accuracy", "--profile-variant", "spar-film-no-air")
    var = {r["variant"]: r for r in rows if r["benchmark"] == "rig_cycle"}
    assert set(var) == {"no-air", "spar-film-no-air"}
    assert var["spar-film-no-air"]["structure"] == "spar" and var["no-air"]["structure"] == "ffrf"
    prof = next(r for r in rows if r["benchmark"] == "rig_cycle_profile")
    assert prof["variant"] == "spar-film-no-air" and prof["evaluations_per_step"] == 0.0
    assert prof["share_coupling_adapter"] == 0.0 and prof["share_kernel"] == 0.0
    assert prof["share_exudyn"] > 0.5


def test_rig_cycle_spar_accuracy_is_a_multi_cycle_mean():
    """The spar wing's accuracy line (tiny settings: 4 cycles, a 2 ms reference): the mean over
    cycles 3..N with the standard errors of both runs' cycle means, against the 0.5 % tolerance;
    the reference re-solves its steps' regimes (not asserted: it is the script's own setting)."""
    rows = _lines("rig_cycle.py", "--variants", "spar-film", "--repeat", "1", "--cycles", "1.5", "--no-profile",
                  "--accuracy-variants", "spar-film", "--reference-step", "0.002", "--check-steps", "default",
                  "--accuracy-cycles", "4")
    acc = next(r for r in rows if r["benchmark"] == "rig_cycle_accuracy")
    assert acc["variant"] == "spar-film" and acc["cycles"] == "3..4" and acc["tolerance"] == 0.005
    assert acc["step_s"] == 0.00390625 and acc["reference_step_s"] == 0.002
    for k in ("loadcell_vertical_N", "loadcell_horizontal_N"):
        assert acc["standard_error"][k] > 0.0 and acc["reference_standard_error"][k] > 0.0
        assert acc["relative_error"][k] == pytest.approx(
            abs(acc["mean"][k] - acc["reference_mean"][k]) / abs(acc["reference_mean"][k]), rel=1e-3, abs=1e-4)
    assert acc["mean"]["loadcell_vertical_N"] > 3.0     # the pitch-20 film wing's mean lift


def test_coupling_evaluate_benchmark_pieces():
    rows = _lines("coupling_evaluate.py", "--calls", "20", "--repeat", "1")
    pieces = [r["piece"] for r in rows]
    assert pieces[0] == "evaluate (all)" and "kernel strips.evaluate" in pieces and rows[0]["share_of_evaluate"] == 1.0
    assert rows[0]["strips"] == 40 and all(r["us_per_call"] > 0 for r in rows)


def test_sweep_throughput_benchmark_on_the_example_sweep():
    """Through the CLI with 1 and 2 processes: both exit 0, the 6-case example sweep's bound for
    2 workers is 2, and the speed-up is reported against the 1-process run."""
    rows = _lines("sweep_throughput.py", "--file", str(ROOT / "runs" / "example-sweep.toml"), "--repeat", "1")
    by = {r["jobs"]: r for r in rows}
    assert set(by) == {1, 2} and all(r["exit_code"] == 0 and r["cases"] == 6 for r in rows)
    assert by[1]["speedup_vs_1"] == 1.0 and by[2]["ideal_speedup"] == 2.0
    assert by[2]["speedup_vs_1"] == pytest.approx(by[1]["wall_s"] / by[2]["wall_s"], rel=0.05)  # walls printed to 0.01 s


def test_animate_cost_benchmark_lines(tmp_path):
    """The default case, its GIF animation in this process, and the states on / off runs: the
    ratio is animation time / the run's timing.wall_s, the files are there and not empty."""
    rows = _lines("animate_cost.py", "--repeat", "1", "--cycles", "1", "--formats", "gif", "--no-cli")
    cost = next(r for r in rows if r["benchmark"] == "animate_cost")
    assert cost["format"] == "gif" and cost["frames"] == 64 and cost["states_bytes"] > 0 and cost["animation_bytes"] > 0
    assert cost["ratio_to_run_wall"] == pytest.approx(cost["animate_s"] / cost["run_wall_s"], rel=0.05)
    over = next(r for r in rows if r["benchmark"] == "states_overhead")
    assert over["with_s"] > 0 and over["without_s"] > 0


@pytest.mark.slow
def test_reliability_times_benchmark_lines():
    """Tiny settings: one SIGINT to a --jobs 2 sweep's parent and one to a single run, one bad
    scheduler address, one killed parent; the behaviour beside each time is what the issue asks
    (exit 130 with pending cases and nothing left; exit 2; every process ended)."""
    rows = _lines("reliability_times.py", "--cases", "4", "--cycles", "1", "--jobs", "2", "--targets", "parent",
                  "--servers", "http-status", "--delay", "0.2")
    sig = [r for r in rows if r["measure"] == "sigint"]
    assert {(r["command"], r["jobs"]) for r in sig} == {("sweep", 2), ("run", 1)}
    for r in sig:
        assert r["exit_code"] == 130 and not r["traceback"] and r["processes_left"] == 0 and r["left"] == []
        assert r["seconds"] > 0
    sw = next(r for r in sig if r["command"] == "sweep")
    assert set(sw["statuses"]) <= {"ok", "pending"} and sum(sw["statuses"].values()) == 4
    sch = next(r for r in rows if r["measure"] == "scheduler")
    assert sch["exit_code"] == 2 and "HTTP server" in sch["message"] and not sch["traceback"]
    orph = next(r for r in rows if r["measure"] == "orphans")
    assert orph["all_ended"] and orph["processes_left"] == 0


def test_ancf_trapeze_benchmark():
    """benchmarks/ancf_trapeze.py on a coarse mesh, two torques: the plate stiffens (secant
    stiffness above the linear plate FE's, more at the larger torque), as its estimate does."""
    rows = _lines("ancf_trapeze.py", "--mesh", "6x2", "--angles", "5,30")
    assert [r["linear_deg"] for r in rows] == [5.0, 30.0]
    assert 1.0 < rows[0]["secant_ratio_ancf"] < rows[1]["secant_ratio_ancf"]
    assert 1.0 < rows[0]["secant_ratio_estimate"] < rows[1]["secant_ratio_estimate"]


def test_spar_orbits_period_detection():
    """benchmarks/spar_orbits.locked_period: the period a sequence of cycle means repeats with
    over its last 40 cycles; None for an aperiodic one or one that repeats only approximately."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import spar_orbits

    rng = np.random.default_rng(3)
    pattern = rng.normal(4.7, 0.05, 7)
    locked = np.concatenate([rng.normal(4.7, 0.05, 25), np.tile(pattern, 12)])
    assert spar_orbits.locked_period(locked) == 7
    assert spar_orbits.locked_period(np.full(60, 4.7)) == 1
    assert spar_orbits.locked_period(rng.normal(4.7, 0.05, 150)) is None
    assert spar_orbits.locked_period(locked + rng.normal(0.0, 1e-5, locked.size)) is None
    t = np.linspace(0.0, 1.0, 401)                  # 4 cycles of 0.25 s: cycles 3 and 4 averaged
    assert np.allclose(spar_orbits.cycle_means(t, np.floor(t / 0.25 - 1e-9), 0.25), [2.0, 3.0])


def test_spar_orbits_benchmark_lines():
    """Tiny settings: one realization of the one-solve scheme over 4 cycles; the ensemble line
    carries its mean; the mean vertical load cell is the spar wing's (4-5 N at pitch 20)."""
    rows = _lines("spar_orbits.py", "--cycles", "4", "--tolerances", "1e-4", "--max-iterations", "1")
    run = next(r for r in rows if r["benchmark"] == "spar_orbit")
    ens = next(r for r in rows if r["benchmark"] == "spar_orbit_ensemble")
    assert run["max_iterations"] == 1 and run["step_s"] == 0.00390625 and run["wall_s"] > 0
    assert 4.0 < run["mean_loadcell_vertical_N"] < 5.2 and run["period_cycles_vertical"] is None
    assert ens["runs"] == 1 and ens["mean_loadcell_vertical_N"] == run["mean_loadcell_vertical_N"]
