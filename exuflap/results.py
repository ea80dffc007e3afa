"""Result of one case: in-memory columns, ``timeseries.csv`` / ``summary.json`` (interface.md).

A run folder holds ``timeseries.csv`` (one row per output step, every ``output.every``-th
simulation step, floats written with ``repr`` so a rerun is bit-identical and the file reads
back to the same doubles), ``summary.json`` (versions, the fully resolved config, the
aerodynamic options of mst-spec section 0, mean/min/max over the evaluated cycles, timing), the
PNG plots, the stored states ``states.npz`` (``output.states``, :mod:`exuflap.states`) and
Exudyn's solution file ``solution.sol`` (``output.solution``): the run's set of owned outputs
(:data:`exuflap.outputs.RUN`). :meth:`Result.write` stages the set beside its target and publishes
it with ``summary.json`` (the completeness marker) last, replacing only those names: a crash
never leaves half a run behind, and nothing else in the folder is touched. :meth:`Result.read`
trusts a folder only when the set is complete and its files agree with each other (a truncated
or damaged ``timeseries.csv`` is a UserError).
"""
from __future__ import annotations

import csv
import hashlib
import json
import math
import os
import platform
import sys
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path

import numpy as np

from . import outputs
from .config import RunConfig, from_dict, to_dict
from .errors import UserError
from .version import __version__

TIMESERIES = "timeseries.csv"
SUMMARY = "summary.json"
SOLUTION = "solution.sol"          # Exudyn's binary solution file (output.solution), for 'exuflap view'


# --------------------------------------------------------------------------------------------
# Identity of a case


def canonical_json(d) -> str:
    """Canonical JSON (sorted keys, no whitespace, repr floats): the same config -> same text."""
    return json.dumps(d, sort_keys=True, separators=(",", ":"), allow_nan=False)


def config_hash(cfg: RunConfig, n: int = 12) -> str:
    """Short sha256 of the resolved config's canonical JSON; names sweep case folders."""
    return hashlib.sha256(canonical_json(to_dict(cfg)).encode()).hexdigest()[:n]


