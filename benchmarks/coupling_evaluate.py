"""Benchmark: cost of one strip-load evaluation of the implicit coupling, by piece (issue 6).

Builds the default case (ffrf wings, 20 strips per wing; ``--variant``: another case of
benchmarks/rig_cycle.py, e.g. ``spar-film``), integrates 0.3 flap cycles to get a
moving, deformed state, then times repeated calls at that frozen state and prints one JSON
object per piece:
  {"benchmark": "coupling_evaluate", "piece": ..., "us_per_call": ..., "share_of_evaluate": ...,
   "machine": ...}
Pieces: the whole ``StripCoupling.evaluate`` (what every Newton residual costs), the wings'
section states (reads + strip rows + section frames), the strip kinematics, the kernel
(``strips.evaluate``), the point forces, applying them to both wings, and the per-step
momentum rate of the recorder (the inertial load-cell part). Best of ``--repeat`` blocks of
``--calls`` calls each.

Run:  python3 benchmarks/coupling_evaluate.py [--calls 2000] [--repeat 3] [--variant NAME] [--root PATH]
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from rig_cycle import machine_text  # noqa: E402


def _best(f, calls, repeat):
    f()
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(calls):
            f()
        best = min(best, (time.perf_counter() - t0) / calls)
    return best * 1e6


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=2000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--root", default=os.path.join(HERE, ".."))
    ap.add_argument("--variant", default="default", help="a variant of benchmarks/rig_cycle.py (e.g. spar-film)")
    args = ap.parse_args(argv)
    sys.path.insert(0, os.path.abspath(args.root))
    from exuflap.aero import kinematics, strips
    from exuflap.config import RunConfig
    from exuflap.coupling import StripCoupling
    from exuflap.rig.solver import simulate_rig
    from exuflap.rig.wings import section_states

    from rig_cycle import variants

    d = variants(RunConfig, os.path.abspath(args.root))[args.variant]
    cfg = dataclasses.replace(d, solver=dataclasses.replace(d.solver, cycles=0.3))
    C = StripCoupling(cfg)
    _, (_, mbs, rig) = simulate_rig(cfg, C, return_system=True)
    t = 0.3 * cfg.period_s
    hold = C._last[0].switch
    st = section_states(C.wings, mbs)
    kin = kinematics.section_kinematics(C.air_velocity, st.v_le, st.a_le, st.e_c, st.e_n,
                                        st.theta_dot, st.theta_ddot, validate=False)
    fl = cfg.flow

    def kernel():
        if getattr(C, "strip_set", None) is not None:          # the kernel's input object
            return C.strip_set.loads(kin, lag_state=None, hold=hold)
        return strips.evaluate(kin, C.chord, C.widths, fl.speed_m_s, fl.density_kg_m3, fl.viscosity_pa_s,
                               cfg.wing.aspect_ratio, cfg.motion.frequency_hz, C.theta_bar, C.params,
                               C.options, lag_state=None, hold=hold, validate=False)
    loads = kernel()
    f_le, f_te = strips.loads_to_point_forces(loads, C.chord, st.e_c, st.e_n)
    pieces = {
        "evaluate (all)": lambda: C.evaluate(mbs, t, hold=hold),
        "section_states": lambda: section_states(C.wings, mbs),
        "section_kinematics": lambda: kinematics.section_kinematics(
            C.air_velocity, st.v_le, st.a_le, st.e_c, st.e_n, st.theta_dot, st.theta_ddot, validate=False),
        "kernel strips.evaluate": kernel,       # StripSet.loads on trees that have it
        "loads_to_point_forces": lambda: strips.loads_to_point_forces(loads, C.chord, st.e_c, st.e_n),
        "apply_strip_loads (both wings)": lambda: [w.apply_strip_loads(mbs, f_le[s], f_te[s], same_iterate=True)
                                                   for w, s in zip(C.wings, C.slices)],
        "momentum_rate (recorder, per step)": lambda: rig.momentum_rate(mbs),
    }
    if getattr(C, "aero_jacobian", False):      # the load derivatives' refresh (every few steps)
        def refresh():
            C._n_post = -1
            C._update_aero_jacobian(mbs, t)
        pieces["aero Jacobian refresh (per refresh)"] = refresh
    machine = machine_text()
    total = None
    for name, f in pieces.items():
        us = _best(f, args.calls, args.repeat)
        total = us if total is None else total
        print(json.dumps({"benchmark": "coupling_evaluate", "piece": name, "us_per_call": round(us, 1),
                          "share_of_evaluate": round(us / total, 3), "strips": len(C.chord),
                          "machine": machine}), flush=True)


if __name__ == "__main__":
    main()
