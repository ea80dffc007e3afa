"""Interrupts and dead parents through the command line (issue 10), on real rig cases:

* Ctrl-C (SIGINT to the whole process group, as a terminal sends it) and SIGINT to the parent
  alone, on ``exuflap sweep --jobs 1`` and ``--jobs 2``: exit 130, one line, no traceback, a
  sweep.csv that lists the finished cases (``ok``, complete folders) and the others as
  ``pending``, nothing else left, no process left;
* Ctrl-C on a single ``exuflap run``: exit 130 and nothing left;
* SIGKILL of a ``--jobs 2`` sweep's parent: its workers, forkserver and resource tracker end,
  writing nothing more, and a rerun's sweep.csv is byte-identical to an uninterrupted run's.

Behaviour with generous timeouts; the times are measured by benchmarks/reliability_times.py.
"""
import csv
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from exuflap.outputs import STAGING_PREFIX
from support import wait_for

ROOT = Path(__file__).resolve().parents[1]
CASES = 6
SWEEP = ("[solver]\ncycles = 1.0\n[aero]\nstrips = 6\n[output]\nplots = false\n[sweep]\n"
         f"\"motion.pitch_deg\" = [{', '.join(str(float(2 * i)) for i in range(CASES))}]\n")

pytestmark = pytest.mark.slow


def _env():
    return {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}


def _start(args, cwd):
    return subprocess.Popen([sys.executable, "-m", "exuflap", *args], cwd=cwd, env=_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)


def _complete(out: Path):
    return sorted(p.name for p in out.iterdir() if p.is_dir() and (p / "summary.json").is_file()) \
        if out.is_dir() else []



def _group_gone(pgid):
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return True
    return False


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture
def sweep_file(tmp_path):
    p = tmp_path / "rig-sweep.toml"
    p.write_text(SWEEP)
    return p


@pytest.mark.parametrize("jobs", [1, 2])
@pytest.mark.parametrize("target", ["group", "parent"])
def test_sigint_stops_a_rig_sweep(jobs, target, tmp_path, sweep_file):
    out = tmp_path / "out"
    p = _start(["sweep", str(sweep_file), "--jobs", str(jobs), "--out", str(out), "--quiet"], tmp_path)
    try:
        wait_for(lambda: len(_complete(out)) >= 1 or p.poll() is not None, 120, "a first finished case")
        assert p.poll() is None, p.communicate()
        (os.killpg if target == "group" else os.kill)(p.pid, signal.SIGINT)
        _, err = p.communicate(timeout=60)
        wait_for(lambda: _group_gone(p.pid), 30, "no process left")
    finally:
        if not _group_gone(p.pid):
            os.killpg(p.pid, signal.SIGKILL)
    assert p.returncode == 130, err
    assert err.strip().splitlines() == ["exuflap: interrupted"] and "Traceback" not in err
    rows = _rows(out / "sweep.csv")
    status = {r["case"]: r["status"] for r in rows}
    assert len(rows) == CASES and set(status.values()) <= {"ok", "pending"}
    assert "pending" in status.values() and "ok" in status.values()
    ok = sorted(c for c, s in status.items() if s == "ok")
    assert _complete(out) == ok                               # every ok case complete, no other
    assert sorted(os.listdir(out)) == sorted(ok + ["sweep.csv"])  # no staging, no half case folder
    assert all(r["mean_loadcell_vertical_N"] == "" for r in rows if r["status"] == "pending")


def test_ctrl_c_on_a_rig_run_leaves_nothing(tmp_path):
    out = tmp_path / "run"
    p = _start(["run", "--set", "solver.cycles=60", "--no-plots", "--out", str(out)], tmp_path)
    try:
        wait_for(lambda: out.is_dir() or p.poll() is not None, 60, "the run to start")
        time.sleep(1.0)
        assert p.poll() is None
        os.killpg(p.pid, signal.SIGINT)
        _, err = p.communicate(timeout=60)
    finally:
        if not _group_gone(p.pid):
            os.killpg(p.pid, signal.SIGKILL)
    assert p.returncode == 130 and err.strip().splitlines() == ["exuflap: interrupted"], err
    assert not out.exists() and sorted(os.listdir(tmp_path)) == []


def test_a_killed_parent_leaves_no_workers_and_a_rerun_is_byte_identical(tmp_path, sweep_file):
    ref, out = tmp_path / "ref", tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "exuflap", "sweep", str(sweep_file), "--jobs", "2", "--out", str(ref),
                        "--quiet"], cwd=tmp_path, env=_env(), capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    p = _start(["sweep", str(sweep_file), "--jobs", "2", "--out", str(out), "--quiet"], tmp_path)
    try:
        wait_for(lambda: len(_complete(out)) >= 1 or p.poll() is not None, 120, "a first finished case")
        assert p.poll() is None
        os.kill(p.pid, signal.SIGKILL)
        p.wait(30)
        at_kill = set(_complete(out))
        wait_for(lambda: _group_gone(p.pid), 30, "workers, forkserver and resource tracker to end")
    finally:
        if not _group_gone(p.pid):
            os.killpg(p.pid, signal.SIGKILL)
    # nothing more written after the kill: a case that was publishing at that instant at most
    assert len(set(_complete(out)) - at_kill) <= 1 and len(_complete(out)) < CASES
    # The workers end themselves and leave no staging folder. SIGKILL cannot be handled: the
    # parent publishes sweep.csv after every finished case and may die in the middle of it, so
    # its own staging folder beside sweep.csv is the only one allowed; the rerun removes it
    # (staging folders of dead exuflap processes go when an output folder is prepared).
    left = [x for x in out.rglob("*") if STAGING_PREFIX in x.name]
    assert all(x.parent == out and x.name.startswith(f"{STAGING_PREFIX}{p.pid}@") for x in left), left
    # what such a kill leaves, whether or not this one hit the publishing instant
    (out / f"{STAGING_PREFIX}{p.pid}@{socket.gethostname()}-0badf00d").mkdir(exist_ok=True)
    r = subprocess.run([sys.executable, "-m", "exuflap", "sweep", str(sweep_file), "--jobs", "2", "--out", str(out),
                        "--quiet"], cwd=tmp_path, env=_env(), capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "from complete folders of an earlier run" in r.stdout
    assert not [x for x in out.rglob("*") if STAGING_PREFIX in x.name]
    assert (out / "sweep.csv").read_bytes() == (ref / "sweep.csv").read_bytes()
    for case in _complete(ref):
        assert (out / case / "timeseries.csv").read_bytes() == (ref / case / "timeseries.csv").read_bytes()
