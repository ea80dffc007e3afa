"""Issue 10 through the commands, class by class (table-driven): never lose a user's file,
unwritable outputs, missing input checks and honest failure messages. (Interrupts and dead
parents through the command line: tests/test_reliability_processes.py.)

Every case checks behaviour: the exit code, the one message line, which files are left (and
that nothing else changed). Prescribed runs (structure.model = "none") keep it quick; a few rig
runs check the failure messages of the Exudyn solver.
"""
import errno
import os
import shutil
from pathlib import Path

import pytest

import exuflap
from exuflap.cli import main
from support import make_tree

FAST = ["--set", "structure.model=none", "--set", "motion.drive=sinusoid", "--set", "aero.strips=4",
        "--set", "solver.cycles=1.5", "--set", "solver.step_s=0.005"]
SWEEP = ('[structure]\nmodel = "none"\n[motion]\ndrive = "sinusoid"\n[aero]\nstrips = 4\n'
         '[solver]\ncycles = 1.5\nstep_s = 5.0e-3\n[output]\nplots = false\n')
RUN_SET = {"timeseries.csv", "summary.json", "cycle.png"}


def tree(root: Path) -> dict:
    return {str(p.relative_to(root)): (p.read_bytes() if p.is_file() else None) for p in sorted(root.rglob("*"))}


