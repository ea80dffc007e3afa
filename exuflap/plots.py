"""PNG plots of a run, a rig run (like the paper's Fig. 4), a sweep and a comparison
(matplotlib, Agg, headless). Plots draw from plain data (columns, rows, numbers) and import
nothing of exuflap: the callers (results, sweeps, comparison, api) hand them what to draw.

``plot_run(columns, out_dir, period_s=..., title=..., means=...)``: ``cycle.png``: CL and CT
over the last flap cycle (phase 0..1) with the fractions of strips in each regime (attached /
dynamic stall / separated, mst-spec 4.3) shaded; for a rig run also ``loadcell.png``: vertical
and horizontal load-cell force with their aerodynamic and inertial parts (interface.md:
loadcell = aero + inertial), tip deflection and twist, over one cycle; with ``stations_m``
also ``stations.png`` (:func:`plot_stations`: section loads along the span). ``plot_sweep(rows, keys,
out_dir)``: ``sweep.png``: the mean load-cell forces (mean lift and thrust without a rig)
against each swept key. ``plot_compare(...)``: a run against a measurement over one cycle.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

REGIMES = (("attached_fraction", "attached", "#cfe8cf"),
           ("dynamic_stall_fraction", "dynamic stall", "#ffe4a8"),
           ("separated_fraction", "separated", "#f4b6b6"))


def pyplot():
    """matplotlib.pyplot on the headless Agg backend."""
    import matplotlib

    matplotlib.use("Agg", force=True)  # headless: never needs a display
    import matplotlib.pyplot as plt

    return plt


def warm_up():
    """Import pyplot and draw one throwaway figure (backend, fonts, text layout): what makes a
    process's first plot slow (about 0.5 s here, against 0.1 s for the next). A sweep calls this
    on a core its workers leave idle in their last round, so its final plot is quick."""
    import io

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(2, 2))
    ax.plot([0.0, 1.0], [0.0, 1.0], "o-", label="x")
    ax.set_xlabel("x")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(io.BytesIO(), format="png", dpi=30)
    plt.close(fig)


def last_cycle(columns: dict, period_s: float):
    """Indices of the last full cycle and its phase 0..1 (phase 0 = start of that cycle)."""
    t = np.asarray(columns["time_s"], dtype=float)
    t0 = t[-1] - period_s
    sel = t >= t0 - 1e-9 * period_s
    return sel, (t[sel] - t0) / period_s


def plot_run(columns: dict, out_dir, *, period_s: float, title: str = "", means=None, stations_m=()) -> list:
    """Write the run's PNGs into ``out_dir``; returns their paths.

    ``columns``: the run's output columns (interface.md names); ``period_s``: the flap period;
    ``title``: the cycle figure's title; ``means``: the summary's cycle means by column (the
    load-cell figure's titles; results.cycle_stats, so titles and summary.json agree);
    ``stations_m``: the span stations of the ``station{i}_*`` columns (``stations.png``)."""
    plt = pyplot()
    out_dir = Path(out_dir)
    cols = columns
    means = means or {}
    sel, phase = last_cycle(cols, period_s)
    paths = []

    # --- CL, CT and regimes over the last cycle
    fig, axes = plt.subplots(3, 1, figsize=(7, 7.5), sharex=True,
                             gridspec_kw={"height_ratios": [2, 2, 1]})
    for ax, name in zip(axes[:2], ("CL", "CT")):
        if name in cols:
            ax.plot(phase, np.asarray(cols[name])[sel], "k-", lw=1.5)
        ax.set_ylabel(name)
        ax.axhline(0.0, color="0.6", lw=0.6)
        ax.grid(alpha=0.3)
    fr = [(np.asarray(cols[c])[sel], lab, col) for c, lab, col in REGIMES if c in cols]
    ax = axes[2]
    if fr:
        ax.stackplot(phase, *[f[0] for f in fr], labels=[f[1] for f in fr], colors=[f[2] for f in fr])
        ax.legend(loc="upper right", fontsize=7, ncol=3)
        # Shade the coefficient panels by the dominant regime too, so stall is visible there.
        dom = np.argmax(np.vstack([f[0] for f in fr]), axis=0)
        for a in axes[:2]:
            for j, (_, _, colr) in enumerate(fr):
                a.fill_between(phase, 0, 1, where=dom == j, color=colr, alpha=0.5,
                               transform=a.get_xaxis_transform(), lw=0)
    ax.set_ylim(0, 1)
    ax.set_ylabel("strip fraction")
    ax.set_xlabel("flap phase (last cycle)")
    ax.set_xlim(0, 1)
    axes[0].set_title(title, fontsize=9)
    paths.append(_save(plt, fig, out_dir / "cycle.png"))

    # --- rig: load cells (paper Fig. 4)
    if "loadcell_vertical_N" in cols:
        fig, axes = plt.subplots(2, 2, figsize=(10, 6.5), sharex=True)
        for ax, d in zip(axes[0], ("vertical", "horizontal")):
            lc = np.asarray(cols[f"loadcell_{d}_N"])[sel]
            ax.plot(phase, lc, "k-", lw=1.6, label="load cell")
            if f"inertial_{d}_N" in cols:
                ine = np.asarray(cols[f"inertial_{d}_N"])[sel]
                ax.plot(phase, lc - ine, "b--", lw=1.0, label="aerodynamic")
                ax.plot(phase, ine, "r:", lw=1.0, label="inertial")
            ax.axhline(0.0, color="0.6", lw=0.6)
            ax.set_ylabel(f"{d} force [N]")
            m = means.get(f"loadcell_{d}_N", float("nan"))
            ax.set_title(f"{d} load cell: mean {m:.3g} N = {m / 9.80665e-3:.3g} gf", fontsize=9)
            ax.legend(fontsize=7)
            ax.grid(alpha=0.3)
        for ax, (c, lab) in zip(axes[1], (("tip_deflection_m", "tip deflection [m]"),
                                          ("tip_twist_deg", "tip twist [deg]"))):
            if c in cols:
                ax.plot(phase, np.asarray(cols[c])[sel], "g-", lw=1.2)
            ax.set_ylabel(lab)
            ax.set_xlabel("flap phase (last cycle)")
            ax.grid(alpha=0.3)
        paths.append(_save(plt, fig, out_dir / "loadcell.png"))
    if stations_m:
        paths.append(plot_stations(cols, out_dir, period_s=period_s, stations_m=stations_m, title=title))
    return paths


def plot_stations(columns: dict, out_dir, *, period_s: float, stations_m, title: str = "") -> Path:
    """``stations.png``: the section normal force per unit span at each span station over the
    last flap cycle (``station{i}_normal_N_per_m``), the flap angle beneath, and the section
    twist (``station{i}_twist_deg``) where the run has it."""
    plt = pyplot()
    cols = columns
    sel, phase = last_cycle(cols, period_s)
    twist = all(f"station{i + 1}_twist_deg" in cols for i in range(len(stations_m)))
    panels = 3 if twist else 2
    fig, axes = plt.subplots(panels, 1, figsize=(7, 2.6 * panels + 1.0), sharex=True,
                             gridspec_kw={"height_ratios": [2] + [1] * (panels - 1)})
    for i, y in enumerate(stations_m):
        label = f"y = {y:g} m"
        key = f"station{i + 1}_normal_N_per_m"
        if key in cols:
            axes[0].plot(phase, np.asarray(cols[key])[sel], lw=1.4, label=label)
        if twist:
            axes[1].plot(phase, np.asarray(cols[f"station{i + 1}_twist_deg"])[sel], lw=1.2, label=label)
    axes[0].set_ylabel("section normal force [N/m]")
    axes[0].axhline(0.0, color="0.6", lw=0.6)
    axes[0].legend(fontsize=7)
    axes[0].set_title(title, fontsize=9)
    if twist:
        axes[1].set_ylabel("section twist [deg]")
    ax = axes[-1]
    if "flap_angle_deg" in cols:
        ax.plot(phase, np.asarray(cols["flap_angle_deg"])[sel], "k-", lw=1.2)
    ax.set_ylabel("flap angle [deg]")
    ax.set_xlabel("flap phase (last cycle)")
    ax.set_xlim(0, 1)
    for a in axes:
        a.grid(alpha=0.3)
    return _save(plt, fig, Path(out_dir) / "stations.png")


def _save(plt, fig, path, **kw):
    """Lay out, write (90 dpi) and close ``fig``; returns ``path``."""
    fig.tight_layout()
    fig.savefig(path, dpi=90, **kw)
    plt.close(fig)
    return path


def _num(values):
    try:
        return np.array([float(v) for v in values]), None
    except ValueError:
        cats = list(dict.fromkeys(values))
        return np.array([cats.index(v) for v in values], dtype=float), cats


def plot_sweep(rows: list, keys: list, out_dir) -> Path:
    """``sweep.png``: mean forces against each swept key (one line per combination of the others).

    ``rows`` are ``sweep.csv`` rows as dicts of strings; failed cases have no means and are left out.
    """
    plt = pyplot()
    ok = [r for r in rows if r.get("status") in ("ok", "cached")]
    header = list(rows[0]) if rows else []
    if "mean_loadcell_vertical_N" in header and any(r.get("mean_loadcell_vertical_N") for r in ok):
        ys = (("mean_loadcell_vertical_N", "mean vertical load cell [N]"),
              ("mean_loadcell_horizontal_N", "mean horizontal load cell [N]"))
    else:
        ys = (("mean_lift_N", "mean lift [N]"), ("mean_thrust_N", "mean thrust [N]"))
    nk = max(len(keys), 1)
    fig, axes = plt.subplots(2, nk, figsize=(4.5 * nk, 6.5), squeeze=False)
    for j, key in enumerate(keys):
        others = [k for k in keys if k != key]
        groups = {}
        for r in ok:
            groups.setdefault(tuple(r[k] for k in others), []).append(r)
        for i, (ycol, ylab) in enumerate(ys):
            ax = axes[i, j]
            for g, rs in groups.items():
                x, cats = _num([r[key] for r in rs])
                y = np.array([float(r[ycol]) if r.get(ycol) not in (None, "") else np.nan for r in rs])
                order = np.argsort(x, kind="stable")
                label = ", ".join(f"{k}={v}" for k, v in zip(others, g)) or None
                ax.plot(x[order], y[order], "o-", label=label)
                if cats:
                    ax.set_xticks(range(len(cats)), cats)
            ax.set_xlabel(key)
            ax.set_ylabel(ylab)
            ax.grid(alpha=0.3)
            if others and len(groups) <= 8:
                ax.legend(fontsize=7)
    return _save(plt, fig, Path(out_dir) / "sweep.png")


def plot_compare(sim: dict, meas: dict, run_cols: dict, report: dict, path) -> None:
    """``compare.png``: per force (``vertical``, ``horizontal``) the run's cycle and the aligned,
    phase-averaged measurement on one phase grid, with the metrics of ``report`` in the titles."""
    plt = pyplot()
    n = sim["vertical"].size
    ph = np.arange(n + 1) / n
    fig, axes = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for ax, d in zip(axes, ("vertical", "horizontal")):
        ax.plot(ph, np.append(sim[d], sim[d][0]), "k-", lw=1.5, label=f"run ({run_cols[d]})")
        ax.plot(ph, np.append(meas[d], meas[d][0]), "r--", lw=1.2, label="measured (phase-averaged, aligned)")
        m = report[d]
        ax.set_title(f"{d}: mean error {m['mean_error_N']:+.3g} N, amplitude error {m['amplitude_error_N']:+.3g} N, "
                     f"RMS diff {m['rms_difference_N']:.3g} N", fontsize=8)
        ax.set_ylabel(f"{d} force [N]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    axes[-1].set_xlabel("flap phase")
    _save(plt, fig, path, format="png")
