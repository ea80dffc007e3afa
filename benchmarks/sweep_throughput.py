"""Benchmark: sweep throughput (cases per minute) with 1 and 2 local processes (issue 6).

Runs ``exuflap sweep FILE --jobs N --out <fresh temp dir> --no-plots`` through the CLI (so the
timing includes what a user waits for: process start, imports, model builds, the runs and the
output files) for each N of ``--jobs`` and prints one JSON object per line:
  {"benchmark": "sweep_throughput", "jobs": N, "cases": ..., "wall_s": ..., "cases_per_minute": ...,
   "speedup_vs_1": ..., "ideal_speedup": ..., "share_of_ideal": ..., "machine": ...}
Best of ``--repeat`` interleaved rounds (the machine is shared and noisy). A fresh output
folder per run: a sweep skips cases whose folders already hold the same config.
Default file: the paper's pitch sweep (runs/paper-pitch-sweep.toml, 5 cases). The 2-process
goal is a speed-up of at least 1.8; on a shared 2-core machine other load eats into it.

Run:  python3 benchmarks/sweep_throughput.py [--file runs/paper-pitch-sweep.toml] [--jobs 1,2] [--repeat 3]
      [--pitches N] [--set KEY=VALUE ...] [--root PATH]
5 equal cases on 2 workers take 3 rounds, so their speed-up is at most 5/3 = 1.67 (reported as
``ideal_speedup``); ``--pitches 10`` runs 10 pitch angles for the throughput of 2 busy workers.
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
from rig_cycle import machine_text  # noqa: E402


def count_cases(root, path, sets):
    sys.path.insert(0, os.path.abspath(root))
    try:
        from exuflap.sweeps import load_sweep
    except ImportError:          # a tree from before the module was renamed (--root)
        from exuflap.sweep import load_sweep

    from exuflap.config import parse_set_options
    base, mode, flat, cases = load_sweep(path, parse_set_options(sets) if sets else None)[:4]
    return len(cases)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--file", default=os.path.join(HERE, "..", "runs", "paper-pitch-sweep.toml"))
    ap.add_argument("--jobs", default="1,2")
    ap.add_argument("--repeat", type=int, default=3, help="rounds over the process counts; best round each")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--root", default=os.path.join(HERE, ".."))
    ap.add_argument("--pitches", type=int, default=0,
                    help="instead of the file's [sweep]: N pitch angles 0..20 deg (an even N shows "
                         "the 2-process speed-up without an idle worker in the last round)")
    args = ap.parse_args(argv)
    root = os.path.abspath(args.root)
    tmp_file = None
    if args.pitches:
        args.file, tmp_file = _pitch_sweep_file(args.file, args.pitches)
    try:
        n_cases = count_cases(root, args.file, args.set)
    except Exception:  # noqa: BLE001 - the count is informative only
        n_cases = None
    env = dict(os.environ)
    env["PYTHONPATH"] = root + os.pathsep + env.get("PYTHONPATH", "")
    machine = machine_text()
    job_list = [int(j) for j in args.jobs.split(",") if j]
    walls, codes = {j: [] for j in job_list}, {}
    # Rounds interleave the process counts (1, 2, 1, 2, ...) so that a slow spell of the shared
    # machine hits both; each count reports its best round.
    for _ in range(max(1, args.repeat)):
        for jobs in job_list:
            with tempfile.TemporaryDirectory(prefix="exuflap-sweep-") as out:
                cmd = [sys.executable, "-m", "exuflap", "sweep", os.path.abspath(args.file), "--jobs", str(jobs),
                       "--out", out, "--no-plots"]
                for s in args.set:
                    cmd += ["--set", s]
                t0 = time.perf_counter()
                proc = subprocess.run(cmd, env=env, cwd=root, capture_output=True, text=True)
                walls[jobs].append(time.perf_counter() - t0)
            if proc.returncode != 0 or jobs not in codes:
                codes[jobs] = (proc.returncode, proc.stderr[-500:])
    best = {j: min(w) for j, w in walls.items()}
    for jobs in job_list:
        wall = best[jobs]
        rec = {"benchmark": "sweep_throughput",
               "file": os.path.basename(args.file) if tmp_file else os.path.relpath(os.path.abspath(args.file), root),
               "jobs": jobs, "cases": n_cases, "wall_s": round(wall, 2),
               "wall_s_rounds": [round(w, 2) for w in walls[jobs]],
               # equal cases on N workers: ceil(cases / N) rounds, so at most cases / rounds
               "ideal_speedup": round(n_cases / -(-n_cases // jobs), 3) if n_cases else None,
               "cases_per_minute": round(60.0 * n_cases / wall, 2) if n_cases else None,
               "speedup_vs_1": round(best[1] / wall, 3) if 1 in best else None,
               # the speed-up as a share of what whole cases on N workers allow at most
               "share_of_ideal": (round(best[1] / wall / (n_cases / -(-n_cases // jobs)), 3)
                                  if 1 in best and n_cases else None),
               "exit_code": codes[jobs][0], "machine": machine}
        if codes[jobs][0] != 0:
            rec["stderr_tail"] = codes[jobs][1]
        print(json.dumps(rec), flush=True)
    if tmp_file:
        os.unlink(tmp_file)


def _pitch_sweep_file(path, n):
    """A temporary copy of the sweep file with ``[sweep] motion.pitch_deg`` = n values in 0..20
    (the wing file path made absolute, everything else as in the file)."""
    import re

    src = os.path.abspath(path)
    text = open(src).read()
    text = re.sub(r'(file\s*=\s*")([^"]+)(")',
                  lambda m: m.group(1) + os.path.normpath(os.path.join(os.path.dirname(src), m.group(2))) + m.group(3),
                  text)
    text = text.split("[sweep]")[0]
    vals = ", ".join(f"{20.0 * i / max(n - 1, 1):.4g}" for i in range(n))
    text += f"[sweep]\nmotion.pitch_deg = [{vals}]\n"
    fd, tmp = tempfile.mkstemp(prefix="pitch-sweep-", suffix=".toml")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    return tmp, tmp


if __name__ == "__main__":
    main()
