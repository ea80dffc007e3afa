"""Bad input through the command line ``main([...])``: exit code 2, ONE message line that names
the file, the key and what is allowed, no traceback, and nothing written. A failing simulation:
exit 1, the message names the simulated time, no partial results.
"""
import textwrap

import pytest

import exuflap.simulate
from exuflap.cli import main
from exuflap.errors import SimulationError

WING = textwrap.dedent("""
    name = "test-wing"
    half_span_m = 0.5
    chord_m = 0.18
    [aero]
    alpha_stall_max_deg = 7.0
    alpha_stall_min_deg = -9.0
""")
FAST = '[structure]\nmodel = "none"\n[motion]\ndrive = "sinusoid"\n[aero]\nstrips = 4\n[solver]\ncycles = 1.0\nstep_s = 5e-3\n'

# id, files {name: text}, argv, substrings the one message line must contain
CASES = [
    ("missing run file", {}, ["run", "nope.toml"], ["nope.toml", "file not found"]),
    ("toml syntax", {"r.toml": "[flow\nspeed_m_s = 1\n"}, ["run", "r.toml"], ["r.toml", "TOML syntax error"]),
    ("unknown key did-you-mean", {"r.toml": "[flow]\nsped_m_s = 5.0\n"}, ["run", "r.toml"],
     ["r.toml", "flow.sped_m_s", "did you mean 'speed_m_s'"]),
    ("unknown table", {"r.toml": "[flwo]\nspeed_m_s = 5.0\n"}, ["run", "r.toml"], ["r.toml", "'flwo'", "did you mean 'flow'"]),
    ("wrong type string for number", {"r.toml": '[flow]\nspeed_m_s = "fast"\n'}, ["run", "r.toml"],
     ["r.toml", "flow.speed_m_s", "expected a number"]),
    ("wrong type bool", {"r.toml": "[output]\nplots = 3\n"}, ["run", "r.toml"], ["output.plots", "true or false"]),
    ("fractional int", {"r.toml": "[aero]\nstrips = 2.5\n"}, ["run", "r.toml"], ["aero.strips", "whole number"]),
    ("wrong type for a name", {"r.toml": "[aero]\nmodel = 3\n"}, ["run", "r.toml"], ["aero.model", "expected a string"]),
    ("negative speed --set", {}, ["run", "--set", "flow.speed_m_s=-3"], ["--set", "flow.speed_m_s", "must be > 0"]),
    ("zero speed file", {"r.toml": "[flow]\nspeed_m_s = 0\n"}, ["run", "r.toml"], ["r.toml", "flow.speed_m_s", "> 0"]),
    ("negative half span", {}, ["run", "--set", "wing.half_span_m=-0.1"], ["wing.half_span_m", "> 0"]),
    ("zero chord", {"r.toml": "[wing]\nchord_m = 0.0\n"}, ["run", "r.toml"], ["r.toml", "wing.chord_m", "> 0"]),
    ("zero density (mass)", {}, ["run", "--set", "wing.structure.plate.density_kg_m3=0"],
     ["wing.structure.plate.density_kg_m3", "> 0"]),
    ("zero thickness", {}, ["run", "--set", "wing.structure.plate.thickness_m=0"], ["thickness_m", "> 0"]),
    ("zero frequency", {}, ["run", "--set", "motion.frequency_hz=0"], ["motion.frequency_hz", "> 0"]),
    ("pitch out of range", {}, ["run", "--set", "motion.pitch_deg=95"], ["motion.pitch_deg", "<= 90"]),
    ("poisson ratio 0.5", {}, ["run", "--set", "wing.structure.plate.poisson_ratio=0.5"], ["poisson_ratio", "< 0.5"]),
    ("not finite", {}, ["run", "--set", "flow.speed_m_s=nan"], ["flow.speed_m_s", "finite"]),
    ("stall limits reversed", {"w.toml": WING.replace("alpha_stall_max_deg = 7.0", "alpha_stall_max_deg = 7.0\nalpha0_deg = 8.0"),
                               "r.toml": '[wing]\nfile = "w.toml"\n'}, ["run", "r.toml"],
     ["w.toml", "alpha_stall_min_deg", "wrong order", "alpha_stall_max_deg"]),
    ("crank-rocker cannot exist", {"r.toml": "[rig]\nground_length_m = 0.005\n"}, ["run", "r.toml"],
     ["r.toml", "rig.ground_length_m", "crank-rocker"]),
    ("step larger than quarter cycle", {"r.toml": "[solver]\nstep_s = 0.1\n"}, ["run", "r.toml"],
     ["r.toml", "solver.step_s", "quarter"]),
    ("evaluate more cycles than run", {}, ["run", "--set", "solver.evaluate_cycles=5"],
     ["solver.evaluate_cycles", "exceeds cycles"]),
    ("unknown aero model", {"r.toml": '[aero]\nmodel = "mst-stal"\n'}, ["run", "r.toml"],
     ["r.toml", "aero.model", "'mst', 'mst-stall', 'none'", "did you mean 'mst-stall'"]),
    ("unknown structure model", {}, ["run", "--set", "structure.model=fem"],
     ["structure.model", "'none', 'rigid', 'ffrf', 'beam'"]),
    ("more ffrf modes than the mesh has", {}, ["run", "--set", "structure.span_elements=1", "--set",
                                               "structure.chord_elements=1"],
     ["structure.modes", "8 modes exceed the 6 free coordinates", "structure.span_elements"]),
    ("plunge needs prescribed", {}, ["run", "--set", "motion.kind=plunge"], ["motion.kind", "structure.model = 'none'"]),
    ("missing wing file", {"r.toml": '[wing]\nfile = "nowing.toml"\n'}, ["run", "r.toml"], ["nowing.toml", "not found"]),
    ("bad key inside wing file", {"w.toml": "span = 1.0\n" + WING, "r.toml": '[wing]\nfile = "w.toml"\n'},
     ["run", "r.toml"], ["w.toml", "'span'", "known keys"]),
    ("wing file given to run", {"w.toml": WING}, ["run", "w.toml"], ["w.toml", "wing file", "run file"]),
    ("sweep file given to run", {"s.toml": FAST + "[sweep]\nmotion.pitch_deg = [0, 10]\n"}, ["run", "s.toml"],
     ["s.toml", "sweep", "exuflap sweep"]),
    ("run file given to sweep", {"r.toml": FAST}, ["sweep", "r.toml"], ["r.toml", "no [sweep] table"]),
    ("empty sweep list", {"s.toml": FAST + "[sweep]\nmotion.pitch_deg = []\n"}, ["sweep", "s.toml"],
     ["s.toml", "sweep.motion.pitch_deg", "empty list"]),
    ("zip unequal lengths", {"s.toml": FAST + '[sweep]\nmode = "zip"\nmotion.pitch_deg = [0, 10]\nflow.speed_m_s = [6.0]\n'},
     ["sweep", "s.toml"], ["s.toml", "zip", "equal length", "motion.pitch_deg: 2", "flow.speed_m_s: 1"]),
    ("bad sweep mode", {"s.toml": FAST + '[sweep]\nmode = "grd"\nmotion.pitch_deg = [0]\n'}, ["sweep", "s.toml"],
     ["s.toml", "sweep.mode", "'grid', 'zip'"]),
    ("sweep value not a list", {"s.toml": FAST + "[sweep]\nmotion.pitch_deg = 5\n"}, ["sweep", "s.toml"],
     ["sweep.motion.pitch_deg", "list"]),
    ("sweep unknown key", {"s.toml": FAST + "[sweep]\nmotion.pitch = [0, 5]\n"}, ["sweep", "s.toml"],
     ["s.toml", "sweep.motion.pitch", "did you mean 'pitch_deg'"]),
    ("bad value in one sweep case", {"s.toml": FAST + "[sweep]\nflow.speed_m_s = [6.0, -2.0]\n"}, ["sweep", "s.toml"],
     ["s.toml", "sweep case", "flow.speed_m_s", "> 0", "-2.0"]),
    ("impossible mechanism in one sweep case",
     {"s.toml": FAST.replace('drive = "sinusoid"', 'drive = "crank-rocker"') + "[sweep]\nrig.ground_length_m = [0.06, 0.005]\n"},
     ["sweep", "s.toml"], ["s.toml", "sweep case", "rig.ground_length_m"]),
    ("--set without =", {}, ["run", "--set", "flow.speed_m_s"], ["--set", "KEY=VALUE", "flow.speed_m_s"]),
    ("--set unknown key", {}, ["run", "--set", "flow.sped=4"], ["--set", "flow.sped", "did you mean 'speed_m_s'"]),
    ("--set a table", {}, ["run", "--set", "flow=3"], ["--set", "'flow'", "is a table"]),
    ("--set unreadable value", {}, ["run", "--set", "solver.cycles=three"], ["solver.cycles", "cannot read"]),
    ("--jobs not a number", {"s.toml": FAST + "[sweep]\nmotion.pitch_deg = [0]\n"}, ["sweep", "s.toml", "--jobs", "x"],
     ["--jobs", "invalid int value"]),
    ("unknown command", {}, ["runn"], ["invalid choice", "'run'"]),
    ("identify without --wing", {}, ["identify", "static.csv"], ["--wing", "required"]),
    ("info missing file", {}, ["info", "nope.toml"], ["nope.toml", "file not found"]),
    ("plot not a folder", {}, ["plot", "nodir"], ["nodir", "no such folder"]),
    ("compare not a run folder", {"m.csv": "time_s,loadcell_vertical_N,loadcell_horizontal_N\n0,1,2\n"},
     ["compare", ".", "m.csv"], ["summary.json", "not a run folder"]),
]


