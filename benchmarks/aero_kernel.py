"""Benchmark: strip evaluations per second of the kernel (``exuflap.aero.strips``).

One JSON object per line: {"benchmark": "aero_kernel", "strips": N, "value": ..., "unit": "strips/s",
...}. Random but physically plausible plunging/pitching strips (a mix of all three regimes),
MST-Stall, fixed-k and filter lag; best of several repeats (the machine is shared and noisy).
One timed call is what a solver's residual costs: ``StripSet.loads`` (its constants built once,
with the set); on a tree from before the StripSet (``--root``), ``strips.evaluate`` with its
checks off after one checked call (the coupling's residual path, its constants cached).
Then the lifting line (``aero.induced = "lifting-line"``, mst-spec 10) against the uniform option
at 20 strips per wing, both wings (n = 40) of a flapped, pitched, moving pair, in the same
rounds (interleaved, best of ``--repeat``): one JSON object per lag and regime mode,
  {"benchmark": "aero_kernel_induced", "lag": ..., "regimes": "free" | "held", "ratio": ...,
   "cpu_ratio": ...}   (wall and process-CPU time per call, lifting line / uniform)
"free": regimes from the state (the prescribed analysis; with stalled strips two solutions);
"held": regimes held as over the implicit coupling's Newton iterates. In these two every call
gets a geometry of its own (two alternating, 0.01 rad of flap apart: beyond the influence's
reuse tolerance), so the influence matrices are built every time: the worst case.
"replay": the calls the implicit coupling makes on the default rig case with the lifting line
(recorded from ``--replay-cycles`` cycles of a real run after its first 0.25: kinematics,
geometry, held regimes of every Newton iterate and post-Newton check, the aero-Jacobian's
tiled calls left out), replayed on fresh sets in the same order, so the influence and LU reuse
are measured as the coupling meets them; its line also gives the share of calls that rebuilt
the influence.
With numba installed (``exuflap[fast]``) every lifting-line row also times the compiled kernels
(``aero.kernel = "compiled"``) in the same rounds: ``lifting_line_compiled_s_per_call``,
``compiled_ratio`` and ``compiled_cpu_ratio`` (against the same uniform calls in numpy, the
default), and the compiled uniform option (``uniform_compiled_s_per_call``;
``compiled_ratio_to_compiled_uniform``: both options compiled).
Run: python3 benchmarks/aero_kernel.py [--repeat R] [--model mst|mst-stall] [--root PATH]
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

import numpy as np  # noqa: E402

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")


def make_case(n, seed=1):
    from exuflap.aero.kinematics import StripKinematics

    rng = np.random.default_rng(seed)
    U = 6.0
    theta = rng.uniform(-0.5, 0.5, n)
    hd = rng.uniform(-8.0, 8.0, n)
    kin = StripKinematics(
        V_x=U * np.cos(theta) + 0.1 * hd, v_n_le=U * np.sin(theta) + hd,
        v_n_le_dot=rng.uniform(-200, 200, n), theta_dot=rng.uniform(-5, 5, n),
        theta_ddot=rng.uniform(-500, 500, n))
    chord = np.full(n, 0.1935)
    width = np.full(n, 0.54 / n)
    return kin, chord, width, U


def kernel_call(kin, chord, width, U, params, options):
    """One kernel evaluation as a solver residual makes it, for the tree on sys.path: returns
    ``(call(lag_state), api)``."""
    from exuflap.aero import strips

    if hasattr(strips, "StripSet"):
        ss = strips.StripSet(chord, width, strips.Flow(U, 1.225, 1.81e-5), 5.58, 4.0, 0.35, params, options)
        return (lambda state: ss.loads(kin, lag_state=state)), "StripSet.loads"
    args = (kin, chord, width, U, 1.225, 1.81e-5, 5.58, 4.0, 0.35, params, options)
    strips.evaluate(*args)                                   # checked once, as the coupling does
    return (lambda state: strips.evaluate(*args, lag_state=state, validate=False)), "evaluate(validate=False)"


def bench(n, model, lag, repeat):
    from exuflap.aero.lag import FilterState
    from exuflap.aero.params import AeroOptions, AeroParams

    kin, chord, width, U = make_case(n)
    params = AeroParams()
    options = AeroOptions(model=model, lag=lag)
    state = None
    if lag == "filter":
        a = np.zeros(n)
        state = FilterState(a, a, 1e-3)
    call, api = kernel_call(kin, chord, width, U, params, options)
    # calls per timing sample: enough work for ~20 ms
    calls = max(1, int(2.0e5 // n))
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(calls):
            call(state)
        best = min(best, (time.perf_counter() - t0) / calls)
    return n / best, best, api


def flapped_geometry(n_wing, beta=0.35, pitch=0.35, rate=3.0, tweak=0.0):
    """Both wings (right, then left, root to tip) of the paper's wing flapped by +-beta about a
    pitched x axis, flapping at ``rate`` rad/s: StripGeometry of the quarter-chord points."""
    from exuflap.aero.finite_wing import StripGeometry
    from exuflap.aero.geometry import rot_axis, rot_y

    half, chord = 0.54, 0.1935
    y = (np.arange(n_wing) + 0.5) * half / n_wing * (1.0 + tweak)
    axis = rot_y(pitch) @ np.array([1.0, 0.0, 0.0])
    q, e_c, e_n, v = [], [], [], []
    for s in (1.0, -1.0):
        R = rot_axis(axis, s * beta) @ rot_y(pitch)
        span = rot_axis(axis, s * beta) @ np.array([0.0, 1.0, 0.0])
        qs = s * y[:, None] * span + 0.25 * chord * R[:, 0]
        q.append(qs)
        e_c.append(np.tile(R[:, 0], (n_wing, 1)))
        e_n.append(np.tile(R[:, 2], (n_wing, 1)))
        v.append(s * rate * np.cross(axis, qs))
    return StripGeometry(np.concatenate(q), np.concatenate(e_c), np.concatenate(e_n), velocity=np.concatenate(v))


COMPILED = "lifting-line-compiled"
UNIFORM_COMPILED = "uniform-compiled"


def _compiled_available():
    """The tree has ``aero.kernel = "compiled"`` and numba is installed."""
    from exuflap.aero import params

    if "compiled" not in getattr(params, "KERNELS", ()):
        return False
    from exuflap.aero import induced_compiled

    return induced_compiled.available()


def _compiled_fields(best, cpu):
    """The compiled lifting line's figures of a result row (none when not measured)."""
    if COMPILED not in best:
        return {}
    return {"lifting_line_compiled_s_per_call": best[COMPILED],
            "compiled_ratio": round(best[COMPILED] / best["uniform"], 3),
            "compiled_cpu_ratio": round(cpu[COMPILED] / cpu["uniform"], 3),
            "uniform_compiled_s_per_call": best[UNIFORM_COMPILED],
            "compiled_ratio_to_compiled_uniform": round(best[COMPILED] / best[UNIFORM_COMPILED], 3)}


