"""Interrupts and dead parents (exuflap.interrupts): a SIGINT ends an Exudyn solve after its
current step and leaves as KeyboardInterrupt (not as a solver failure); plain Python code is
interrupted at once; a few renames are held; sweep workers stop when their parent stops the
pool or dies, and then leave nothing behind (issue 10).

Behaviour only (what ended, with which exception, what is left on disk, which processes are
left), with generous timeouts; the times themselves are measured by
benchmarks/reliability_times.py.
"""
import multiprocessing
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pytest

from exuflap import interrupts, outputs

import interrupt_helpers as H
from support import wait_for

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


def sigint_after(seconds, times=1, gap=0.05):
    def go():
        time.sleep(seconds)
        for _ in range(times):
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(gap)
    th = threading.Thread(target=go, daemon=True)
    th.start()
    return th


@pytest.fixture(autouse=True)
def fresh_flag():
    interrupts.reset()
    yield
    interrupts.reset()


# id, body(run), SIGINTs, delay: what each section does with a Ctrl-C
def _solve(n):
    return H.exudyn_solve(n)


def test_sigint_ends_an_exudyn_solve_after_the_current_step():
    """Without the section, Exudyn reports the KeyboardInterrupt raised in a hook as a solver
    failure (ModelError); inside it the solve stops at the next step and KeyboardInterrupt
    leaves the section. The flag tells the cause."""
    steps = 5000                               # ~10 s if not stopped
    sigint_after(0.3)
    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        H.exudyn_solve(steps)
    assert time.monotonic() - t0 < 5.0 and interrupts.requested()


def test_a_second_sigint_escapes_a_solve_at_once():
    import exudyn as exu
    import exudyn.itemInterface as ii

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    n = mbs.AddNode(ii.NodePoint(referenceCoordinates=[0, 0, 0]))
    mbs.AddObject(ii.MassPoint(mass=1.0, nodeNumber=n))
    mbs.Assemble()
    calls = []

    def stuck(mbs, t):              # a hook that ignores the flag: only a second SIGINT gets out
        calls.append(t)
        time.sleep(0.002)
        return True

    mbs.SetPostStepUserFunction(stuck)
    ss = exu.SimulationSettings()
    ss.timeIntegration.numberOfSteps = 5000
    ss.timeIntegration.endTime = 5.0
    ss.timeIntegration.verboseMode = 0
    ss.solution.file.write = False
    sigint_after(0.3, times=2, gap=0.2)
    with pytest.raises(KeyboardInterrupt):
        with interrupts.solver_section():
            mbs.SolveDynamic(ss)
    assert len(calls) < 2500


def test_plain_python_is_interrupted_at_once_and_held_sections_finish_first():
    sigint_after(0.1)
    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        with interrupts.handled():
            while time.monotonic() - t0 < 10:
                time.sleep(0.01)
    assert time.monotonic() - t0 < 5
    done = []
    sigint_after(0.05)
    with pytest.raises(KeyboardInterrupt):
        with interrupts.handled():
            with interrupts.held():
                time.sleep(0.3)                # the signal arrives here ...
                done.append("renames")         # ... and this still runs
    assert done == ["renames"]


def test_an_interrupted_case_publishes_nothing(tmp_path):
    old = outputs.replacing(tmp_path / "case", outputs.RUN)
    with old as st:
        st.path("timeseries.csv").write_text("old\n")
        st.path("summary.json").write_text("old\n")
    before = sorted(os.listdir(tmp_path / "case"))
    sigint_after(0.3)
    with interrupts.handled():
        assert H.slow_case(tmp_path / "case", 10.0, "exudyn") == "pending"
        assert H.slow_case(tmp_path / "new", 10.0) == "pending"        # flag set: returns at once
    assert sorted(os.listdir(tmp_path / "case")) == before and not (tmp_path / "new").exists()
    assert (tmp_path / "case" / "timeseries.csv").read_text() == "old\n"


# ---------------------------------------------------------------------------------------------
# Sweep workers


def _pool(n):
    ctx = multiprocessing.get_context("forkserver")
    r, w = ctx.Pipe(duplex=False)
    pool = ProcessPoolExecutor(n, mp_context=ctx, initializer=interrupts.worker_init,
                               initargs=(r, os.getpid(), 3.0, outputs.discard_live))
    return pool, r, w



@pytest.mark.parametrize("how", ["parent closes its pipe", "ctrl-c reaches the workers"])
def test_stopping_the_pool_makes_every_case_pending_quickly(how, tmp_path):
    pool, r, w = _pool(2)
    try:
        futs = [pool.submit(H.slow_case, str(tmp_path / f"c{i}"), 20.0, mode)
                for i, mode in enumerate(["exudyn", "python", "python", "exudyn"])]
        wait_for(lambda: len(H.staging_dirs(tmp_path)) == 2, 60, "two cases running")
        workers = multiprocessing.active_children()
        if how == "parent closes its pipe":
            w.close()
        else:
            for p in workers:
                os.kill(p.pid, signal.SIGINT)
        results = [f.result(timeout=30) for f in futs]
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    assert results == ["pending"] * 4
    assert sorted(os.listdir(tmp_path)) == []          # no case folder, no staging left