def _tree(root):
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


@pytest.mark.parametrize("name,files,argv,expect", CASES, ids=[c[0] for c in CASES])
def test_bad_input_exit_2_one_line(name, files, argv, expect, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    for fname, text in files.items():
        (tmp_path / fname).write_text(text)

    def must_not_run(*a, **k):  # validation must stop every case before the simulation
        raise AssertionError("simulation started on bad input")

    monkeypatch.setattr(exuflap.simulate, "run", must_not_run)
    before = _tree(tmp_path)
    rc = main(argv)
    cap = capsys.readouterr()
    assert rc == 2, cap.err
    lines = cap.err.splitlines()
    assert len(lines) == 1, cap.err
    assert lines[0].startswith("exuflap: error: ")
    assert "Traceback" not in cap.err
    for s in expect:
        assert s in lines[0], f"{s!r} not in {lines[0]!r}"
    assert _tree(tmp_path) == before  # no output folder, no temporary leftovers


def test_at_least_30_bad_inputs():
    assert len(CASES) >= 30


# ---------------------------------------------------------------------------------------------
# failed simulations: exit 1


def test_failed_simulation_exit_1_no_partial_results(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)

    def diverging(cfg, out_dir, plots):
        # the output folder was made (and checked) before the simulation started
        assert out_dir.is_dir() and not any(out_dir.iterdir())
        raise SimulationError("Newton iteration diverged", time_s=0.4375,
                              cause="time step too large for the wing's stiffness")

    monkeypatch.setattr(exuflap.simulate, "run", diverging)
    rc = main(["run", "--set", "structure.model=none", "--set", "motion.drive=sinusoid"])
    err = capsys.readouterr().err
    assert rc == 1
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert "simulated time 0.4375 s" in err and "likely cause" in err
    assert not (tmp_path / "out").exists()      # the folders made for the run went with it


def test_failed_simulation_keeps_an_existing_folder(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    old = tmp_path / "mine"
    old.mkdir()
    (old / "notes.txt").write_text("keep")

    def diverging(cfg, out_dir, plots):
        raise SimulationError("solver gave up", time_s=0.1)

    monkeypatch.setattr(exuflap.simulate, "run", diverging)
    assert main(["run", "--set", "motion.drive=sinusoid", "--out", str(old)]) == 1
    assert (old / "notes.txt").read_text() == "keep"


def test_real_divergence_exit_1(tmp_path, monkeypatch, capsys):
    """A beam-wing rig run with an absurd step (a quarter cycle) fails in Exudyn's Newton solver
    (the rigid wing no longer does: on the Lie-group link nodes the rig converges even there)."""
    monkeypatch.chdir(tmp_path)
    rc = main(["run", "--set", "structure.model=beam", "--set", "solver.step_s=0.0625", "--set", "solver.cycles=1",
               "--set", "solver.max_iterations=2", "--no-plots", "--out", "o"])
    err = capsys.readouterr().err
    assert rc == 1, f"the rig solver must fail on a quarter-cycle step (exit {rc}): {err}"
    assert "simulated time" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()