def bench_induced(model, lag, repeat, n_wing=20):
    """Seconds per call of StripSet.loads, uniform and lifting line, interleaved rounds."""
    from exuflap.aero import strips
    from exuflap.aero.lag import FilterState
    from exuflap.aero.params import AeroOptions, AeroParams

    n = 2 * n_wing
    kin, chord, width, U = make_case(n)
    params = AeroParams()
    state = FilterState(np.zeros(n), np.zeros(n), 1e-3) if lag == "filter" else None
    flow = strips.Flow(U, 1.225, 1.81e-5)
    wings = ((0, n_wing), (n_wing, n))
    sets = {ind: strips.StripSet(chord, width, flow, 5.58, 4.0, 0.35, params,
                                 AeroOptions(model=model, lag=lag, induced=ind), wings=wings)
            for ind in ("uniform", "lifting-line")}
    if _compiled_available():
        sets[COMPILED] = strips.StripSet(chord, width, flow, 5.58, 4.0, 0.35, params,
                                         AeroOptions(model=model, lag=lag, induced="lifting-line", kernel="compiled"),
                                         wings=wings)
        sets[UNIFORM_COMPILED] = strips.StripSet(chord, width, flow, 5.58, 4.0, 0.35, params,
                                                 AeroOptions(model=model, lag=lag, kernel="compiled"), wings=wings)
        for key in (COMPILED, UNIFORM_COMPILED):                     # load the machine code
            sets[key].loads(kin, lag_state=state, geometry=flapped_geometry(n_wing))
    geos = [flapped_geometry(n_wing, beta=0.35 + 0.01 * i) for i in range(2)]
    hold = sets["lifting-line"].loads(kin, lag_state=state, geometry=geos[0]).switch
    hold = tuple(None if h is None else np.array(h) for h in hold)
    calls = 400
    out = {}
    for mode in ("free", "held"):
        h = hold if mode == "held" else None
        best = {k: math.inf for k in sets}
        cpu = {k: math.inf for k in sets}
        for _ in range(repeat):
            for key, ss in sets.items():
                t0, c0 = time.perf_counter(), time.process_time()
                for i in range(calls):
                    ld = ss.loads(kin, lag_state=state, hold=h, geometry=geos[i & 1])
                best[key] = min(best[key], (time.perf_counter() - t0) / calls)
                cpu[key] = min(cpu[key], (time.process_time() - c0) / calls)
        out[mode] = (best, cpu, int(np.count_nonzero(ld.regime == 2)))
    return out