PARENT = textwrap.dedent("""
    import os, sys, time, multiprocessing
    from concurrent.futures import ProcessPoolExecutor
    from exuflap import interrupts, outputs
    import interrupt_helpers as H

    if __name__ == "__main__":
        out, mode = sys.argv[1], sys.argv[2]
        ctx = multiprocessing.get_context("forkserver")
        r, w = ctx.Pipe(duplex=False)
        pool = ProcessPoolExecutor(2, mp_context=ctx, initializer=interrupts.worker_init,
                                   initargs=(r, os.getpid(), 3.0, outputs.discard_live))
        futs = [pool.submit(H.slow_case, os.path.join(out, f"c{i}"), 20.0, mode) for i in range(6)]
        print("started", flush=True)
        time.sleep(600)
""")


@pytest.mark.parametrize("mode", ["exudyn", "python"])
def test_workers_forkserver_and_tracker_end_when_the_parent_is_killed(mode, tmp_path):
    script = tmp_path / "parent.py"
    script.write_text(PARENT)
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), str(HERE), os.environ.get("PYTHONPATH", "")])}
    p = subprocess.Popen([sys.executable, str(script), str(out), mode], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, env=env, start_new_session=True, text=True)
    try:
        assert p.stdout.readline().strip() == "started"
        wait_for(lambda: len(H.staging_dirs(out)) == 2, 60, "two cases running")
        os.kill(p.pid, signal.SIGKILL)
        p.wait(10)

        def group_gone():
            try:
                os.killpg(p.pid, 0)
            except ProcessLookupError:
                return True
            return False

        wait_for(group_gone, 20, "workers, forkserver and resource tracker to end")
    finally:
        try:
            os.killpg(p.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    left = [str(x.relative_to(out)) for x in out.rglob("*")] if out.exists() else []
    assert left == []              # nothing published, staging and created case folders removed


# ---------------------------------------------------------------------------------------------
# The parent's side: exuflap.local_pool.run_pool


def _run_pool(tmp_path, specs, jobs=2):
    from exuflap.local_pool import run_pool

    got = {}
    tasks = [(k, (str(tmp_path / k), secs, mode)) for k, secs, mode in specs]
    run_pool(tasks, H.case_result, jobs, lambda k, r: got.__setitem__(k, r["status"]),
             broken=lambda k: {"status": "failed", "error": "broken", "mean": {}})
    return got


def test_run_pool_reports_every_case():
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        got = _run_pool(Path(d), [(f"c{i}", 0.05, "python") for i in range(4)])
        assert got == {f"c{i}": "ok" for i in range(4)}
        assert sorted(os.listdir(d)) == [f"c{i}" for i in range(4)]


def test_sigint_in_the_parent_stops_the_pool_and_keeps_finished_cases(tmp_path):
    """SIGINT to the parent alone: the two quick cases are reported ok, the running slow ones
    stop after their step (pending: not reported), nothing else is written, and
    KeyboardInterrupt comes back within the stop grace."""
    specs = [("q0", 0.01, "python"), ("q1", 0.01, "python"), ("s0", 30.0, "exudyn"), ("s1", 30.0, "python"),
             ("s2", 30.0, "exudyn")]
    got = {}

    def go():
        from exuflap.local_pool import run_pool

        tasks = [(k, (str(tmp_path / k), secs, mode)) for k, secs, mode in specs]
        run_pool(tasks, H.case_result, 2, lambda k, r: got.__setitem__(k, r["status"]),
                 broken=lambda k: {"status": "failed", "error": "broken", "mean": {}})

    def when_running():
        wait_for(lambda: len(H.staging_dirs(tmp_path)) == 2 and len(got) == 2, 60, "the slow cases to run")
        os.kill(os.getpid(), signal.SIGINT)

    th = threading.Thread(target=when_running, daemon=True)
    th.start()
    with pytest.raises(KeyboardInterrupt):
        with interrupts.handled():
            go()
    assert got == {"q0": "ok", "q1": "ok"}
    assert sorted(os.listdir(tmp_path)) == ["q0", "q1"]       # no partial case, no staging


def test_a_dying_worker_fails_its_cases_and_keeps_the_rest(tmp_path):
    from exuflap.local_pool import run_pool

    got = {}
    tasks = [("ok", (str(tmp_path / "ok"), 0.01, False)), ("dies", (str(tmp_path / "dies"), 0.01, True))]
    run_pool(tasks, H.die_or_work, 2, lambda k, r: got.__setitem__(k, r["status"] + ":" + r["error"]),
             broken=lambda k: {"status": "failed", "error": "broken", "mean": {}})
    assert got["dies"] == "failed:broken" and got.get("ok") in ("ok:", "failed:broken")
