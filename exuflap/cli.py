"""The ``exuflap`` command line (interface.md): parses the arguments, calls :mod:`exuflap.api`
(the Python API of the same names) and prints. Nothing imports this module but ``__main__``
and the console script.

Exit codes: 0 ok; 2 user error (one line ``exuflap: error: <message>`` on stderr naming the
file, the key and what is allowed, or an output path and the operating system's reason; no
traceback); 1 failed simulation (the message names the simulated time and the likely cause) or
a result that could not be written (a full disk: the path and the reason); 130 interrupted
(Ctrl-C). No partial results are left in any case.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from . import api, interrupts
from .config import all_keys, load_run, parse_set_options
from .errors import OutputError, SimulationError, UserError

PROG = "exuflap"


class _Parser(argparse.ArgumentParser):
    """argparse that raises UserError (one line, exit 2) instead of printing usage and exiting."""

    def error(self, message):
        raise UserError(f"{message} (see '{self.prog} --help')")


class _Version(argparse.Action):
    """``--version``: exuflap's version and what it runs on, Exudyn's compiled module included
    (imported only when asked: the other commands' start-up stays as it was)."""

    def __init__(self, option_strings, dest, **kw):
        super().__init__(option_strings, dest, nargs=0, help="print the versions exuflap runs on and exit")

    def __call__(self, parser, namespace, values, option_string=None):
        print(api.version_text())
        parser.exit()


def _one_line(text) -> str:
    return " ".join(str(text).split())


def _default_out(file, stem_default="default") -> Path:
    return Path.cwd() / "out" / (Path(file).stem if file else stem_default)


# --------------------------------------------------------------------------------------------
# Command line


_EPILOGS = {
    "run": "example:\n  exuflap run runs/case.toml --set motion.pitch_deg=10 --set aero.model=mst --out out/p10\n"
           "  exuflap run            # the built-in default case, into out/default",
    "sweep": "example:\n  exuflap sweep runs/example-sweep.toml --jobs 2\n"
             "  exuflap sweep runs/example-sweep.toml --scheduler tcp://127.0.0.1:8786",
    "info": "example:\n  exuflap info wings/rect-ar558.toml --json\n  exuflap info --set structure.model=ancf   # the default case's wing as another model\n  exuflap info runs/paper-rect.toml --set wing.chord_m=0.2",
    "identify": "example:\n  exuflap identify static.csv --wing wings/rect-ar558.toml --write wings/fitted.toml",
    "plot": "example:\n  exuflap plot out/default",
    "compare": "example:\n  exuflap compare out/default measured.csv --out out/default/compare.json\n"
               "  (measured.csv header e.g. time_s,loadcell_vertical_gf,loadcell_horizontal_gf)",
    "animate": "example:\n  exuflap run && exuflap animate out/default      # -> out/default/animation.mp4 (or .gif)\n"
               "  exuflap animate out/default --format gif --fps 20 --cycle 2\n"
               "  exuflap animate out/paper-pitch-sweep --case 0123456789ab   # a case of a sweep",
    "view": "example:\n  exuflap run --set output.solution=true && exuflap view out/default\n"
            "  (needs a display; without one use 'exuflap animate')",
}


def _parser() -> argparse.ArgumentParser:
    fmt = argparse.RawDescriptionHelpFormatter
    p = _Parser(prog=PROG, description="Loads of a flexible flapping wing on its wind-tunnel rig "
                "(MST / MST-Stall strips + Exudyn).", formatter_class=fmt,
                epilog="example:\n  exuflap run --set structure.model=none --set solver.cycles=2\n"
                       "every key of a run file can be set with --set KEY=VALUE; "
                       f"{len(all_keys())} keys, e.g. flow.speed_m_s, motion.pitch_deg, aero.model")
    p.add_argument("--version", action=_Version)
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    def add(name, help_):
        return sub.add_parser(name, help=help_, description=help_, epilog=_EPILOGS[name], formatter_class=fmt)

    def sets(q):
        q.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                       help="override one key, e.g. --set flow.speed_m_s=8 (repeatable)")

    q = add("run", "run one case (no file: the built-in default case)")
    q.add_argument("run_file", nargs="?", metavar="RUN_FILE")
    sets(q)
    q.add_argument("--out", metavar="DIR", help="output folder (default out/<run-file stem or 'default'>)")
    q.add_argument("--no-plots", action="store_true", help="do not draw PNG plots")
    q.add_argument("--view", action="store_true", help="watch the live run in Exudyn's renderer (needs a display)")

    q = add("sweep", "run many cases from a run file with a [sweep] table")
    q.add_argument("sweep_file", metavar="SWEEP_FILE")
    sets(q)
    q.add_argument("--jobs", type=int, default=1, metavar="N", help="local worker processes (default 1)")
    q.add_argument("--scheduler", metavar="ADDRESS", help="run on a Dask distributed cluster instead")
    q.add_argument("--out", metavar="DIR", help="output folder (default out/<sweep-file stem>)")
    q.add_argument("--no-plots", action="store_true", help="no per-case plots (the sweep plot is drawn)")
    q.add_argument("--quiet", action="store_true", help="no progress bar")

    q = add("info", "derived data of a wing or run file: area, AR, mass, frequencies, mechanism")
    q.add_argument("file", metavar="WING_OR_RUN_FILE", nargs="?", default=None,
                   help="no file: the built-in default case (as 'exuflap run' and exuflap.info())")
    sets(q)
    q.add_argument("--json", action="store_true", help="one JSON object instead of a table")

    q = add("identify", "fit a wing's aerodynamic parameters to static CL/CD data")
    q.add_argument("static_csv", metavar="STATIC_CSV")
    q.add_argument("--wing", required=True, metavar="WING_FILE")
    q.add_argument("--write", metavar="OUT_WING_FILE", help="write the fitted wing file here")

    q = add("plot", "redraw a run's or a sweep's plots from its files")
    q.add_argument("dir", metavar="DIR")

    q = add("compare", "compare a run with measured load-cell time series")
    q.add_argument("run_dir", metavar="RUN_DIR")
    q.add_argument("measured_csv", metavar="MEASURED_CSV")
    q.add_argument("--out", metavar="FILE", help="compare.json path (default RUN_DIR/compare.json)")

    q = add("animate", "an animation (MP4 or GIF) of a run's flap cycle into its folder, no display needed")
    q.add_argument("run_dir", metavar="RUN_DIR", help="a run folder, or a sweep folder with --case")
    q.add_argument("--case", metavar="CASE", help="a case of a sweep folder (a value of sweep.csv's case column)")
    q.add_argument("--format", default="auto", metavar="FORMAT",
                   help="auto (MP4 if an encoder is installed, else GIF), mp4 or gif")
    q.add_argument("--fps", type=float, metavar="N",
                   help="frames per second (a cycle plays in 2 s; default: one frame per output step)")
    q.add_argument("--cycle", type=int, metavar="K", help="flap cycle to show, 1-based (default: the last full one)")
    q.add_argument("--quiet", action="store_true", help="no progress bar")

    q = add("view", "replay a stored run in Exudyn's SolutionViewer (needs a display and output.solution = true)")
    q.add_argument("run_dir", metavar="RUN_DIR", help="a run folder, or a sweep folder with --case")
    q.add_argument("--case", metavar="CASE", help="a case of a sweep folder (a value of sweep.csv's case column)")
    return p


