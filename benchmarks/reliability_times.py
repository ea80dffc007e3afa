"""Benchmark: how fast exuflap ends when it must (issue 10): seconds to stop after SIGINT, to
fail on an address that is not a Dask scheduler, and for orphaned workers to end.

Everything goes through the command line, as a user meets it, and prints one JSON object per
line (the behaviour beside each time: exit code, traceback or not, what sweep.csv says, which
processes are left):

* ``sigint``: ``exuflap sweep`` of rig cases with ``--jobs 1`` and ``--jobs 2`` (and a single
  ``exuflap run``), interrupted once the first case has finished and others run, by a SIGINT to the whole process
  group (what Ctrl-C in a terminal does) or to the parent process alone;
  ``{"measure": "sigint", "command", "jobs", "target": "group"|"parent", "seconds", "exit_code",
  "traceback", "statuses" (sweep.csv status counts), "left" (files besides sweep.csv and
  complete case folders), "processes_left"}``;
* ``scheduler``: ``exuflap sweep --scheduler ADDRESS`` against local servers that are not Dask
  schedulers (a listener that never answers, an HTTP server, a service that answers garbage,
  one that answers an HTTP status line); ``{"measure": "scheduler", "server", "seconds",
  "exit_code", "message"}``;
* ``orphans``: ``exuflap sweep --jobs 2`` whose parent is killed (SIGKILL) once cases run;
  seconds until its workers, forkserver and resource tracker have all ended, and the case
  folders written after the kill; ``{"measure": "orphans", "seconds", "all_ended",
  "cases_written_after_kill"}``.

Times on the shared 2-core machine move with its load; the goals are about 2 s to stop after
SIGINT, about 30 s at most to fail on a bad scheduler address (exuflap's one connect deadline
is 15 s), a few seconds for orphans to end.

Run:  python3 benchmarks/reliability_times.py [--measures sigint,scheduler,orphans] [--cases 20]
      [--cycles 3] [--delay 1.5] [--servers silent,http,garbage,http-status] [--repeat 1]
"""
from __future__ import annotations

import argparse
import csv
import http.server
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, ".."))
sys.path.insert(0, HERE)
from rig_cycle import machine_text  # noqa: E402


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = ROOT + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _cli(*args):
    return [sys.executable, "-m", "exuflap", *args]


def sweep_file(folder, n_cases, cycles, strips=20):
    """``n_cases`` rig cases of the default case (pitch 0 .. n-1 deg), no per-case plots."""
    p = os.path.join(folder, "rig-sweep.toml")
    pitches = ", ".join(f"{float(i)}" for i in range(n_cases))
    with open(p, "w") as fh:
        fh.write(f"[solver]\ncycles = {cycles}\n[aero]\nstrips = {strips}\n[output]\nplots = false\n"
                 f"[sweep]\n\"motion.pitch_deg\" = [{pitches}]\n")
    return p


def _group_alive(pgid) -> int:
    """Processes left in the process group (0 when all ended)."""
    n = 0
    for pid in os.listdir("/proc") if os.path.isdir("/proc") else ():
        if not pid.isdigit():
            continue
        try:
            if os.getpgid(int(pid)) == pgid:
                with open(f"/proc/{pid}/stat") as fh:
                    if fh.read().split()[2] != "Z":
                        n += 1
        except (OSError, IndexError):
            continue
    if not os.path.isdir("/proc"):  # pragma: no cover - no /proc: ask the group as a whole
        try:
            os.killpg(pgid, 0)
            n = 1
        except ProcessLookupError:
            n = 0
    return n


def _finished_cases(out):
    if not os.path.isdir(out):
        return 0
    return sum(os.path.isfile(os.path.join(out, n, "summary.json")) for n in os.listdir(out))


def _wait_running(out, p, delay, timeout=60.0, cases=True):
    """Until the command is under way (a sweep: its first case finished; a run: its output
    folder made), then ``delay`` s more: the signal then meets running solves."""
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end and p.poll() is None:
        if (_finished_cases(out) > 0) if cases else os.path.isdir(out):
            break
        time.sleep(0.02)
    time.sleep(delay)


def _statuses(out):
    path = os.path.join(out, "sweep.csv")
    if not os.path.isfile(path):
        return None
    counts = {}
    with open(path, newline="") as fh:
        for row in csv.DictReader(fh):
            counts[row.get("status", "?")] = counts.get(row.get("status", "?"), 0) + 1
    return counts


def _left(out):
    """Entries that are neither sweep.csv/.png nor a complete case folder (debris)."""
    if not os.path.isdir(out):
        return []
    bad = []
    for name in sorted(os.listdir(out)):
        p = os.path.join(out, name)
        if name in ("sweep.csv", "sweep.png"):
            continue
        if os.path.isdir(p) and os.path.isfile(os.path.join(p, "summary.json")):
            continue
        bad.append(name)
    return bad


