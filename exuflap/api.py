"""The six commands as Python functions: ``run``, ``sweep``, ``info``, ``identify``, ``compare``,
``plot`` (interface.md). ``exuflap.<name>`` is the function of the same name here; the command
line (:mod:`exuflap.cli`) parses arguments, calls these and prints.

Errors: :class:`~exuflap.errors.UserError` for bad input (the CLI's exit 2), among them an output
path that cannot be used, found before anything runs; :class:`~exuflap.errors.SimulationError`
for a failed simulation and :class:`~exuflap.errors.OutputError` for a result that could not be
written (exit 1); KeyboardInterrupt after a Ctrl-C, with nothing half-written left (exit 130).
Every command removes or replaces only its own outputs (:mod:`exuflap.outputs`). Heavy modules
are imported inside the functions, so ``import exuflap`` stays cheap.
"""
from __future__ import annotations

from pathlib import Path

from . import interrupts, outputs
from .config import RunConfig, is_wing_file, load_run, load_wing, read_toml
from .errors import UserError


def overrides_of(overrides: dict | None, kwargs: dict) -> dict:
    """``motion__pitch_deg=10`` (Python keyword) or ``{"motion.pitch_deg": 10}`` -> dotted keys."""
    out = dict(overrides or {})
    out.update({k.replace("__", "."): v for k, v in kwargs.items()})
    return out


# --------------------------------------------------------------------------------------------
# run


def run(config_or_path=None, out_dir=None, *, plots=None, overrides=None, source=None, view=False, **kw):
    """Run one case: ``run("runs/x.toml", "out/x", motion__pitch_deg=10)`` or ``run(RunConfig())``.

    Keyword overrides use ``__`` for the dots of a key (or pass ``overrides={"a.b": v}``);
    values are checked like ``--set``. ``plots``: draw the PNGs (default ``output.plots``).
    ``source``: what to name in error messages (default the run file). The wing model's solver
    defaults are applied where the case leaves those keys out (:func:`exuflap.case.resolve`).
    Returns the :class:`exuflap.results.Result`; with ``out_dir`` the run folder is written.
    ``view``: watch the live run in Exudyn's renderer (needs a display, checked before the run:
    a UserError without one; a rig model, not ``structure.model = "none"``).
    """
    from . import simulate
    from .case import prepare

    ov = overrides_of(overrides, kw)
    if isinstance(config_or_path, RunConfig):
        cfg = config_or_path.with_overrides(ov) if ov else config_or_path
    else:
        cfg = load_run(config_or_path, ov)
        source = source if source is not None else config_or_path
    cfg = prepare(cfg, source)
    live = None
    if view:
        from .viewer import live_view

        live = live_view(cfg)       # UserError before anything runs or is written
    interrupts.reset()
    out = Path(out_dir) if out_dir is not None else None
    # The output folder is checked (and made) before the simulation: a path that cannot be used
    # is a UserError now, not after the run. Folders made here go again if the run fails.
    target = outputs.prepare(out, outputs.RUN, key="--out") if out is not None else None
    try:
        # (view only when asked: simulate.run is the seam that tests replace)
        return simulate.run(cfg, out_dir=out, plots=plots, **({"view": live} if live is not None else {}))
    except BaseException:
        if target is not None:
            target.undo()
        raise


# --------------------------------------------------------------------------------------------
# sweep


def sweep(sweep_file_or_cfg_table, out_dir=None, jobs=1, scheduler=None, *, overrides=None, plots=None,
          quiet=True, runner=None) -> dict:
    """``sweep("runs/x.toml", "out/x", jobs=2)`` or ``sweep((cfg, {"motion.pitch_deg": [0, 20]}), out)``.

    Returns ``{"out_dir", "csv", "records", "failed"}``; ``records`` hold per case its hash
    (folder name), status (``ok`` or ``failed``; ``pending`` in sweep.csv after an interrupt),
    ``reused`` (True when a complete folder of an earlier run was taken), error, overrides and
    means.
    ``runner``: ``"module:function"`` run per case (default :func:`exuflap.simulate.run`).
    """
    from . import sweeps

    interrupts.reset()
    if isinstance(sweep_file_or_cfg_table, tuple):
        base, table = sweep_file_or_cfg_table
        if not isinstance(base, RunConfig):
            raise UserError("expected (RunConfig, sweep table)", key="sweep")
        if overrides:
            base = base.with_overrides(overrides)
        mode, flat = sweeps.parse_sweep_table(table, None)
        cases = sweeps.cases_of(base, mode, flat, None, Path.cwd())
        stem = "sweep"
    else:
        path = Path(sweep_file_or_cfg_table)
        base, mode, flat, cases = sweeps.load_sweep(path, overrides)
        stem = path.stem
    if out_dir is None:
        out_dir = Path.cwd() / "out" / stem
    return sweeps.run_sweep(base, mode, flat, cases, out_dir, jobs=jobs, scheduler=scheduler, plots=plots,
                            quiet=quiet, runner=runner or sweeps.DEFAULT_RUNNER)


