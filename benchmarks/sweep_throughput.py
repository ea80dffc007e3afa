"""Benchmark: sweep throughput (cases per minute) with 1 and 2 local processes (issue 6).

Runs ``exuflap sweep FILE --jobs N --out <fresh temp dir> --no-plots`` through the CLI (so the
timing includes what a user waits for: process start, imports, model builds, the runs and the
output files) for each N of ``--jobs`` and prints one JSON object per line:
  {"benchmark": "sweep_throughput", "jobs": N, "cases": ..., "wall_s": ..., "cases_per_minute": ...,
   "speedup_vs_1": ..., "machine": ...}
A fresh output folder per run: a sweep skips cases whose folders already hold the same config.
Default file: the paper's pitch sweep (runs/paper-pitch-sweep.toml, 5 cases). The 2-process
goal is a speed-up of at least 1.8; on a shared 2-core machine other load eats into it.

Run:  python3 benchmarks/sweep_throughput.py [--file runs/paper-pitch-sweep.toml] [--jobs 1,2]
      [--set KEY=VALUE ...] [--root PATH]
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from rig_cycle import _machine  # noqa: E402


def count_cases(root, path, sets):
    sys.path.insert(0, os.path.abspath(root))
    from exuflap.sweep import load_sweep

    from exuflap.config import parse_set_options
    base, mode, flat, cases = load_sweep(path, parse_set_options(sets) if sets else None)[:4]
    return len(cases)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--file", default=os.path.join(HERE, "..", "runs", "paper-pitch-sweep.toml"))
    ap.add_argument("--jobs", default="1,2")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--root", default=os.path.join(HERE, ".."))
    args = ap.parse_args(argv)
    root = os.path.abspath(args.root)
    try:
        n_cases = count_cases(root, args.file, args.set)
    except Exception:  # noqa: BLE001 - the count is informative only
        n_cases = None
    env = dict(os.environ)
    env["PYTHONPATH"] = root + os.pathsep + env.get("PYTHONPATH", "")
    machine = _machine()
    walls = {}
    for jobs in [int(j) for j in args.jobs.split(",") if j]:
        with tempfile.TemporaryDirectory(prefix="exuflap-sweep-") as out:
            cmd = [sys.executable, "-m", "exuflap", "sweep", os.path.abspath(args.file), "--jobs", str(jobs),
                   "--out", out, "--no-plots"]
            for s in args.set:
                cmd += ["--set", s]
            t0 = time.perf_counter()
            proc = subprocess.run(cmd, env=env, cwd=root, capture_output=True, text=True)
            wall = time.perf_counter() - t0
        walls[jobs] = wall
        rec = {"benchmark": "sweep_throughput", "file": os.path.relpath(os.path.abspath(args.file), root),
               "jobs": jobs, "cases": n_cases, "wall_s": round(wall, 2),
               "cases_per_minute": round(60.0 * n_cases / wall, 2) if n_cases else None,
               "speedup_vs_1": round(walls[1] / wall, 3) if 1 in walls else None,
               "exit_code": proc.returncode, "machine": machine}
        if proc.returncode != 0:
            rec["stderr_tail"] = proc.stderr[-500:]
        print(json.dumps(rec), flush=True)


if __name__ == "__main__":
    main()