def _cmd_run(a):
    cfg = load_run(a.run_file, parse_set_options(a.sets))
    out = Path(a.out) if a.out else _default_out(a.run_file)
    plots = False if a.no_plots else cfg.output.plots
    res = api.run(cfg, out, plots=plots, source=a.run_file or ("--set" if a.sets else None), view=a.view)
    m = res.summary()["mean"] if res is not None else {}
    shown = [k for k in ("lift_N", "thrust_N", "CL", "CT", "loadcell_vertical_N", "loadcell_horizontal_N") if k in m]
    print(f"wrote {out}")
    for k in shown:
        print(f"  mean {k:<22} {m[k]: .6g}")
    return 0


def _cmd_sweep(a):
    if a.jobs < 1:
        raise UserError(f"must be a whole number >= 1, got {a.jobs}", key="--jobs")
    out = Path(a.out) if a.out else _default_out(a.sweep_file)
    res = api.sweep(a.sweep_file, out, jobs=a.jobs, scheduler=a.scheduler, overrides=parse_set_options(a.sets),
                    plots=False if a.no_plots else None, quiet=a.quiet)
    counts = {}
    for r in res["records"]:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    reused = sum(1 for r in res["records"] if r.get("reused"))
    print(f"wrote {res['csv']} ({len(res['records'])} cases: "
          + ", ".join(f"{n} {s}" for s, n in counts.items())
          + (f"; {reused} of them from complete folders of an earlier run" if reused else "") + ")")
    if res["failed"]:
        for r in res["records"]:
            if r["status"] == "failed":
                print(f"exuflap: case {r['case']} failed: {_one_line(r['error'])}", file=sys.stderr)
        return 1
    return 0