# --------------------------------------------------------------------------------------------
# info


def jsonable(x):
    """Plain Python numbers, lists and dicts of ``x`` (numpy scalars and arrays converted)."""
    import numpy as np

    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple, np.ndarray)):
        return [jsonable(v) for v in x]
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    return x


def info(path=None, overrides=None, **kw) -> dict:
    """Derived data of a wing or run file: planform, mass, clamped-wing frequencies, mechanism.

    The frequencies are those of ``structure.model``; for a model without elastic modes
    (``rigid``, ``none``) those of the built-in default structure model.
    """
    from .config import StructureConfig
    from .rig.crank_rocker import CrankRocker
    from .rig.wings import model_class

    ov = overrides_of(overrides, kw)
    if path is not None and is_wing_file(read_toml(path)):
        cfg = RunConfig(wing=load_wing(path))
        cfg = cfg.with_overrides(ov) if ov else cfg
        source = "wing file"
    else:
        cfg = load_run(path, ov)
        source = "run file" if path is not None else "built-in default case"
    w = cfg.wing
    out = {"source": source, "file": str(path) if path is not None else None, "wing": w.name,
           "planform": w.planform.kind, "half_span_m": w.half_span_m, "chord_m": w.chord_m,
           "area_m2": w.area_m2, "aspect_ratio": w.aspect_ratio, "mean_chord_m": w.mean_chord_m,
           "mass_kg": None, "frequencies_hz": [], "link_lengths_m": None, "flap_harmonics_deg": None,
           "notes": []}
    from .case import check_wing_model
    from .threads import one_blas_thread

    src = path if path is not None else "--set"
    model, freqs = cfg.structure.model, []
    candidates = dict.fromkeys([m for m in (model, StructureConfig().model) if m != "none"])
    with one_blas_thread():
        for name in candidates:
            try:
                # the model's own checks and its memory estimate against this machine's memory
                check_wing_model(cfg if name == cfg.structure.model
                                 else cfg.with_overrides({"structure.model": name}), src)
            except UserError as exc:      # e.g. a planform the plate mesh cannot take, a mesh too large
                out["notes"].append(f"no clamped-wing frequencies of '{name}': {exc}")
                continue
            freqs = model_class(name).clamped_frequencies(cfg, 6)
            if freqs:
                model = name
                break
    if model == "none":
        model = StructureConfig().model
    out["mass_kg"] = float(model_class(model).wing_mass_kg(cfg))
    out["frequencies_hz"] = sorted(({"mode": str(f["mode"]), "hz": float(f["hz"])} for f in freqs),
                                   key=lambda f: f["hz"])
    out["frequencies_model"] = model if freqs else None
    # the solver keys the case's wing model sets where a run leaves them out (exuflap.case.resolve)
    out["solver_defaults"] = ({} if cfg.structure.model == "none"
                              else dict(model_class(cfg.structure.model).solver_defaults))
    if cfg.motion.flap_fourier_deg is not None:
        # a prescribed series: no mechanism; its own harmonics
        import numpy as np

        from .aero_config import flap_series

        c = cfg.motion.flap_fourier_deg
        beta = np.degrees(flap_series(cfg).phase_samples(4096))
        out["flap_harmonics_deg"] = {"mean_deg": c[0], "amplitude_deg": [float(np.hypot(a, b)) for a, b in
                                                                         zip(c[1::2], c[2::2])],
                                     "min_deg": float(beta.min()), "max_deg": float(beta.max())}
        return out
    cr = CrankRocker.from_config(cfg)  # UserError if no crank-rocker exists for these inputs
    mech = jsonable(cr.link_lengths())
    out["mechanism"] = mech
    out["link_lengths_m"] = {k: v for k, v in mech.items() if k.endswith("_m") and isinstance(v, float)}
    out["flap_harmonics_deg"] = jsonable(cr.harmonics())
    return out


# --------------------------------------------------------------------------------------------
# identify, compare, plot


def identify(static_csv, wing, write=None, *, fit=None, options=None) -> dict:
    """``exuflap identify STATIC_CSV --wing WING [--write OUT]``: fit the wing's aerodynamic
    parameters to static CL/CD data (paper Sec. 2.4); returns what the command prints
    (:func:`exuflap.identification.identify_file`). Bad files raise
    :class:`~exuflap.errors.UserError` naming the file and key."""
    from .identification import DEFAULT_FIT, StaticDataError, identify_file

    try:
        return identify_file(static_csv, wing, write_to=write, fit=DEFAULT_FIT if fit is None else fit,
                             options=options)
    except StaticDataError as exc:
        raise UserError(exc.message, file=exc.file, key=exc.key) from None