def versions() -> dict:
    """Versions that produced a result (read from package metadata: no heavy imports)."""
    out = {"python": platform.python_version(), "numpy": np.__version__}
    for pkg in ("exudyn", "scipy"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:  # pragma: no cover - exudyn is a dependency
            out[pkg] = None
    # which compiled Exudyn module ran (exuflap.rig.exudyn_module): read off the imported
    # module, never importing it here; None where the process never imported Exudyn
    exu = sys.modules.get("exudyn")
    out["exudyn_module"] = getattr(exu, "_compiledModuleName", None) if exu is not None else None
    # numba, which aero.kernel = "compiled" runs on (the optional extra 'fast'); None: not installed
    try:
        out["numba"] = metadata.version("numba")
    except metadata.PackageNotFoundError:
        out["numba"] = None
    return out


def plot_title(cfg: RunConfig) -> str:
    """The cycle figure's title of a run."""
    return (f"{cfg.aero.model}, U = {cfg.flow.speed_m_s:g} m/s, f = {cfg.motion.frequency_hz:g} Hz, "
            f"pitch = {cfg.motion.pitch_deg:g} deg")


# --------------------------------------------------------------------------------------------
# Statistics over the evaluated cycles


def cycle_stats(time_s, values, period_s, evaluate_cycles):
    """Mean, min and max of ``values`` over the last ``evaluate_cycles`` full cycles.

    The window is ``[t_end - evaluate_cycles * period_s, t_end]`` (clipped to the data). The
    mean is the time average (trapezoidal rule, the value at the window start interpolated
    linearly): for uniform steps covering whole periods this equals the rectangle rule over
    one period, which is exact for every harmonic below the Nyquist frequency, so the mean of a
    periodic signal does not depend on where the window starts. Min and max are taken over the
    samples inside the window. Returns ``(mean, min, max)`` as floats (NaN when no samples).
    """
    t = np.asarray(time_s, dtype=float)
    v = np.asarray(values, dtype=float)
    if t.size == 0:
        return math.nan, math.nan, math.nan
    if t.size == 1:
        x = float(v[0])
        return x, x, x
    t_end = t[-1]
    t0 = max(t_end - evaluate_cycles * period_s, t[0])
    # Tolerance on the window start: a sample that is there up to rounding belongs to it.
    tol = 1e-9 * max(period_s, abs(t_end))
    inside = t >= t0 - tol
    ti, vi = t[inside], v[inside]
    if ti[0] > t0 + tol:  # window starts between two samples: add the interpolated value there
        j = np.searchsorted(t, t0)
        v0 = v[j - 1] + (v[j] - v[j - 1]) * (t0 - t[j - 1]) / (t[j] - t[j - 1])
        ti, vi = np.concatenate(([t0], ti)), np.concatenate(([v0], vi))
    vmin, vmax = float(np.min(v[inside])), float(np.max(v[inside]))
    if ti.size == 1 or ti[-1] <= ti[0]:
        return float(vi[0]), vmin, vmax
    mean = float(np.sum(0.5 * (vi[1:] + vi[:-1]) * np.diff(ti)) / (ti[-1] - ti[0]))
    return mean, vmin, vmax


def _numeric(a) -> bool:
    a = np.asarray(a)
    return a.ndim == 1 and (np.issubdtype(a.dtype, np.number) or a.dtype == bool)


# --------------------------------------------------------------------------------------------
# CSV with exact floats


def _fmt(x) -> str:
    # repr of a Python float is the shortest string that reads back to the same double, and
    # the same on every platform: reruns give byte-identical files.
    if isinstance(x, (bool, np.bool_)):
        return "1" if x else "0"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if isinstance(x, (float, np.floating)):
        return repr(float(x))
    return str(x)


def write_csv(path, columns: dict):
    names = list(columns)
    arrays = [np.asarray(columns[n]) for n in names]
    n = {a.shape[0] for a in arrays}
    if len(n) > 1:
        raise ValueError(f"columns of unequal length: {dict(zip(names, (a.shape[0] for a in arrays)))}")
    lists = [a.tolist() for a in arrays]  # Python scalars: fast repr
    with open(path, "w", newline="") as fh:
        fh.write(",".join(names) + "\n")
        for row in zip(*lists):
            fh.write(",".join(map(_fmt, row)) + "\n")


def read_csv_rows(path) -> list:
    """The rows of a CSV file as lists of strings (a UTF-8 BOM tolerated); a file that cannot be
    read or decoded is a UserError naming it and the reason."""
    try:
        with open(path, newline="", encoding="utf-8-sig") as fh:
            return list(csv.reader(fh))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise UserError(f"cannot read: {getattr(exc, 'strerror', None) or exc}", file=path) from None


def read_csv(path) -> dict:
    """``timeseries.csv`` -> dict of float arrays (strings kept where a column is not numeric).
    A row with another number of fields than the header is a UserError naming the line (a file
    cut short mid-line, or damaged)."""
    path = Path(path)
    rows = read_csv_rows(path)
    if not rows or not rows[0]:
        raise UserError("empty CSV file", file=path)
    names, body = rows[0], rows[1:]
    if len(set(names)) != len(names):
        raise UserError("a column name appears twice in the header (a damaged file)", file=path)
    for i, r in enumerate(body):
        if len(r) != len(names):
            raise UserError(f"line {i + 2}: {len(r)} fields, the header has {len(names)} "
                            "(a truncated or damaged file)", file=path)
    out = {}
    for j, name in enumerate(names):
        col = [r[j] for r in body]
        try:
            out[name] = np.array([float(x) for x in col], dtype=float)
        except ValueError:
            out[name] = np.array(col, dtype=object)
    return out


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _json_clean(x):
    """JSON has no NaN/inf: write them as null."""
    if isinstance(x, dict):
        return {k: _json_clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_clean(v) for v in x]
    if isinstance(x, (np.floating, float)):
        x = float(x)
        return x if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def write_json(path, d):
    with open(path, "w") as fh:
        json.dump(_json_clean(d), fh, indent=1, allow_nan=False)
        fh.write("\n")


# --------------------------------------------------------------------------------------------
# Result


@dataclass
class Result:
    """One simulated case.

    ``columns``: equal-length 1-D arrays keyed by interface.md names (``time_s`` first).
    ``options``: the aerodynamic choices of mst-spec section 0. ``timing``: ``wall_s``,
    ``simulated_s``, ``steps``. ``output_only``: True when ``columns`` already are the output
    rows (every ``output.every``-th step, e.g. after :meth:`read`), so they are not thinned again.
    ``states``: the stored states (:mod:`exuflap.states`, already one record per output step) or
    None; ``files``: finished files to move into the run folder by name (``solution.sol``).
    """

    config: RunConfig
    columns: dict
    options: dict = field(default_factory=dict)
    timing: dict = field(default_factory=dict)
    output_only: bool = False
    states: dict | None = None
    files: dict = field(default_factory=dict)

    def output_columns(self) -> dict:
        """The rows written to ``timeseries.csv``: every ``config.output.every``-th step."""
        every = 1 if self.output_only else self.config.output.every
        return {k: np.asarray(v)[::every] for k, v in self.columns.items()}

    def stats(self) -> dict:
        """``{"mean": {...}, "min": {...}, "max": {...}}`` over the evaluated cycles, for every
        numeric output column (computed from the written rows, so that the summary describes
        exactly what ``timeseries.csv`` holds)."""
        cols = self.output_columns()
        if "time_s" not in cols:
            raise ValueError("a Result needs a 'time_s' column")
        t = cols["time_s"]
        out = {"mean": {}, "min": {}, "max": {}}
        for name, v in cols.items():
            if not _numeric(v):
                continue
            m, lo, hi = cycle_stats(t, v, self.config.period_s, self.config.solver.evaluate_cycles)
            out["mean"][name], out["min"][name], out["max"][name] = m, lo, hi
        return out

    def summary(self) -> dict:
        """``summary.json`` as interface.md defines it (plus ``config_hash`` and ``versions``)."""
        st = self.stats()
        return {
            "exuflap_version": __version__,
            "versions": versions(),
            "config_hash": config_hash(self.config),
            "config": to_dict(self.config),
            "options": dict(self.options),
            "evaluated": {"cycles": self.config.solver.evaluate_cycles, "period_s": self.config.period_s},
            # the span stations (right wing, from the root) of the station{i}_* columns, i from 1
            "stations_m": list(self.config.output.stations_m or ()),
            "mean": st["mean"],
            "min": st["min"],
            "max": st["max"],
            "timing": {"wall_s": float(self.timing.get("wall_s", math.nan)),
                       "simulated_s": float(self.timing.get("simulated_s", math.nan)),
                       "steps": int(self.timing.get("steps", 0))},
        }

    def write(self, out_dir, plots=True) -> Path:
        """Write the run's files into ``out_dir`` (staged, published marker-last: see
        :mod:`exuflap.outputs`); returns its path. Only the run's own names are replaced."""
        summary = self.summary()
        cols = self.output_columns()
        with outputs.replacing(out_dir, outputs.RUN) as st:
            self.write_into(st, plots=plots, summary=summary, cols=cols)
        return Path(out_dir)

    def write_into(self, st, plots=True, *, summary=None, cols=None):
        """Write the run's files into a staging of :data:`exuflap.outputs.RUN` (the caller
        publishes it): the rows, the stored states, finished files such as Exudyn's solution
        (moved in by name unless already staged there), the plots, the summary."""
        summary = self.summary() if summary is None else summary
        cols = self.output_columns() if cols is None else cols
        write_csv(st.path(TIMESERIES), cols)
        if self.states is not None:
            from .states import STATES, write_states

            write_states(st.path(STATES), self.states)
        for name, src in self.files.items():
            dst = st.path(name)
            if Path(src) != dst:
                os.chmod(src, 0o666 & ~_umask())     # made by mkstemp (0600): a plain file's mode
                os.replace(src, dst)
        if plots:
            Result(self.config, cols, self.options, self.timing, output_only=True).plot(st.dir)
        write_json(st.path(SUMMARY), summary)

    def plot(self, out_dir) -> list:
        """Draw the run's PNGs into ``out_dir`` from its output rows; returns their paths."""
        from .plots import plot_run

        return plot_run(self.output_columns(), out_dir, period_s=self.config.period_s,
                        title=plot_title(self.config), means=self.stats()["mean"],
                        stations_m=list(self.config.output.stations_m or ()))

    @classmethod
    def read(cls, out_dir) -> "Result":
        """A run folder back into a Result (columns = the written rows). UserError for a folder
        that is not a complete run folder, or whose files are truncated, damaged or disagree."""
        out_dir = Path(out_dir)
        if not out_dir.is_dir():
            raise UserError("no such folder" if not out_dir.exists() else "not a folder", file=out_dir)
        s_path, t_path = out_dir / SUMMARY, out_dir / TIMESERIES

        def load():
            summary = read_summary(s_path)
            cfg = from_dict(RunConfig, summary["config"], source=s_path)
            return summary, cfg, read_csv(t_path)

        try:
            summary, cfg, cols = outputs.read_complete(out_dir, outputs.RUN, load)
        except outputs.Incomplete as exc:
            raise UserError(f"not a run folder (or an incomplete one): {str(exc).split(': ')[-1]}",
                            file=out_dir) from None
        check_run_files(summary, cfg, cols, t_path)
        return cls(config=cfg, columns=cols, options=summary.get("options", {}),
                   timing=summary.get("timing", {}), output_only=True)


def check_run_files(summary: dict, cfg: RunConfig, cols: dict, t_path) -> None:
    """``timeseries.csv`` as ``summary.json`` describes it: the numeric columns of its
    statistics, the row count of its timing (every ``output.every``-th step), increasing time.
    A file cut short or damaged after writing fails here, naming the file and what is wrong."""
    numeric = list((summary.get("mean") or {}).keys())
    for name in ["time_s"] + numeric:
        if name not in cols:
            raise UserError(f"column '{name}' (in summary.json) is missing: a damaged file", file=t_path)
        if cols[name].dtype == object:
            bad = next(i for i, x in enumerate(cols[name]) if not _is_float(x))
            raise UserError(f"line {bad + 2}: column '{name}': not a number: {cols[name][bad]!r} "
                            "(a truncated or damaged file)", file=t_path)
    steps = summary.get("timing", {}).get("steps")
    if isinstance(steps, int) and steps >= 0:
        want = len(range(0, steps + 1, cfg.output.every))
        got = len(cols["time_s"])
        if got != want:
            raise UserError(f"{got} data rows, summary.json says {want} (a truncated or damaged file)", file=t_path)
    t = cols["time_s"]
    if t.size > 1 and not np.all(np.diff(t) > 0):
        bad = int(np.flatnonzero(~(np.diff(t) > 0))[0])
        raise UserError(f"line {bad + 3}: time_s does not increase (a damaged file)", file=t_path)


def _is_float(x) -> bool:
    try:
        float(x)
    except (TypeError, ValueError):
        return False
    return True


def read_summary(path) -> dict:
    path = Path(path)
    try:
        with open(path, encoding="utf-8") as fh:
            d = json.load(fh)
    except OSError as exc:
        raise UserError(f"cannot read: {exc.strerror or exc}", file=path) from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise UserError(f"not valid JSON (a truncated or damaged file): {exc}", file=path) from None
    if not isinstance(d, dict) or "config" not in d:
        raise UserError("not an exuflap summary.json (no 'config')", file=path)
    return d