def _cmd_info(a):
    d = api.info(a.file, parse_set_options(a.sets))
    if a.json:
        print(json.dumps(api.jsonable(d), indent=1))
        return 0
    print(f"{d['source']}: {d['file'] or '-'}   wing '{d['wing']}'")
    print(f"  planform         {d['planform']}: half span {d['half_span_m']:.4g} m, root chord {d['chord_m']:.4g} m")
    print(f"  area (2 wings)   {d['area_m2']:.5g} m^2    mean chord {d['mean_chord_m']:.4g} m")
    print(f"  aspect ratio     {d['aspect_ratio']:.4g}")
    print(f"  mass (one wing)  {d['mass_kg']:.4g} kg" if d["mass_kg"] is not None else "  mass             n/a")
    if d["frequencies_hz"]:
        print(f"  clamped-wing natural frequencies ({d.get('frequencies_model', '')}):")
        for f in d["frequencies_hz"]:
            print(f"    {f['mode']:<14} {f['hz']:10.3f} Hz")
    if d.get("solver_defaults"):
        print("  wing model's solver defaults (where a run leaves them out): "
              + ", ".join(f"solver.{k} = {v!r}" for k, v in d["solver_defaults"].items()))
    if d["link_lengths_m"]:
        print("  crank-rocker link lengths:")
        for k, v in d["link_lengths_m"].items():
            print(f"    {k:<14} {v * 1000:10.3f} mm")
    h = d["flap_harmonics_deg"]
    if h:
        amps = ", ".join(f"{x:.3f}" for x in h.get("amplitude_deg", []))
        print(f"  flap waveform    mean {h.get('mean_deg', float('nan')):.3f} deg, harmonic amplitudes [{amps}] deg, "
              f"range {h.get('min_deg', float('nan')):.2f} .. {h.get('max_deg', float('nan')):.2f} deg")
    for n in d["notes"]:
        print(f"  note: {n}")
    return 0


def _cmd_identify(a):
    d = api.identify(a.static_csv, a.wing, write=a.write)   # bad files: UserError naming file and key
    print(json.dumps(api.jsonable(d), indent=1))
    return 0


def _cmd_plot(a):
    for p in api.plot(a.dir):
        print(f"wrote {p}")
    return 0


def _cmd_compare(a):
    r = api.compare(a.run_dir, a.measured_csv, a.out)
    al = r["alignment"]
    print(f"aligned by {al['method']}: measured lags the run by {al['measured_lag_s']:.5f} s "
          f"({al['measured_lag_cycles']:.4f} cycle)")
    print(f"  {'force':<11}{'mean run':>11}{'mean meas':>11}{'mean err':>11}{'ampl err':>11}{'RMS diff':>11}  [N]")
    for d in ("vertical", "horizontal"):
        m = r[d]
        print(f"  {d:<11}{m['mean_run_N']:11.4g}{m['mean_measured_N']:11.4g}{m['mean_error_N']:11.4g}"
              f"{m['amplitude_error_N']:11.4g}{m['rms_difference_N']:11.4g}")
    print(f"wrote {a.out or Path(a.run_dir) / 'compare.json'}")
    return 0


def _cmd_animate(a):
    from tqdm import tqdm

    quiet = a.quiet or not (hasattr(sys.stderr, "isatty") and sys.stderr.isatty())
    with tqdm(desc="frames", unit="frame", file=sys.stderr, disable=quiet) as bar:
        info = api.animate(a.run_dir, case=a.case, format=a.format, fps=a.fps, cycle=a.cycle, progress=bar.update)
    print(f"wrote {info['path']} ({info['frames']} frames of flap cycle {info['cycle']}, {info['fps']:g} fps)")
    return 0


def _cmd_view(a):
    api.view(a.run_dir, case=a.case)
    return 0


_COMMANDS = {"run": _cmd_run, "sweep": _cmd_sweep, "info": _cmd_info, "identify": _cmd_identify,
             "plot": _cmd_plot, "compare": _cmd_compare, "animate": _cmd_animate, "view": _cmd_view}


def _exit_interrupted():
    """End the program with exit code 130 now. A KeyboardInterrupt that passed through Python
    code run by a C extension (PyRun_String, e.g. during a module's import) leaves CPython's
    "unhandled KeyboardInterrupt" mark set, and CPython then ends the process by SIGINT at exit
    (status -2) although the interrupt was handled here; the shell must see 130."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(130)


def main(argv=None) -> int:
    """Entry point of the ``exuflap`` console script and ``python -m exuflap``."""
    parser = _parser()
    try:
        args = parser.parse_args(argv)
        with interrupts.handled():
            return _COMMANDS[args.command](args)
    except UserError as exc:
        print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except SimulationError as exc:
        print(f"{PROG}: simulation failed: {_one_line(exc)}", file=sys.stderr)
        return 1
    except OutputError as exc:
        print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
        return 1
    except BrokenPipeError:
        # Output piped into e.g. `head`, which closed early: not an error of ours.
        try:
            sys.stdout = open(os.devnull, "w")
        except OSError:  # pragma: no cover
            pass
        return 0
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        if argv is None:
            _exit_interrupted()
        return 130
    except SystemExit as exc:  # --help / --version from argparse
        return int(exc.code or 0) if not isinstance(exc.code, str) else 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
