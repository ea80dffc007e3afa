"""The UVLM reference's static offset (uvlm_static.csv) and exuflap against the reference with it.

PteraSoftware's unsteady solver with the wing at rest (run_uvlm.py static: each pitched case's
wing, pitch and frequency, a plunge of 1e-7 chords) against its steady solver on the same wing,
both Richardson-extrapolated from their medium run and the halvings recorded (chordwise,
spanwise panels; for R-F3 also the steps). Their difference is what the unsteady solver adds to
a wing that does not move: the offset. A physical unsteady mean (or a quasi-steady oscillation)
cannot contain it, so this prints

- the offset per wing (CL, CT of the solver at rest minus the steady solver's),
- the pitched cases' mean lift and mean thrust against the reference less its wing's offset,
  with exuflap (uniform option and lifting line) against both,
- the quasi-steady plunge Q (k 0.02): the unsteady solver's first-harmonic lift against the
  steady solver's lift slope times the plunge angle.

Run (exuflap's environment): python3 benchmarks/uvlm/static_offset.py [--induced-only]
"""
from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import compare_exuflap as CE  # noqa: E402

STATIC_CSV = HERE / "uvlm_static.csv"
HALVINGS = ("medium-nc12", "medium-ns32", "medium-spc96")


def load_static(path=STATIC_CSV):
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    for r in rows:
        for k in ("aspect_ratio", "pitch_deg", "reduced_frequency", "plunge_amplitude_m", "chord_m", "CL_mean",
                  "CL1_amp", "CT_mean"):
            r[k] = float(r[k])
    return rows


def extrapolated(rows, sid, solver, key, halvings=HALVINGS):
    """First-order Richardson from medium and the halvings recorded (of ``halvings``):
    X_m + 2 sum (X_h - X_m)."""
    runs = {r["resolution"]: r[key] for r in rows if r["static_id"] == sid and r["solver"] == solver}
    x = runs["medium"]
    return x + 2.0 * sum(runs[h] - runs["medium"] for h in halvings if h in runs)


def common_halvings(rows, sid):
    """The panel halvings recorded for both solvers of a wing (the steady solver has no steps):
    the offset compares the two at the same refinement."""
    have = {s: {r["resolution"] for r in rows if r["static_id"] == sid and r["solver"] == s}
            for s in ("unsteady", "steady")}
    return tuple(h for h in HALVINGS[:2] if h in have["unsteady"] and h in have["steady"]) + (
        ("medium-spc96",) if "medium-spc96" in have["unsteady"] else ())


def offsets(rows=None):
    """{static_id: dict(like=[case ids], dCL, dCT, CL_rest, CL_steady, CT_rest, CT_steady)}."""
    rows = load_static() if rows is None else rows
    out = {}
    for sid in dict.fromkeys(r["static_id"] for r in rows):
        have = {(r["solver"], r["resolution"]) for r in rows if r["static_id"] == sid}
        if not all((s, lev) in have for s in ("unsteady", "steady") for lev in ("medium", "medium-nc12")):
            continue                 # the chordwise halving carries most of the offset: both needed
        like = next(r["like_cases"] for r in rows if r["static_id"] == sid).split()
        halv = common_halvings(rows, sid)
        v = {f"{q}_{s}": extrapolated(rows, sid, solver, f"{q}_mean", halv)
             for q in ("CL", "CT") for s, solver in (("rest", "unsteady"), ("steady", "steady"))}
        out[sid] = dict(like=like, dCL=v["CL_rest"] - v["CL_steady"], dCT=v["CT_rest"] - v["CT_steady"],
                        halvings=halv, **v)
    return out


def quasi_steady_check(rows=None):
    """Q: (CL1 of the unsteady solver, the steady solver's CL_alpha x alpha_h, alpha_h), both at
    the halvings recorded for Q: alpha_h = 2 k h0 / c is the plunge's angle amplitude, CL_alpha =
    CL / (sin a cos a) from R-F3's steady runs (same wing, a = 5 deg; a flat-plate lattice's lift
    is linear in the normal flow U sin a and turned by cos a)."""
    rows = load_static() if rows is None else rows
    q = next(r for r in rows if r["static_id"] == "Q")
    halv = tuple(r["resolution"] for r in rows if r["static_id"] == "Q" and r["resolution"] in HALVINGS[:2])
    cl1 = extrapolated(rows, "Q", "unsteady", "CL1_amp", halv)
    alpha_h = 2.0 * q["reduced_frequency"] * q["plunge_amplitude_m"] / q["chord_m"]
    a = math.radians(next(r for r in rows if r["static_id"] == "R-F3")["pitch_deg"])
    cla = extrapolated(rows, "R-F3", "steady", "CL_mean", halv) / (math.sin(a) * math.cos(a))
    return cl1, cla * alpha_h, alpha_h