def record_coupling_calls(cycles):
    """The StripSet.loads calls of the implicit coupling on the default rig case with the
    lifting line (fixed-k, MST-Stall, ffrf wings), from 0.25 cycles on for ``cycles`` cycles:
    [(kin, geometry, hold, lag_state)], the hold objects as the coupling passed them."""
    import dataclasses

    from exuflap import RunConfig
    from exuflap.aero import strips
    from exuflap.simulate import simulate_columns

    cfg = RunConfig()
    cfg = dataclasses.replace(cfg, aero=dataclasses.replace(cfg.aero, induced="lifting-line"),
                              solver=dataclasses.replace(cfg.solver, cycles=0.25 + cycles))
    calls, t_start = [], 0.25 * cfg.period_s
    orig = strips.StripSet.loads
    clock = {"t": 0.0}

    def loads(self, kin, lag_state=None, hold=None, geometry=None):
        if self.lifting_line is not None and self._copies == 1 and clock["t"] >= t_start:
            calls.append((kin, geometry, hold, lag_state))
        return orig(self, kin, lag_state, hold, geometry)

    from exuflap import coupling
    orig_eval = coupling.StripCoupling.evaluate

    def evaluate(self, mbs, t, hold=None):
        clock["t"] = t
        return orig_eval(self, mbs, t, hold)

    strips.StripSet.loads, coupling.StripCoupling.evaluate = loads, evaluate
    try:
        simulate_columns(cfg)
    finally:
        strips.StripSet.loads, coupling.StripCoupling.evaluate = orig, orig_eval
    return cfg, calls