def one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("exuflap: ") and "Traceback" not in err
    return lines[0]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A finished prescribed run folder (copied by the tests that damage it)."""
    d = tmp_path_factory.mktemp("run")
    assert main(["run", *FAST, "--out", str(d / "run")]) == 0
    return d / "run"


@pytest.fixture
def measured(tmp_path, run_dir):
    """A 'measurement' made from the run itself (so that compare has something to align)."""
    import numpy as np

    res = exuflap.results.Result.read(run_dir)
    t = res.columns["time_s"]
    p = tmp_path / "m.csv"
    np.savetxt(p, np.column_stack([t, res.columns["lift_N"], res.columns["thrust_N"]]), delimiter=",",
               header="time_s,loadcell_vertical_N,loadcell_horizontal_N", comments="")
    return p


# ---------------------------------------------------------------------------------------------
# Data loss: only exuflap's own names are replaced or removed



# id, files before, argv (after 'exuflap'), exit code, names that must exist afterwards, what the
# error line says (exit 2)
OWN = [
    ("run --out . keeps the folder's files", {"notes.txt": "mine", "data/x.csv": "1"},
     ["run", *FAST, "--out", "."], 0, ["notes.txt", "data/x.csv", *RUN_SET], None),
    ("run --out mine keeps unrelated files", {"mine/notes.txt": "mine", "mine/a.png": "mine"},
     ["run", *FAST, "--out", "mine"], 0, ["mine/notes.txt", "mine/a.png", *(f"mine/{n}" for n in RUN_SET)], None),
    ("run --out FILE is a user error", {"f.txt": "mine"}, ["run", *FAST, "--out", "f.txt"], 2, ["f.txt"],
     "f.txt: is a file, not a folder"),
    ("a folder where the run writes a file", {"r/summary.json/keep": "mine"}, ["run", *FAST, "--out", "r"], 2,
     ["r/summary.json/keep"], "is a folder where exuflap writes its file 'summary.json'"),
    ("sweep --out keeps unrelated files", {"s.toml": SWEEP + "[sweep]\nmotion.pitch_deg = [0.0]\n",
                                           "sw/README": "mine"},
     ["sweep", "s.toml", "--out", "sw", "--quiet"], 0, ["sw/README", "sw/sweep.csv", "sw/sweep.png"], None),
    ("a file where a case folder goes", {"s.toml": SWEEP + "[sweep]\nmotion.pitch_deg = [0.0]\n"},
     ["sweep", "s.toml", "--out", "sw", "--quiet"], 2, [], "is a file where exuflap writes a case folder"),
    ("compare --out must be a .json", {}, ["compare", "RUN", "m.csv", "--out", "notes.txt"], 2, [],
     "give a file name ending in .json"),
    ("identify --write onto a folder", {"s.csv": "alpha_deg,CL,CD\n" + "".join(f"{a},{0.08 * a},{0.02}\n"
                                                                              for a in range(-10, 11)),
                                        "w.toml": 'half_span_m = 0.54\nchord_m = 0.19\n', "out.toml/x": "mine"},
     ["identify", "s.csv", "--wing", "w.toml", "--write", "out.toml"], 2, ["out.toml/x"],
     "is a folder where exuflap writes its file 'out.toml'"),
]


@pytest.mark.parametrize("name,files,argv,rc,left,msg", OWN, ids=[c[0] for c in OWN])
def test_only_own_outputs_are_replaced(name, files, argv, rc, left, msg, tmp_path, monkeypatch, capsys,
                                       run_dir, measured):
    monkeypatch.chdir(tmp_path)
    make_tree(tmp_path, files)
    if name == "a file where a case folder goes":
        from exuflap.results import config_hash
        from exuflap.sweeps import load_sweep

        (tmp_path / "sw").mkdir()
        (tmp_path / "sw" / config_hash(load_sweep(tmp_path / "s.toml")[3][0][1])).write_text("mine")
    argv = [str(run_dir) if a == "RUN" else a for a in argv]
    before = {k: v for k, v in tree(tmp_path).items() if k in files}
    assert main(argv) == rc
    err = capsys.readouterr().err
    if rc == 2:
        assert msg in one_line(err)
    for rel in left:
        assert (tmp_path / rel).exists(), rel
    after = tree(tmp_path)
    assert {k: after.get(k) for k in before} == before          # the user's files are untouched
    assert not [k for k in after if ".exuflap-staging" in k or ".old-" in k or ".tmp-" in k]


def test_a_rerun_replaces_its_own_set(tmp_path, monkeypatch, capsys):
    """A rerun with --no-plots removes the first run's plot (else a PNG of other data would sit
    beside the new files); the result folder has the umask's mode, not 0700."""
    monkeypatch.chdir(tmp_path)
    old = os.umask(0o022)
    try:
        assert main(["run", *FAST, "--out", "r"]) == 0
        (tmp_path / "r" / "keep.txt").write_text("mine")
        assert main(["run", *FAST, "--set", "flow.speed_m_s=7", "--out", "r", "--no-plots"]) == 0
    finally:
        os.umask(old)
    assert sorted(os.listdir(tmp_path / "r")) == ["keep.txt", "states.npz", "summary.json", "timeseries.csv"]
    assert ((tmp_path / "r").stat().st_mode & 0o777) == 0o755


# ---------------------------------------------------------------------------------------------
# Outputs that cannot be written: one line naming the path and the OS's reason


def _fail_under(monkeypatch, func, under, err):
    real = getattr(os, func)

    def fake(path, *a, **k):
        if str(os.path.abspath(path)).startswith(str(under)):
            raise OSError(err, os.strerror(err), str(path))
        return real(path, *a, **k)

    monkeypatch.setattr(os, func, fake)


def _argv(cmd, out, run_dir, measured):
    s = Path("s.toml")
    return {"run": ["run", *FAST, "--out", str(out)],
            "sweep": ["sweep", str(s), "--out", str(out), "--quiet"],
            "compare": ["compare", str(run_dir), str(measured), "--out", str(Path(out) / "c.json")],
            "identify": ["identify", "st.csv", "--wing", "w.toml", "--write", str(Path(out) / "fit.toml")],
            "plot": ["plot", str(out)]}[cmd]


COMMANDS = ["run", "sweep", "compare", "identify", "plot"]
# id, how the place is made unusable, exit code, what the one line says
PLACES = [
    ("under a file", "under-file", 2, "Not a directory (", "is a file, not a folder)"),
    ("read-only", "read-only", 2, "Read-only file system", None),
    ("in /proc", "proc", 2, "/proc/", None),
]


