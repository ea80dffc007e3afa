"""Benchmark: wall time per simulated flap cycle of the Exudyn rig, after start-up (issue 6).

One JSON object per line (like benchmarks/aero_kernel.py):
  {"benchmark": "rig_cycle", "variant": ..., "wall_s_per_cycle": ..., "ratio_to_reference": ...,
   "realtime_factor": ..., "machine": ...}
for the default case (``RunConfig()``: ffrf wings, crank-rocker, load cells, 20 strips per wing,
implicit coupling, ``solver.step_s``) and the variants lifting line (``aero.induced``), explicit /
iterative coupling, beam wing, half rig, the prescribed rigid analysis (``structure.model =
'none'``, no Exudyn), the default without the stored states (``output.states = false``) and the
spar-and-film wing (``spar-film``: wings/rect-ar558-spar-film.toml, ``structure.model = 'spar'``,
its model's default numerics; ``spar-film-1ms``: its earlier ones, 1 ms and regime re-solves),
the compiled residual path (``compiled``, ``lifting-line-compiled``, ``spar-film-compiled``:
``aero.kernel = "compiled"``, with numba installed), the air-off floors ``no-air`` and
``spar-film-no-air`` (``aero.model = 'none'``: Exudyn's own work and the recorder, no strip
loads; not in the default list) and the default plate wing as the ANCF plate (``ancf``, its
model's 1/1024 s step; not in the default list: ``--variants default,ancf``), then
  {"benchmark": "rig_cycle_profile", ...}   time split Exudyn / coupling adapter / kernel / recorder /
                                             stored-states recorder,
                                             and strip evaluations / regime re-solves per step
  {"benchmark": "rig_cycle_accuracy", ...}  mean load-cell forces (last cycle) of the default
                                             case (and the spar-film variant) at its step and at
                                             1 ms against a fine-step reference (0.25 ms): the 1 %
                                             check (0.5 % for the spar wing, whose MST-Stall
                                             torsional limit cycle scatters the cycle means by
                                             +-2 %: there the mean over cycles 3 to
                                             --accuracy-cycles, and its standard error)
Per variant: ``--cycles`` cycles are simulated (the crank ramp takes ``rig.ramp_cycles``); the
wall time is taken between the ends of cycle 1 and of the last cycle, from time stamps of the
solver's accepted steps (``time.perf_counter``), so the model build and the start-up cycle are
excluded. ``ratio_to_reference`` is against the default variant of the same run; best of
``--repeat`` runs (the machine is shared and noisy). ``realtime_factor`` = wall / simulated time.
``cpu_s_per_cycle``: this process's CPU time over the same window (what other load on a shared
machine moves least).

Run:  python3 benchmarks/rig_cycle.py [--repeat 2] [--cycles 2] [--no-accuracy] [--root PATH]
(``--root`` imports exuflap from another source tree, e.g. an export of an older commit, to
compare before / after on the same machine in the same session.)
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import platform
import sys
import time

import numpy as np

KEYS = ("loadcell_vertical_N", "loadcell_horizontal_N")


def machine_text() -> str:
    cpu = platform.processor() or ""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{cpu} x{os.cpu_count()} cores, {platform.system()} {platform.release()}, Python {platform.python_version()}"


def _replace(cfg, **sections):
    return dataclasses.replace(cfg, **{k: dataclasses.replace(getattr(cfg, k), **v) for k, v in sections.items()})


def _has_compiled_kernel(cfg):
    """The tree has ``aero.kernel`` and numba is installed."""
    if not hasattr(cfg.aero, "kernel"):
        return False
    from exuflap.aero import induced_compiled

    return induced_compiled.available()


def variants(RunConfig, root="."):
    d = RunConfig()
    # the spar-and-film wing (issue 12): GE-beam leading-edge spar with ribs, polyester film, at
    # its model's default numerics (solver_defaults: one Newton solve a step)
    from exuflap.case import resolve

    spar = resolve(RunConfig().with_overrides({"wing.file": os.path.join(root, "wings", "rect-ar558-spar-film.toml"),
                                               "structure.model": "spar"}))
    return {
        "default": d,
        "explicit": _replace(d, solver={"coupling": "explicit"}),
        "iterative": _replace(d, solver={"coupling": "iterative"}),
        "beam": _replace(d, structure={"model": "beam"}),
        "half": _replace(d, rig={"layout": "half"}),
        "prescribed": _replace(d, structure={"model": "none"}),
        # the default with the air off: Exudyn's own work and the recorder (see spar-film-no-air)
        "no-air": _replace(d, aero={"model": "none"}),
        # the default without the stored states (output.states): the recording's cost
        "no-states": _replace(d, output={"states": False}),
        # span-load-aware induced velocity (mst-spec 10) on the default case
        "lifting-line": _replace(d, aero={"induced": "lifting-line"}),
        # the same with the lifting line's compiled kernels (aero.kernel, exuflap[fast]); trees
        # from before the key, or without numba, skip it
        **({"lifting-line-compiled": _replace(d, aero={"induced": "lifting-line", "kernel": "compiled"})}
           if _has_compiled_kernel(d) else {}),
        # the default with the compiled kernels (aero.kernel): the wings' section states and
        # load application compiled, the uniform strip kernel in numpy
        **({"compiled": _replace(d, aero={"kernel": "compiled"})} if _has_compiled_kernel(d) else {}),
        # the earlier default numerics (1 ms step, Newton tolerance 1e-6), for before/after
        "step-1ms-tol1e-6": _replace(d, solver={"step_s": 1e-3, "relative_tolerance": 1e-6}),
        "spar-film": spar,
        # the same with the compiled section states and node forces (aero.kernel, exuflap[fast])
        **({"spar-film-compiled": _replace(spar, aero={"kernel": "compiled"})} if _has_compiled_kernel(d) else {}),
        # the same rig and wing with the air off (aero.model 'none': no strip loads, no Python
        # in the residual): the floor that Exudyn's own work and the recorder set per cycle
        "spar-film-no-air": _replace(spar, aero={"model": "none"}),
        # the spar wing's earlier default numerics (1 ms step, up to 20 regime re-solves a step)
        "spar-film-1ms": _replace(spar, solver={"step_s": 1e-3, "max_iterations": 20}),
        # the same plate wing as the geometrically nonlinear ANCF plate (issue 13), at its model's
        # default numerics (solver_defaults: a 1/1024 s step); goal: within 25 x the default
        "ancf": resolve(RunConfig().with_overrides({"structure.model": "ancf"})),
    }


class _Clock:
    """Time stamps of accepted steps (post-step hook of the rig) and per-part accumulators."""

    def __init__(self):
        self.stamps = []
        self.cpu = []          # process CPU time at the same stamps (less moved by other load)
        self.parts = {}

    def add(self, name, dt):
        self.parts[name] = self.parts.get(name, 0.0) + dt


def _wrap(obj, name, clock, part):
    """Time calls of obj.name into clock.parts[part]; only the outermost call of a part counts
    (e.g. a post-Newton check that evaluates the strips again)."""
    orig = getattr(obj, name)
    depth = clock.__dict__.setdefault("depth", {})

    def timed(*a, **k):
        if depth.get(part, 0):
            return orig(*a, **k)
        depth[part] = 1
        t0 = time.perf_counter()
        try:
            return orig(*a, **k)
        finally:
            depth[part] = 0
            clock.add(part, time.perf_counter() - t0)
    setattr(obj, name, timed)
    return orig


def _count(obj, name, clock, key, when=lambda result: True):
    """Count calls of obj.name (every call, nested ones too) into clock.counts[key]."""
    orig = getattr(obj, name)
    counts = clock.__dict__.setdefault("counts", {})

    def counted(*a, **k):
        out = orig(*a, **k)
        if when(out):
            counts[key] = counts.get(key, 0) + 1
        return out
    setattr(obj, name, counted)
    return orig


def run_case(cfg, clock=None, profile=False):
    """Simulate cfg; return (columns, wall per cycle after the first cycle, clock)."""
    from exuflap.rig import solver as S
    from exuflap.simulate import simulate_columns

    clock = clock or _Clock()
    restore = []
    rec_call = S._Recorder.__call__

    def stamped(self, mbs, t):
        clock.stamps.append((t, time.perf_counter()))
        clock.cpu.append(time.process_time())
        return rec_call(self, mbs, t)
    S._Recorder.__call__ = stamped
    restore.append((S._Recorder, "__call__", rec_call))
    if profile:
        from exuflap import coupling as C
        from exuflap.aero import kinematics, strips
        # kernel = the strip theory (kinematics + loads); adapter = everything else the coupling
        # does per residual / step (reading wings, point forces, applying loads, regime checks,
        # load derivatives); recorder = per-step output rows; Exudyn = the rest of the solve.
        kernel = [(strips, "loads_to_point_forces"), (kinematics, "section_kinematics")]
        # the kernel's entry: StripSet.loads, or strips.evaluate on a tree from before it (--root)
        kernel.append((strips.StripSet, "loads") if hasattr(strips, "StripSet") else (strips, "evaluate"))
        for mod, nm in kernel:
            restore.append((mod, nm, _wrap(mod, nm, clock, "kernel")))
        for nm in ("evaluate", "_post_newton_implicit", "_update_aero_jacobian", "_post_newton_iterative",
                   "_pre_step"):
            if hasattr(C.StripCoupling, nm):
                restore.append((C.StripCoupling, nm, _wrap(C.StripCoupling, nm, clock, "coupling_total")))
        restore.append((C.StripCoupling, "record", _wrap(C.StripCoupling, "record", clock, "coupling_record")))
        # deterministic work counters (no timing noise): strip evaluations, and regime re-solves
        # (the post-Newton check asks for one by returning an error > 0)
        restore.append((C.StripCoupling, "evaluate", _count(C.StripCoupling, "evaluate", clock, "evaluations")))
        if hasattr(C.StripCoupling, "_post_newton_implicit"):
            restore.append((C.StripCoupling, "_post_newton_implicit",
                            _count(C.StripCoupling, "_post_newton_implicit", clock, "resolves",
                                   when=lambda r: r[0] > 0.0)))
        _wrap(S._Recorder, "__call__", clock, "recorder_total")
        try:
            from exuflap.recording import RigStatesRecorder
        except ImportError:          # --root of a tree before the stored states
            RigStatesRecorder = None
        if RigStatesRecorder is not None:
            restore.append((RigStatesRecorder, "__call__", _wrap(RigStatesRecorder, "__call__", clock, "states")))
    try:
        cols = simulate_columns(cfg)
    finally:
        for obj, nm, fn in reversed(restore):
            setattr(obj, nm, fn)
    T = cfg.period_s
    if cfg.structure.model == "none" or not clock.stamps:
        return cols, None, clock
    ts = [(t, w) for t, w in clock.stamps]
    t_end, w_end = ts[-1]
    i1 = min(range(len(ts)), key=lambda i: abs(ts[i][0] - T))
    t1, w1 = ts[i1]
    n_cyc = (t_end - t1) / T
    clock.cpu_per_cycle = (clock.cpu[-1] - clock.cpu[i1]) / n_cyc
    return cols, (w_end - w1) / n_cyc, clock


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2, help="best of R runs per variant")
    ap.add_argument("--cycles", type=float, default=2.0, help="simulated cycles per run (>= 1.5)")
    ap.add_argument("--variants",
                    default="default,lifting-line,explicit,iterative,beam,half,prescribed,no-states,"
                            "step-1ms-tol1e-6,spar-film")
    ap.add_argument("--no-accuracy", action="store_true", help="skip the fine-step accuracy check")
    ap.add_argument("--no-profile", action="store_true")
    ap.add_argument("--profile-variant", default="default", help="the variant the profile split is taken of")
    ap.add_argument("--reference-step", type=float, default=2.5e-4, help="fine step of the accuracy reference (s)")
    ap.add_argument("--check-steps", default="default,1e-3", help="steps checked against the reference")
    ap.add_argument("--accuracy-variants", default="default",
                    help="variants whose mean load cells are checked against the fine-step reference "
                         "(spar-film: add it with --reference-step 0.0005, its 0.25 ms reference takes ~10 min)")
    ap.add_argument("--accuracy-cycles", type=float, default=12.0,
                    help="spar wing: cycles simulated for the accuracy check (mean over cycles 3..N)")
    ap.add_argument("--root", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
    args = ap.parse_args(argv)
    sys.path.insert(0, os.path.abspath(args.root))
    # exudyn imported the way exuflap imports it (its module choice, exuflap.rig.exudyn_module;
    # a tree from before that choice imports the checked module); import cost not in any timing
    import exuflap.rig
    import exudyn

    from exuflap.config import RunConfig

    module = getattr(exudyn, "_compiledModuleName", "exudynCPP")
    machine = f"{machine_text()}, {module}"
    all_v = variants(RunConfig, os.path.abspath(args.root))
    names = [v for v in args.variants.split(",") if v]
    results = {}
    for name in names:
        cfg = _replace(all_v[name], solver={"cycles": args.cycles}, output={"plots": False})
        best, best_cpu = math.inf, math.inf
        for _ in range(args.repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            cols, per_cycle, clock = run_case(cfg)
            total, total_cpu = time.perf_counter() - t0, time.process_time() - c0
            if per_cycle is None:        # prescribed analysis: no solver steps, no start-up
                per_cycle, cpu = total / cfg.solver.cycles, total_cpu / cfg.solver.cycles
            else:
                cpu = clock.cpu_per_cycle
            best, best_cpu = min(best, per_cycle), min(best_cpu, cpu)
        results[name] = (best, cfg, best_cpu)
    ref = results.get("default", next(iter(results.values())))[0]
    for name, (wall, cfg, cpu) in results.items():
        print(json.dumps({
            "benchmark": "rig_cycle", "variant": name, "wall_s_per_cycle": round(wall, 4),
            "cpu_s_per_cycle": round(cpu, 4),
            "ratio_to_reference": round(wall / ref, 3), "reference": "default",
            "realtime_factor": round(wall * cfg.motion.frequency_hz, 3),
            "structure": cfg.structure.model, "coupling": cfg.solver.coupling, "layout": cfg.rig.layout,
            "strips_per_wing": cfg.aero.strips, "step_s": cfg.solver.step_s,
            "newton": cfg.solver.newton, "relative_tolerance": cfg.solver.relative_tolerance,
            "machine": machine}), flush=True)

    if not args.no_profile:
        cfg = _replace(all_v[args.profile_variant], solver={"cycles": args.cycles}, output={"plots": False})
        clock = _Clock()
        t0 = time.perf_counter()
        cols, per_cycle, clock = run_case(cfg, clock, profile=True)
        steps = len(cols["time_s"]) - 1
        counts = getattr(clock, "counts", {})
        wall = clock.stamps[-1][1] - clock.stamps[0][1]      # the solve (after model build)
        kern = clock.parts.get("kernel", 0.0)
        coup = clock.parts.get("coupling_total", 0.0) + clock.parts.get("coupling_record", 0.0) - kern
        rec = clock.parts.get("recorder_total", 0.0) - clock.parts.get("coupling_record", 0.0)
        sta = clock.parts.get("states", 0.0)
        exu_t = wall - kern - coup - rec - sta
        print(json.dumps({
            "benchmark": "rig_cycle_profile", "variant": args.profile_variant, "solve_wall_s": round(wall, 3),
            "build_s": round(clock.stamps[0][1] - t0, 3),
            "share_exudyn": round(exu_t / wall, 3), "share_coupling_adapter": round(coup / wall, 3),
            "share_kernel": round(kern / wall, 3), "share_recorder": round(rec / wall, 3),
            "share_states": round(sta / wall, 3),
            "evaluations_per_step": round(counts.get("evaluations", 0) / steps, 3),
            "resolves_per_step": round(counts.get("resolves", 0) / steps, 3),
            "note": "Exudyn = solve wall time minus Python time in the coupling, kernel, recorder and states",
            "machine": machine}), flush=True)

    if not args.no_accuracy:
        # Default case (solver.cycles) at the checked steps against the same case at the fine
        # reference step: mean load-cell forces over the last cycle.
        def means(cfg):
            cols, _, _ = run_case(cfg)
            t = cols["time_s"]
            T = cfg.period_s
            if cfg.structure.model != "spar":
                last = t > t[-1] - T + 1e-9
                return {k: float(cols[k][last].mean()) for k in KEYS}, None
            # the limit cycle: every cycle after the first two, and the cycle means' standard error
            n = int(round(t[-1] / T))
            per = np.array([[cols[k][(t > c * T + 1e-9) & (t <= (c + 1) * T + 1e-9)].mean() for k in KEYS]
                            for c in range(2, n)])
            se = per.std(axis=0, ddof=1) / math.sqrt(len(per))
            return dict(zip(KEYS, map(float, per.mean(axis=0)))), dict(zip(KEYS, map(float, se)))
        # The reference is tight in both step and Newton tolerance; checked cases keep the
        # default tolerance. Tolerance: 1 % for the default case, 0.5 % for the spar wing (issue 12).
        h_ref = args.reference_step
        for vname in [v for v in args.accuracy_variants.split(",") if v]:
            vbase = all_v[vname]
            spar = vbase.structure.model == "spar"
            tol = 0.005 if spar else 0.01
            if spar:
                vbase = _replace(vbase, solver={"cycles": args.accuracy_cycles})
            # the reference also re-solves every step whose regimes differ at its solution
            ref_solver = {"step_s": h_ref, "relative_tolerance": 1e-6}
            if spar:
                ref_solver["max_iterations"] = 20
            r, r_se = means(_replace(vbase, solver=ref_solver))
            for hs in args.check_steps.split(","):
                h = vbase.solver.step_s if hs == "default" else float(hs)
                m, m_se = means(_replace(vbase, solver={"step_s": h}))
                rel = {k: abs(m[k] - r[k]) / abs(r[k]) for k in m}
                row = {
                    "benchmark": "rig_cycle_accuracy", "variant": vname, "step_s": h,
                    "reference_step_s": h_ref, "mean": {k: round(v, 5) for k, v in m.items()},
                    "reference_mean": {k: round(v, 5) for k, v in r.items()},
                    "relative_error": {k: round(v, 5) for k, v in rel.items()}, "tolerance": tol,
                    "ok": all(v <= tol for v in rel.values()), "machine": machine}
                if spar:
                    row.update(cycles=f"3..{int(args.accuracy_cycles)}",
                               standard_error={k: round(m_se[k], 5) for k in KEYS},
                               reference_standard_error={k: round(r_se[k], 5) for k in KEYS})
                print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