def quasi_steady_case():
    """The Q case as compare_exuflap's case dict (run_uvlm.STATIC; no PteraSoftware needed)."""
    import run_uvlm
    return dict(next(c for sid, _, c in run_uvlm.STATIC if sid == "Q"))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--induced-only", action="store_true", help="exuflap with the lifting line only")
    args = ap.parse_args(argv)
    rows = load_static()
    off = offsets(rows)
    print("| wing | cases | halvings | CL at rest | CL steady | offset | CT at rest | CT steady | offset |")
    print("|---|---|---|---|---|---|---|---|---|")
    for sid, o in off.items():
        print(f"| {sid} | {' '.join(o['like'])} | {', '.join(h[7:] for h in o['halvings'])} | {o['CL_rest']:.4f} | {o['CL_steady']:.4f} | "
              f"{o['dCL'] / o['CL_steady']:+.1%} | {o['CT_rest']:.5f} | {o['CT_steady']:.5f} | "
              f"{o['dCT'] / abs(o['CT_steady']):+.1%} |")
    if any(r["static_id"] == "Q" for r in rows):
        cl1, qs, alpha_h = quasi_steady_check(rows)
        ex = CE.run_exuflap(quasi_steady_case(), "fixed-k", "lifting-line")
        print(f"\nQ (k 0.02 plunge, alpha_h {alpha_h:.3f} rad): UVLM CL1 {cl1:.4f}, steady solver's CL_alpha x "
              f"alpha_h {qs:.4f} (UVLM {cl1 / qs - 1:+.1%}), lifting line {ex['CL1_amp']:.4f} "
              f"({ex['CL1_amp'] / cl1 - 1:+.1%} of the UVLM, {ex['CL1_amp'] / qs - 1:+.1%} of the steady solver's)")
    cases = {c["case_id"]: c for c in CE.load_cases()}
    inds = ("lifting-line",) if args.induced_only else ("uniform", "lifting-line")
    print("\n| case | CL UVLM | less offset | " + " | ".join(f"{i} CL | vs UVLM | vs less offset" for i in inds)
          + " | CT UVLM | less offset | " + " | ".join(f"{i} CT | vs UVLM | vs less offset" for i in inds) + " |")
    print("|---" * (5 + 6 * len(inds) + 1) + "|")
    for sid, o in off.items():
        for cid in o["like"]:
            c = cases[cid]
            ex = {i: CE.run_exuflap(c, "fixed-k", None if i == "uniform" else i) for i in inds}
            cl_c, ct_c = c["CL_mean"] - o["dCL"], c["CT_mean"] - o["dCT"]
            scale = (c["CL_mean"] ** 2 + c["CL1_amp"] ** 2 / 2) / (math.pi * c["aspect_ratio"])
            tscale, _ = CE.thrust_reference(c)
            tscale_c = scale if abs(ct_c) < 0.1 * scale else abs(ct_c)     # the case table's rule
            line = f"| {cid} | {c['CL_mean']:.4f} | {cl_c:.4f} | "
            line += " | ".join(f"{ex[i]['CL_mean']:.4f} | {ex[i]['CL_mean'] / c['CL_mean'] - 1:+.1%} | "
                               f"{ex[i]['CL_mean'] / cl_c - 1:+.1%}" for i in inds)
            line += f" | {c['CT_mean']:.5f} | {ct_c:.5f} | "
            line += " | ".join(f"{ex[i]['CT_mean']:.5f} | {(ex[i]['CT_mean'] - c['CT_mean']) / tscale:+.1%} | "
                               f"{(ex[i]['CT_mean'] - ct_c) / tscale_c:+.1%}"
                               for i in inds)
            print(line + " |")
    print("\nthrust errors against |CT| (against the induced-drag scale where the case table uses it)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