@pytest.mark.parametrize("cmd", COMMANDS)
@pytest.mark.parametrize("name,how,rc,say,say2", PLACES, ids=[p[0] for p in PLACES])
def test_unusable_output_places(name, how, rc, say, say2, cmd, tmp_path, monkeypatch, capsys, run_dir, measured):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "s.toml").write_text(SWEEP + "[sweep]\nmotion.pitch_deg = [0.0]\n")
    (tmp_path / "st.csv").write_text("alpha_deg,CL,CD\n" + "".join(f"{a},{0.08 * a},0.02\n" for a in range(-10, 11)))
    (tmp_path / "w.toml").write_text("half_span_m = 0.54\nchord_m = 0.19\n")
    if cmd == "plot" and how != "under-file":
        shutil.copytree(run_dir, tmp_path / "out")       # plot redraws an existing folder
    if how == "under-file":
        (tmp_path / "f.txt").write_text("mine")
        out = tmp_path / "f.txt" / "out"
        if cmd == "plot":
            say, say2 = "f.txt/out: no such folder", None   # plot reads its folder first
    elif how == "read-only":
        out = tmp_path / "out"
        if cmd != "plot":
            out.mkdir(exist_ok=True)
        _fail_under(monkeypatch, "mkdir", out, errno.EROFS)
    else:
        out = Path("/proc/exuflap-test/out")
        if cmd == "plot":
            out = Path("/proc/self")
            say = "/proc/self: neither a run folder"
    before = tree(tmp_path)
    assert main(_argv(cmd, out, run_dir, measured)) == rc
    line = one_line(capsys.readouterr().err)
    assert say in line, line
    if say2:
        assert say2 in line, line
    assert tree(tmp_path) == before


