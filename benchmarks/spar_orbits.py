"""Which periodic orbit the spar-and-film wing's limit cycle settles into, and what that does to
its long-run mean load cells (issue 12's accuracy criterion; docs/validation.md section 7).

The MST-Stall dynamic band drives the film wing's torsion into a limit cycle (validation.md
section 7). At a fixed step the discrete scheme does not keep it aperiodic: after some tens of
cycles the cycle means repeat exactly, with a period of a few to some tens of cycles, and
*which* periodic orbit the run settles into depends on numerical details far below the model's
accuracy (the Newton tolerance at the tenth of its value). So one long run's mean, and a standard
error from its cycle means, say little about the numerics' error: this script runs an ensemble
of such realizations (the Newton tolerance varied around its default), for each regime scheme
(``solver.max_iterations``: 1 = one solve a step, the spar model's default; 2 = one re-solve
allowed), and prints each run's mean over cycles 3..N, the period it locked into (None: none
within the last 40 cycles) and the ensemble's mean and spread.

Run (about 40-60 s a realization of 120 cycles, compiled kernels; numpy about 1.5 x):
    python3 benchmarks/spar_orbits.py [--cycles 120] [--tolerances 8e-5,9e-5,1e-4,1.1e-4,1.2e-4,1.3e-4]
                                      [--max-iterations 1,2] [--kernel compiled|numpy] [--reference]
``--reference`` adds the re-solving fine-step scheme (0.5 ms, Newton 1e-6, up to 20 re-solves a
step; about 36 min at 120 cycles) at the default tolerance and at 0.8 x it.

Output: JSON lines ``{"benchmark": "spar_orbit", ...}`` per run and ``{"benchmark":
"spar_orbit_ensemble", ...}`` per scheme.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")


def cycle_means(t, x, period, first=2):
    """Means of ``x`` over cycles first+1 .. (the run's whole cycles), one per cycle."""
    t, x = np.asarray(t), np.asarray(x)
    n = int(round(t[-1] / period))
    return np.array([x[(t > c * period) & (t <= (c + 1) * period)].mean() for c in range(first, n)])


def locked_period(means, window=40, max_period=80, tol=1e-7):
    """Smallest p with means[i] == means[i - p] (to ``tol`` absolute) over the last ``window``
    cycles: the period the run locked into, or None."""
    m = np.asarray(means, float)
    for p in range(1, max_period + 1):
        if m.size >= window + p and np.abs(m[-window:] - m[-window - p:-p]).max() < tol:
            return p
    return None


def run_one(base, cycles, max_iterations, tolerance, step=None):
    from exuflap.simulate import simulate_columns

    sol = {"cycles": float(cycles), "max_iterations": int(max_iterations), "relative_tolerance": float(tolerance)}
    if step is not None:
        sol["step_s"] = float(step)
    cfg = base.with_overrides({f"solver.{k}": v for k, v in sol.items()} | {"output.states": False})
    t0 = time.perf_counter()
    cols = simulate_columns(cfg)
    wall = time.perf_counter() - t0
    out = {"benchmark": "spar_orbit", "max_iterations": int(max_iterations), "relative_tolerance": float(tolerance),
           "step_s": cfg.solver.step_s, "cycles": float(cycles), "wall_s": round(wall, 2)}
    for key in ("loadcell_vertical_N", "loadcell_horizontal_N"):
        m = cycle_means(cols["time_s"], cols[key], cfg.period_s)
        out["mean_" + key] = float(m.mean())
        out["period_cycles_" + key.split("_")[1]] = locked_period(m)
    return out


def ensemble(rows, scheme):
    out = {"benchmark": "spar_orbit_ensemble", "scheme": scheme, "runs": len(rows)}
    for key in ("loadcell_vertical_N", "loadcell_horizontal_N"):
        m = np.array([r["mean_" + key] for r in rows])
        out["mean_" + key] = float(m.mean())
        out["std_" + key] = float(m.std(ddof=1)) if m.size > 1 else 0.0
        out["range_" + key] = [float(m.min()), float(m.max())]
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cycles", type=float, default=120.0)
    ap.add_argument("--tolerances", default="8e-5,9e-5,1e-4,1.1e-4,1.2e-4,1.3e-4")
    ap.add_argument("--max-iterations", default="1,2")
    ap.add_argument("--kernel", choices=("compiled", "numpy"), default=None,
                    help="aero.kernel (default: compiled when numba is installed)")
    ap.add_argument("--reference", action="store_true", help="add the re-solving 0.5 ms scheme (slow)")
    a = ap.parse_args(argv)
    sys.path.insert(0, ROOT)
    from exuflap.aero import induced_compiled
    from exuflap.config import load_run

    kernel = a.kernel or ("compiled" if induced_compiled.available() else "numpy")
    base = load_run(None, {"wing.file": os.path.join(ROOT, "wings", "rect-ar558-spar-film.toml"),
                           "structure.model": "spar", "aero.kernel": kernel, "output.plots": False})
    tols = [float(x) for x in a.tolerances.split(",") if x]
    for mi in [int(x) for x in a.max_iterations.split(",") if x]:
        rows = []
        for tol in tols:
            r = run_one(base, a.cycles, mi, tol)
            r["kernel"] = kernel
            print(json.dumps(r), flush=True)
            rows.append(r)
        print(json.dumps(ensemble(rows, f"max_iterations={mi}, step {base.solver.step_s} s")), flush=True)
    if a.reference:
        rows = []
        for tol in (1e-6, 8e-7):
            r = run_one(base, a.cycles, 20, tol, step=0.0005)
            r["kernel"] = kernel
            print(json.dumps(r), flush=True)
            rows.append(r)
        print(json.dumps(ensemble(rows, "reference: 0.5 ms, re-solves")), flush=True)


if __name__ == "__main__":
    main()