def bench_replay(repeat, cycles):
    """Seconds per call, uniform and lifting line, over the coupling's recorded calls (fresh sets
    every round: every cache starts empty), interleaved; and the share of calls that built
    the influence matrices."""
    import dataclasses

    from exuflap.aero_config import strip_set_from_config
    from exuflap.coupling import StripCoupling

    cfg, calls = record_coupling_calls(cycles)
    layout = StripCoupling(cfg)
    nw = 2
    chord, width = np.tile(layout.chord1, nw), np.tile(layout.width, nw)
    m = len(layout.width)
    wings = tuple((i * m, (i + 1) * m) for i in range(nw))
    cfgs = {ind: dataclasses.replace(cfg, aero=dataclasses.replace(cfg.aero, induced=ind))
            for ind in ("uniform", "lifting-line")}
    if _compiled_available():
        cfgs[COMPILED] = dataclasses.replace(cfg, aero=dataclasses.replace(cfg.aero, induced="lifting-line",
                                                                           kernel="compiled"))
        cfgs[UNIFORM_COMPILED] = dataclasses.replace(cfg, aero=dataclasses.replace(cfg.aero, induced="uniform",
                                                                                   kernel="compiled"))
        for key in (COMPILED, UNIFORM_COMPILED):
            ss = strip_set_from_config(cfgs[key], chord, width, wings=wings, mirror=False)
            kin, geo, hold, lag = calls[0]
            ss.loads(kin, lag_state=lag, hold=hold, geometry=geo)          # load the machine code
    best = {k: math.inf for k in cfgs}
    cpu = {k: math.inf for k in cfgs}
    built = 0
    for _ in range(repeat):
        for key, c in cfgs.items():
            ss = strip_set_from_config(c, chord, width, wings=wings, mirror=False)
            n_built = [0]
            if ss.lifting_line is not None:
                hs = ss.lifting_line.horseshoes
                orig = hs.influence

                def counted(*a, _orig=orig, **k):
                    n_built[0] += 1
                    return _orig(*a, **k)
                hs.influence = counted
            t0, c0 = time.perf_counter(), time.process_time()
            for kin, geo, hold, lag in calls:
                ss.loads(kin, lag_state=lag, hold=hold, geometry=geo)
            best[key] = min(best[key], (time.perf_counter() - t0) / len(calls))
            cpu[key] = min(cpu[key], (time.process_time() - c0) / len(calls))
            if ss.lifting_line is not None:
                built = n_built[0]
    return best, cpu, len(calls), built


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--model", default="mst-stall", choices=("mst", "mst-stall"))
    ap.add_argument("--root", default=ROOT, help="import exuflap from this source tree (before / after)")
    ap.add_argument("--replay-cycles", type=float, default=1.0,
                    help="flap cycles of the default rig case whose coupling calls are replayed (0: none)")
    args = ap.parse_args(argv)
    sys.path.insert(0, os.path.abspath(args.root))
    # the kernel is what is timed: numpy's own threads do not enter for these sizes, but keep
    # one BLAS thread as every run does
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):
        for lag in ("fixed-k", "filter"):
            for n in (20, 200, 20000):
                rate, per_call, api = bench(n, args.model, lag, args.repeat)
                print(json.dumps({"benchmark": "aero_kernel", "strips": n, "value": round(rate, 1),
                                  "unit": "strips/s", "model": args.model, "lag": lag, "api": api,
                                  "seconds_per_call": per_call, "root": os.path.abspath(args.root)}), flush=True)
        from exuflap.aero import strips
        if hasattr(strips, "StripSet") and "lifting-line" in getattr(__import__("exuflap.aero.params").aero.params,
                                                                     "INDUCED", ()):
            for lag in ("fixed-k", "filter"):
                for mode, (best, cpu, separated) in bench_induced(args.model, lag, args.repeat).items():
                    print(json.dumps({"benchmark": "aero_kernel_induced", "strips_per_wing": 20, "model": args.model,
                                      "lag": lag, "regimes": mode, "separated_strips": separated,
                                      "uniform_s_per_call": best["uniform"],
                                      "lifting_line_s_per_call": best["lifting-line"],
                                      "ratio": round(best["lifting-line"] / best["uniform"], 3),
                                      "cpu_ratio": round(cpu["lifting-line"] / cpu["uniform"], 3),
                                      **_compiled_fields(best, cpu),
                                      "root": os.path.abspath(args.root)}), flush=True)
            if args.replay_cycles > 0:
                best, cpu, n_calls, built = bench_replay(args.repeat, args.replay_cycles)
                print(json.dumps({"benchmark": "aero_kernel_induced", "strips_per_wing": 20, "model": "mst-stall",
                                  "lag": "fixed-k", "regimes": "coupling-replay", "calls": n_calls,
                                  "influence_built_share": round(built / n_calls, 3),
                                  "uniform_s_per_call": best["uniform"],
                                  "lifting_line_s_per_call": best["lifting-line"],
                                  "ratio": round(best["lifting-line"] / best["uniform"], 3),
                                  "cpu_ratio": round(cpu["lifting-line"] / cpu["uniform"], 3),
                                  **_compiled_fields(best, cpu),
                                  "root": os.path.abspath(args.root)}), flush=True)


if __name__ == "__main__":
    main()