@pytest.mark.parametrize("cmd", ["run", "sweep", "compare", "identify", "plot"])
def test_a_full_disk_mid_write_is_exit_1_with_one_line(cmd, tmp_path, monkeypatch, capsys, run_dir, measured):
    """ENOSPC while the results are written (injected into os.replace, the publishing step, and
    into the staged file writes): exit 1 for a run or sweep, the same one line naming the path,
    and the output folder as it was."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "s.toml").write_text(SWEEP + "[sweep]\nmotion.pitch_deg = [0.0]\n")
    (tmp_path / "st.csv").write_text("alpha_deg,CL,CD\n" + "".join(f"{a},{0.08 * a},0.02\n" for a in range(-10, 11)))
    (tmp_path / "w.toml").write_text("half_span_m = 0.54\nchord_m = 0.19\n")
    out = tmp_path / "out"
    shutil.copytree(run_dir, out)            # an earlier run's files are there (and must stay)
    (out / "notes.txt").write_text("mine")
    before = tree(tmp_path)
    real = os.replace

    def replace(src, dst):
        if ".exuflap-staging" in str(src):
            raise OSError(errno.ENOSPC, "No space left on device", str(dst))
        return real(src, dst)

    monkeypatch.setattr(os, "replace", replace)
    rc = main(_argv(cmd, out, run_dir, measured))
    line = one_line(capsys.readouterr().err)
    assert rc == 1 and "No space left on device" in line and str(out) in line, line
    if cmd != "sweep":        # (a sweep's case fails first; its sweep.csv then cannot be written)
        assert line.endswith(": cannot write: No space left on device"), line
    assert tree(tmp_path) == before          # the earlier files as they were, no staging left


# ---------------------------------------------------------------------------------------------
# Input checks that were missing: exit 2, one line naming the file (and line / key), nothing written


def _measured_text(measured: Path, edit=None) -> str:
    lines = measured.read_text().splitlines()
    if edit:
        lines = edit(lines)
    return "\n".join(lines) + "\n"


def _set_field(lines, line_no, col, text):
    """``lines`` with field ``col`` of file line ``line_no`` (1-based, header = 1) replaced."""
    out = list(lines)
    f = out[line_no - 1].split(",")
    f[col] = text
    out[line_no - 1] = ",".join(f)
    return out


def _cut_run(run: Path, how):
    ts = run / "timeseries.csv"
    data = ts.read_bytes()
    if how == "mid-line":
        ts.write_bytes(data[: len(data) - 37])
    elif how == "whole lines":
        ts.write_bytes(b"".join(data.splitlines(keepends=True)[:-10]))
    elif how == "summary":
        s = run / "summary.json"
        s.write_bytes(s.read_bytes()[:200])


# id, setup(tmp, run_copy, measured) -> argv, exit code, substrings of the line
CHECKS = [
    ("compare: a NaN in a measured row",
     lambda t, r, m: (m.write_text(_measured_text(m, lambda ls: _set_field(ls, 7, 1, "nan"))),
                      ["compare", str(r), str(m)])[1], 2, ["m.csv", "line 7", "'loadcell_vertical_N'", "nan is not a finite"]),
    ("compare: an inf in a measured row",
     lambda t, r, m: (m.write_text(_measured_text(m, lambda ls: _set_field(ls, 12, 2, "-inf"))),
                      ["compare", str(r), str(m)])[1], 2, ["line 12", "-inf is not a finite"]),
    ("compare: a UTF-8 BOM header is accepted",
     lambda t, r, m: (m.write_bytes(b"\xef\xbb\xbf" + m.read_bytes()), ["compare", str(r), str(m)])[1], 0, []),
    ("compare: too few samples names the file",
     lambda t, r, m: (m.write_text(_measured_text(m, lambda ls: ls[:3])), ["compare", str(r), str(m)])[1], 2,
     ["m.csv", "too few measured samples"]),
    ("compare: timeseries.csv cut mid-line",
     lambda t, r, m: (_cut_run(r, "mid-line"), ["compare", str(r), str(m)])[1], 2, ["timeseries.csv", "truncated"]),
    ("compare: timeseries.csv cut at a line end",
     lambda t, r, m: (_cut_run(r, "whole lines"), ["compare", str(r), str(m)])[1], 2,
     ["timeseries.csv", "data rows, summary.json says"]),
    ("plot: a damaged run folder",
     lambda t, r, m: (_cut_run(r, "mid-line"), ["plot", str(r)])[1], 2, ["timeseries.csv", "truncated or damaged"]),
    ("plot: a damaged summary.json",
     lambda t, r, m: (_cut_run(r, "summary"), ["plot", str(r)])[1], 2, ["summary.json", "not valid JSON"]),
    ("plot: a sweep.csv with garbage rows",
     lambda t, r, m: ((t / "sw").mkdir(), (t / "sw" / "sweep.csv").write_text(
         "case,status,error,motion.pitch_deg,mean_lift_N\n0123456789ab,ok,,0.0,1.5\n\x00\x01garbage,,\n"),
         ["plot", str(t / "sw")])[-1], 2, ["sweep.csv", "line 3"]),
    ("sweep: the same key written twice",
     lambda t, r, m: ((t / "s.toml").write_text(SWEEP + '[sweep]\nmotion.pitch_deg = [0.0]\n"motion.pitch_deg" = [5.0]\n'),
                      ["sweep", str(t / "s.toml"), "--out", str(t / "sw")])[1], 2,
     ["s.toml", "sweep.motion.pitch_deg", 'motion.pitch_deg and "motion.pitch_deg" name the same key']),
    ("identify: all rows at one angle",
     lambda t, r, m: ((t / "st.csv").write_text("alpha_deg,CL,CD\n" + "5,0.4,0.05\n" * 6),
                      (t / "w.toml").write_text("half_span_m = 0.54\nchord_m = 0.19\n"),
                      ["identify", str(t / "st.csv"), "--wing", str(t / "w.toml"), "--write", str(t / "fit.toml")])[-1],
     2, ["st.csv", "alpha_deg", "all 6 rows are at alpha_deg = 5"]),
    ("run: a mesh too large for this machine",
     lambda t, r, m: ["run", "--set", "structure.span_elements=200", "--set", "structure.chord_elements=50",
                      "--out", str(t / "big")], 2, ["--set", "GB of memory", "available"]),
    ("run: absurd geometry",
     lambda t, r, m: ["run", "--set", "wing.half_span_m=1e6", "--out", str(t / "huge")], 2,
     ["wing.half_span_m", "times longer than wide", "at most 100"]),
]


@pytest.mark.parametrize("name,setup,rc,expect", CHECKS, ids=[c[0] for c in CHECKS])
def test_input_checks(name, setup, rc, expect, tmp_path, monkeypatch, capsys, run_dir, measured):
    monkeypatch.chdir(tmp_path)
    run = tmp_path / "run"
    shutil.copytree(run_dir, run)
    for p in run.glob("*.png"):
        p.unlink()                                # so that a PNG left behind would show
    argv = setup(tmp_path, run, measured)
    before = tree(tmp_path)
    assert main(argv) == rc
    cap = capsys.readouterr()
    if rc:
        line = one_line(cap.err)
        for s in expect:
            assert s in line, line
        assert tree(tmp_path) == before           # nothing written, no PNG left behind
    else:
        assert (run / "compare.json").exists()


def test_info_on_a_mesh_too_large_names_both_figures_instead_of_exhausting_memory(tmp_path, capsys):
    """``info`` gives what it can (planform, mass, mechanism) and, instead of the clamped-wing
    frequencies it would need ~80 GB for, a note with the estimate and the memory available."""
    import json

    wing = Path(exuflap.__file__).parents[1] / "wings" / "rect-ar558.toml"
    assert main(["info", str(wing), "--set", "structure.span_elements=200", "--set", "structure.chord_elements=50",
                 "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["frequencies_hz"] == [] and d["area_m2"] > 0
    note = " ".join(d["notes"])
    for s in ("structure.span_elements = 200", "GB of memory", "GB available", "reduce structure.span_elements"):
        assert s in note, note


# ---------------------------------------------------------------------------------------------
# Honest failure messages (rig runs that diverge)


RIG = ["--set", "solver.cycles=1", "--set", "aero.strips=6", "--no-plots"]
# id, --set values, must say, must not say
DIVERGING = [
    ("density 1e300", ["flow.density_kg_m3=1e300"],
     ["non-physical inputs: flow.density_kg_m3 = 1e+300 kg/m^3", "became"], ["solver.step_s"]),
    ("a 1e6 m link", ["rig.ground_length_m=1e6", "rig.synthesis=extremes"],
     ["non-physical inputs: rig.ground_length_m = 1e+06 m"],
     ["solver.step_s"]),
    ("a step too large", ["structure.model=beam", "solver.step_s=0.0625", "solver.max_iterations=2"],
     ["Newton iterations did not converge", "solver.step_s (0.0625 s)"], ["non-physical"]),
]


@pytest.mark.parametrize("name,sets,say,not_say", DIVERGING, ids=[d[0] for d in DIVERGING])
def test_a_diverging_run_names_what_it_saw(name, sets, say, not_say, tmp_path, monkeypatch, capfd):
    monkeypatch.chdir(tmp_path)
    argv = ["run", *RIG, *[x for s in sets for x in ("--set", s)], "--out", "o"]
    assert main(argv) == 1
    cap = capfd.readouterr()
    line = [x for x in cap.err.splitlines() if x.startswith("exuflap: ")]
    assert len(line) == 1 and line[0].startswith("exuflap: simulation failed: "), cap.err
    for s in say:
        assert s in line[0], line[0]
    for s in not_say:
        assert s not in line[0], line[0]
    assert "DYNAMIC SOLVER FAILED" not in cap.out + cap.err      # Exudyn's banner is quieted
    assert not (tmp_path / "o").exists()
