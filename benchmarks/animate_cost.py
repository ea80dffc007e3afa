"""Benchmark: the animation's cost against the run's, and the cost of storing the states (issue 16).

One JSON object per line (like the other benchmarks):
  {"benchmark": "animate_cost", "format": ..., "frames": ..., "animate_s": ..., "run_wall_s": ...,
   "ratio_to_run_wall": ..., "states_bytes": ..., "animation_bytes": ..., "machine": ...}
      the default case run into a temporary folder (``timing.wall_s`` of its summary), then
      ``exuflap.animate`` on it in this process, per format; ``--repeat`` interleaved rounds
      (run, animations), best of each; the budget is ratio_to_run_wall <= 10.
  {"benchmark": "animate_cli", ...}      the same through ``exuflap animate`` in a fresh process
                                          (interpreter start-up and imports included).
  {"benchmark": "states_overhead", "with_s": ..., "without_s": ..., "overhead": ...}
      the default case's ``timing.wall_s`` with ``output.states`` on and off, interleaved,
      best of ``--repeat`` each: the recorder's share of a run.

Run:  python3 benchmarks/animate_cost.py [--repeat 3] [--cycles 3] [--formats gif,mp4]
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from rig_cycle import machine_text  # noqa: E402



def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--cycles", type=float, default=3.0, help="solver.cycles of the default case")
    ap.add_argument("--formats", default="gif,mp4", help="comma-separated: gif, mp4 (mp4 needs imageio-ffmpeg)")
    ap.add_argument("--no-cli", action="store_true", help="skip the fresh-process 'exuflap animate' timing")
    a = ap.parse_args(argv)

    import exuflap
    from exuflap import animation

    formats = [f for f in a.formats.split(",") if f and (f != "mp4" or animation.encoder_available())]
    machine = machine_text()
    ov = {"solver.cycles": a.cycles}
    with tempfile.TemporaryDirectory() as tmp:
        run_dir = Path(tmp) / "default"
        # Interleaved rounds: the run (its own timing.wall_s), then each format's animation of it;
        # best of the rounds for each (the first round also pays the process's one-time costs).
        walls, best, info = [], {f: float("inf") for f in formats}, {}
        for _ in range(a.repeat):
            res = exuflap.run(None, run_dir, plots=False, overrides=ov)
            walls.append(res.timing["wall_s"])
            for fmt in formats:
                t0 = time.perf_counter()
                info[fmt] = exuflap.animate(run_dir, format=fmt)
                best[fmt] = min(best[fmt], time.perf_counter() - t0)
                info[fmt]["bytes"] = Path(info[fmt]["path"]).stat().st_size
        wall = min(walls)
        states_bytes = (run_dir / "states.npz").stat().st_size
        for fmt in formats:
            print(json.dumps({"benchmark": "animate_cost", "format": fmt, "frames": info[fmt]["frames"],
                              "animate_s": round(best[fmt], 4), "run_wall_s": round(wall, 4),
                              "ratio_to_run_wall": round(best[fmt] / wall, 2), "states_bytes": states_bytes,
                              "animation_bytes": info[fmt]["bytes"],
                              "run_wall_rounds_s": [round(w, 4) for w in walls], "machine": machine}), flush=True)
            if not a.no_cli:
                best_cli = float("inf")
                for _ in range(a.repeat):
                    t0 = time.perf_counter()
                    subprocess.run([sys.executable, "-m", "exuflap", "animate", str(run_dir), "--format", fmt],
                                   check=True, capture_output=True)
                    best_cli = min(best_cli, time.perf_counter() - t0)
                print(json.dumps({"benchmark": "animate_cli", "format": fmt, "animate_s": round(best_cli, 4),
                                  "run_wall_s": round(wall, 4), "ratio_to_run_wall": round(best_cli / wall, 2),
                                  "machine": machine}), flush=True)
        # states overhead: interleaved rounds, best of each
        w_on, w_off = [], []
        for _ in range(a.repeat):
            for flag, acc in ((True, w_on), (False, w_off)):
                r = exuflap.run(None, None, plots=False, overrides={**ov, "output.states": flag})
                acc.append(r.timing["wall_s"])
        print(json.dumps({"benchmark": "states_overhead", "with_s": round(min(w_on), 4),
                          "without_s": round(min(w_off), 4), "overhead": round(min(w_on) / min(w_off) - 1.0, 4),
                          "rounds_with_s": [round(x, 4) for x in w_on], "rounds_without_s": [round(x, 4) for x in w_off],
                          "machine": machine}), flush=True)


if __name__ == "__main__":
    main()