def measure_sigint(cmd, out, target, delay, cases=True):
    p = subprocess.Popen(cmd, env=_env(), cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         start_new_session=True)
    _wait_running(out, p, delay, cases=cases)
    t0 = time.monotonic()
    if p.poll() is None:
        if target == "group":
            os.killpg(p.pid, signal.SIGINT)
        else:
            os.kill(p.pid, signal.SIGINT)
    try:
        _, err = p.communicate(timeout=120)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        _, err = p.communicate()
    seconds = time.monotonic() - t0
    time.sleep(0.5)
    left_procs = _group_alive(p.pid)
    try:
        os.killpg(p.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    return {"seconds": round(seconds, 2), "exit_code": p.returncode, "traceback": "Traceback" in err,
            "stderr_last": (err.strip().splitlines() or [""])[-1][:300], "processes_left": left_procs}


class _Servers:
    """Local servers that are not Dask schedulers."""

    def __init__(self):
        self.keep = []

    def _listen(self):
        s = socket.socket()
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind(("127.0.0.1", 0))
        s.listen(8)
        self.keep.append(s)
        return s

    def _serve(self, payload):
        s = self._listen()

        def loop():
            while True:
                c = s.accept()[0]
                self.keep.append(c)
                if payload:
                    try:
                        c.sendall(payload)
                    except OSError:
                        pass
        threading.Thread(target=loop, daemon=True).start()
        return f"tcp://127.0.0.1:{s.getsockname()[1]}"

    def address(self, kind):
        if kind == "silent":
            return self._serve(b"")
        if kind == "garbage":
            return self._serve(b"\xff" * 64)
        if kind == "http-status":
            return self._serve(b"HTTP/1.1 400 Bad Request\r\n\r\n")
        if kind == "http":
            class Quiet(http.server.SimpleHTTPRequestHandler):
                def log_message(self, *a):
                    pass
            srv = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Quiet)
            threading.Thread(target=srv.serve_forever, daemon=True).start()
            self.keep.append(srv)
            return f"tcp://127.0.0.1:{srv.server_address[1]}"
        raise ValueError(kind)


def measure_scheduler(sweep, address, out, timeout=120.0):
    t0 = time.monotonic()
    try:
        r = subprocess.run(_cli("sweep", sweep, "--scheduler", address, "--out", out, "--quiet"), env=_env(),
                           cwd=ROOT, capture_output=True, text=True, timeout=timeout)
        code, err = r.returncode, r.stderr
    except subprocess.TimeoutExpired as exc:
        code, err = None, (exc.stderr or b"").decode() if isinstance(exc.stderr, bytes) else (exc.stderr or "")
    return {"seconds": round(time.monotonic() - t0, 2), "exit_code": code,
            "message": (err.strip().splitlines() or [""])[-1][:300], "traceback": "Traceback" in err}


def measure_orphans(sweep, out, delay, timeout=60.0):
    p = subprocess.Popen(_cli("sweep", sweep, "--jobs", "2", "--out", out, "--quiet"), env=_env(), cwd=ROOT,
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    _wait_running(out, p, delay)
    before = set(os.listdir(out)) if os.path.isdir(out) else set()
    t0 = time.monotonic()
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    ended = False
    while time.monotonic() - t0 < timeout:
        if _group_alive(p.pid) == 0:
            ended = True
            break
        time.sleep(0.02)
    seconds = time.monotonic() - t0
    after = set(os.listdir(out)) if os.path.isdir(out) else set()
    written = sorted(n for n in after - before
                     if os.path.isfile(os.path.join(out, n, "summary.json")))
    try:
        os.killpg(p.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    return {"seconds": round(seconds, 2), "all_ended": ended, "processes_left": _group_alive(p.pid),
            "cases_written_after_kill": len(written)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--measures", default="sigint,scheduler,orphans")
    ap.add_argument("--cases", type=int, default=20, help="rig cases in the sweep")
    ap.add_argument("--cycles", type=float, default=3.0, help="flap cycles per case")
    ap.add_argument("--delay", type=float, default=0.5,
                    help="s after the first finished case (a run: after its folder appears) before the signal")
    ap.add_argument("--jobs", default="1,2")
    ap.add_argument("--targets", default="group,parent")
    ap.add_argument("--servers", default="silent,http,garbage,http-status")
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args(argv)
    machine = machine_text()
    measures = [m for m in args.measures.split(",") if m]
    with tempfile.TemporaryDirectory(prefix="exuflap-reliability-") as tmp:
        sweep = sweep_file(tmp, args.cases, args.cycles)
        k = 0

        def fresh():
            nonlocal k
            k += 1
            return os.path.join(tmp, f"out{k}")

        for _ in range(max(1, args.repeat)):
            if "sigint" in measures:
                for jobs in [int(j) for j in args.jobs.split(",") if j]:
                    for target in [t for t in args.targets.split(",") if t]:
                        out = fresh()
                        rec = measure_sigint(_cli("sweep", sweep, "--jobs", str(jobs), "--out", out, "--quiet"),
                                             out, target, args.delay)
                        rec.update(statuses=_statuses(out), left=_left(out))
                        print(json.dumps({"benchmark": "reliability", "measure": "sigint", "command": "sweep",
                                          "jobs": jobs, "target": target, **rec, "machine": machine}), flush=True)
                out = fresh()
                rec = measure_sigint(_cli("run", "--set", "solver.cycles=40",
                                          "--no-plots", "--out", out), out, "group", args.delay, cases=False)
                rec.update(left=sorted(os.listdir(out)) if os.path.isdir(out) else [])
                print(json.dumps({"benchmark": "reliability", "measure": "sigint", "command": "run", "jobs": 1,
                                  "target": "group", **rec, "machine": machine}), flush=True)
            if "scheduler" in measures:
                servers = _Servers()
                for kind in [s for s in args.servers.split(",") if s]:
                    rec = measure_scheduler(sweep, servers.address(kind), fresh())
                    print(json.dumps({"benchmark": "reliability", "measure": "scheduler", "server": kind, **rec,
                                      "machine": machine}), flush=True)
            if "orphans" in measures:
                rec = measure_orphans(sweep, fresh(), args.delay)
                print(json.dumps({"benchmark": "reliability", "measure": "orphans", **rec, "machine": machine}),
                      flush=True)


if __name__ == "__main__":
    main()