def compare(run_dir, measured_csv, out=None, *, n_phase=256, plot=True) -> dict:
    """``exuflap compare RUN_DIR MEASURED_CSV [--out FILE]``: a run against measured load-cell
    time series; writes ``compare.json`` (and ``compare.png``) and returns the report
    (:func:`exuflap.comparison.compare_run`)."""
    from .comparison import compare_run

    return compare_run(run_dir, measured_csv, out, n_phase=n_phase, plot=plot)


def plot(path) -> list:
    """``exuflap plot DIR``: redraw the plots of a run folder or a sweep folder from its files;
    returns the PNG paths. The files are checked first (a damaged folder is a UserError) and the
    PNGs are staged, so a failure leaves no PNG behind and the old ones as they were."""
    path = Path(path)
    if not path.is_dir():
        raise UserError("no such folder" if not path.exists() else "not a folder", file=path)
    if (path / "sweep.csv").is_file():
        from .plots import plot_sweep
        from .sweeps import read_sweep_csv

        rows, keys = read_sweep_csv(path / "sweep.csv", strict=True)
        with outputs.replacing(path, outputs.SWEEP_PLOT, key="DIR") as st:
            plot_sweep(rows, keys, st.dir)
        return [path / "sweep.png"]
    if (path / "summary.json").is_file() or (path / "timeseries.csv").is_file():
        from .results import Result

        res = Result.read(path)
        with outputs.replacing(path, outputs.RUN_PLOTS, key="DIR") as st:
            names = [Path(p).name for p in res.plot(st.dir)]
        return [path / n for n in names]
    raise UserError("neither a run folder (summary.json) nor a sweep folder (sweep.csv)", file=path)


# --------------------------------------------------------------------------------------------
# animate, view


def animate(run_dir, *, case=None, format="auto", fps=None, cycle=None, progress=None) -> dict:  # noqa: A002
    """``exuflap animate RUN_DIR [--case CASE] [--format auto|mp4|gif] [--fps N] [--cycle K]``:
    an animation of flap cycle ``cycle`` (default the last full one) of a run from its stored
    states, written into the run folder as ``animation.mp4`` (with the optional encoder) or
    ``animation.gif`` (:mod:`exuflap.animation`). ``run_dir`` may be a sweep folder with
    ``case`` one of its ``sweep.csv`` cases. ``progress``: callable given the frames done.
    Returns ``{"path", "format", "frames", "fps", "cycle", "size_px"}``."""
    from .animation import render, resolve_format
    from .folders import run_folder
    from .states import read_states

    folder = run_folder(run_dir, case)
    fmt = resolve_format(format)
    states = read_states(folder)
    out = folder / f"animation.{fmt}"
    info = {}
    # one animation per run folder: the set is both formats, so a GIF left from an earlier call
    # goes when an MP4 replaces it (exuflap.outputs.ANIMATE)
    with outputs.replacing(folder, outputs.ANIMATE, key="RUN_DIR") as st:
        info.update(render(states, st.path(out.name), fmt=fmt, fps=fps, cycle=cycle, progress=progress,
                           source=folder))
    info["path"] = out
    return info


def view(run_dir, *, case=None):
    """``exuflap view RUN_DIR [--case CASE]``: replay a stored run in Exudyn's SolutionViewer
    from its ``solution.sol`` (written with ``output.solution = true``). Needs a display: a
    UserError (exit 2) says what to do without one (:mod:`exuflap.viewer`)."""
    from .viewer import replay

    replay(run_dir, case=case)


def versions() -> dict:
    """What exuflap runs on (the CLI's ``--version``): exuflap, Python, numpy, scipy, exudyn and
    the compiled Exudyn module it selects (exuflap.rig.exudyn_module), and numba where installed
    (``aero.kernel = "compiled"``; None otherwise), as summary.json records them."""
    from . import rig  # noqa: F401  (selects and imports Exudyn's compiled module)
    from .results import versions as _versions
    from .version import __version__

    return {"exuflap": __version__, **_versions()}


def version_text() -> str:
    """One line of :func:`versions`."""
    v = versions()
    numba = f", numba {v['numba']}" if v.get("numba") else ""
    return (f"exuflap {v['exuflap']} (exudyn {v['exudyn']} {v['exudyn_module']}, numpy {v['numpy']}, "
            f"scipy {v['scipy']}{numba}, Python {v['python']})")
