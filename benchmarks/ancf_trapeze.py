"""Reference figures: the trapeze stiffening of the twisted ANCF plate against a moderate-rotation estimate.

The default plate wing (wings/rect-ar558.toml: 6 mm, E 2.8 GPa, nu 0.3) clamped at its root,
a dead torque T about the span axis at the tip edge (SolveStatic, load steps), the tip twist
theta of the ANCF plate (structure.model = "ancf", mesh ``--mesh``) against:
  linear:    T / K with K the project's linear plate FE (BFS + QM6, 8 x 24) tip stiffness;
  estimate:  the moderate-rotation (Wagner / Buckley) strip law with uniform twist rate
             theta' = theta / L:  T = K theta + E t c^5 theta^3 / (360 L^3)  (the membrane
             tension of the twisted strip, I4 - Ip^2 / A = t c^5 / 180 for a rectangle),
             solved for theta.
One JSON line per torque: {"benchmark": "ancf_trapeze", "torque_Nm", "linear_deg",
"ancf_deg", "estimate_deg", "secant_ratio_ancf", "secant_ratio_estimate"}.

Run:  python3 benchmarks/ancf_trapeze.py [--mesh 10x3] [--angles 5,15,30,45]
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mesh", default="10x3", help="ANCF mesh span x chord elements")
    ap.add_argument("--angles", default="5,15,30,45", help="linear twist angles (deg) that set the torques")
    ap.add_argument("--root", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
    args = ap.parse_args(argv)
    sys.path.insert(0, os.path.abspath(args.root))
    from scipy.optimize import brentq

    from exuflap.config import RunConfig

    ns, nc = (int(x) for x in args.mesh.lower().split("x"))
    cfg = RunConfig().with_overrides({"structure.model": "ancf", "structure.ancf.span_elements": ns,
                                      "structure.ancf.chord_elements": nc})
    p, L, c = cfg.wing.structure.plate, cfg.wing.half_span_m, cfg.wing.chord_m
    K = plate_fe_stiffness(cfg)
    cubic = p.youngs_modulus_pa * p.thickness_m * c ** 5 / (360.0 * L ** 3)
    for deg in (float(a) for a in args.angles.split(",")):
        T = K * math.radians(deg)
        steps = max(1, int(math.ceil(deg / 4.0)))
        th = ancf_twist_deg(cfg, T, steps)
        est = math.degrees(brentq(lambda x: K * x + cubic * x ** 3 - T, 0.0, math.radians(deg)))
        print(json.dumps({"benchmark": "ancf_trapeze", "mesh": args.mesh, "torque_Nm": round(T, 4),
                          "linear_deg": deg, "ancf_deg": round(th, 3), "estimate_deg": round(est, 3),
                          "secant_ratio_ancf": round(deg / th, 4), "secant_ratio_estimate": round(deg / est, 4),
                          "linear_stiffness_Nm_per_rad": round(K, 4)}), flush=True)


def plate_fe_stiffness(cfg):
    """Tip torque / tip twist (N m / rad) of the linear plate FE (8 x 24, root clamped)."""
    from exuflap.rig import plate_fe

    w, p = cfg.wing, cfg.wing.structure.plate
    return plate_fe.tip_torsional_stiffness(plate_fe.PlateMesh(w.chord_m, w.half_span_m, 8, 24), e=p.youngs_modulus_pa,
                                            nu=p.poisson_ratio, t=p.thickness_m, rho=p.density_kg_m3)


def ancf_twist_deg(cfg, torque, steps):
    """Tip twist (deg, nose-up) of the ANCF plate on ground under a dead tip torque about +y."""
    import exudyn as exu
    import exudyn.itemInterface as ii
    import numpy as np

    from exuflap.rig import plate_fe
    from exuflap.rig.solver import solve_static
    from exuflap.rig.wings import add_wing

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    g = mbs.AddObject(ii.ObjectGround())
    L = cfg.wing.half_span_m
    w = add_wing(mbs, cfg, 1, g, np.eye(4), [L], gravity=False)
    for i, s in enumerate(plate_fe.edge_shares(w.nc)):
        mk = mbs.AddMarker(ii.MarkerNodeRigid(nodeNumber=w.nodes[w.node_index(i, w.ns)]))
        mbs.AddLoad(ii.LoadTorqueVector(markerNumber=mk, loadVector=[0.0, s * torque, 0.0]))
    mbs.Assemble()
    solve_static(mbs, load_steps=steps, relative_tolerance=1e-9, absolute_tolerance=1e-9, sparse=True)
    return float(w.twist_deg_at(mbs, [L])[0])


if __name__ == "__main__":
    main()
