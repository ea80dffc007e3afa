"""Sweeps: a run file plus a ``[sweep]`` table of dotted key -> list of values (interface.md).

``sweep.mode = "grid"`` (default) runs the full product of the lists, ``"zip"`` pairs them (equal
lengths required). Nested tables flatten to dotted keys (``[sweep.motion] pitch_deg = [...]`` is
``motion.pitch_deg``). Every case is built and validated before anything runs, so a bad value in
any case is a UserError with nothing written.

Cases run in this process (``jobs=1``), in N local processes (``jobs=N``,
:func:`exuflap.local_pool.run_pool`: forkserver/spawn, one BLAS thread each, workers that stop
with the sweep and end when its process dies), or on an existing Dask distributed cluster
(``scheduler=ADDRESS``, checked by :func:`exuflap.dask_connect.connect` within one deadline).
Each case writes its run folder (the run's owned outputs, :mod:`exuflap.outputs`), named by a
short hash of the resolved config (:func:`exuflap.results.config_hash`); a restarted sweep
reuses the folders that are complete and carry the same hash, and records them as ``ok`` like
the cases it runs (a rerun's ``sweep.csv`` is byte-identical to an uninterrupted run's; the
records say ``reused``). A failed case is recorded with its error and does not stop the others.
A Ctrl-C stops the running cases after their current solver step; ``sweep.csv`` then lists the
finished cases and the others as ``pending`` (exit 130). The sweep owns ``sweep.csv``,
``sweep.png`` and its case folders, nothing else in its output folder. Simulations are
deterministic, so the same case gives a bit-identical ``timeseries.csv`` whatever the jobs.

The Python API and the command are :func:`exuflap.api.sweep` (``exuflap.sweep(...)``).
"""
from __future__ import annotations

import csv
import importlib
import itertools
import math
import sys
from pathlib import Path

from . import interrupts, outputs
from .config import RunConfig, field_type_at, from_dict, load_run, to_dict
from .errors import OutputError, SimulationError, UserError
from .results import SUMMARY, config_hash, read_csv_rows, read_summary

MODES = ("grid", "zip")
STATUSES = ("ok", "failed", "pending")
DEFAULT_RUNNER = "exuflap.simulate:run"
DASK_CONNECT_TIMEOUT_S = 15.0


# --------------------------------------------------------------------------------------------
# Sweep file -> cases


def _flatten(table: dict, source=None, path=(), spelled=None) -> dict:
    """Nested tables -> dotted keys. The same key written twice (``motion.pitch_deg = [...]``
    beside ``"motion.pitch_deg" = [...]``, which TOML keeps apart) is a UserError naming both."""
    out = {}
    spelled = {} if spelled is None else spelled
    for k, v in table.items():
        parts = path + (k,)
        if isinstance(v, dict):
            out.update(_flatten(v, source, parts, spelled))
            continue
        dotted = ".".join(parts)
        written = ".".join(f'"{p}"' if "." in p else p for p in parts)
        if dotted in spelled:
            raise UserError(f"{spelled[dotted]} and {written} name the same key; give it once",
                            file=source, key=f"sweep.{dotted}")
        spelled[dotted] = written
        out[dotted] = v
    return out


def parse_sweep_table(table, source=None):
    """``[sweep]`` table -> ``(mode, {dotted key: list of values})`` with every check made here."""
    if not isinstance(table, dict):
        raise UserError("expected a table of key = [values]", file=source, key="sweep")
    table = dict(table)
    mode = table.pop("mode", "grid")
    if mode not in MODES:
        raise UserError(f"{mode!r} is not allowed; allowed values: 'grid', 'zip'", file=source, key="sweep.mode")
    flat = _flatten(table, source)
    if not flat:
        raise UserError("no swept keys; give e.g. motion.pitch_deg = [0, 10, 20]", file=source, key="sweep")
    for key, values in flat.items():
        # The key must be a settable config value (did-you-mean from the schema).
        tp = field_type_at(RunConfig, key.split("."), f"sweep.{key}", source)
        if hasattr(tp, "__dataclass_fields__"):
            raise UserError("is a table; sweep one of its keys", file=source, key=f"sweep.{key}")
        if not isinstance(values, list):
            raise UserError(f"expected a list of values, got {values!r}", file=source, key=f"sweep.{key}")
        if not values:
            raise UserError("empty list; give at least one value", file=source, key=f"sweep.{key}")
    if mode == "zip":
        lengths = {k: len(v) for k, v in flat.items()}
        if len(set(lengths.values())) > 1:
            text = ", ".join(f"{k}: {n}" for k, n in lengths.items())
            raise UserError(f"mode 'zip' needs lists of equal length, got {text}", file=source, key="sweep")
    return mode, flat


def case_overrides(mode: str, flat: dict) -> list:
    """List of ``{key: value}`` per case, in a fixed order (grid: last key varies fastest)."""
    keys = list(flat)
    combos = zip(*flat.values()) if mode == "zip" else itertools.product(*flat.values())
    return [dict(zip(keys, c)) for c in combos]


def build_case(base: RunConfig, overrides: dict, source, base_dir: Path, label: str) -> RunConfig:
    """One case's config: base + overrides, validated (errors name the file, the key, the case)."""
    src = f"{source} ({label})" if source else label
    return base.with_overrides(overrides, source=src, base_dir=base_dir) if overrides else base


def load_sweep(path, overrides=None):
    """Sweep file -> ``(base config, mode, {key: values}, [(overrides, RunConfig), ...])``."""
    path = Path(path)
    base, table = load_run(path, overrides, allow_sweep=True)
    if table is None:
        raise UserError("no [sweep] table: a sweep file is a run file plus [sweep] key = [values]; "
                        "use 'exuflap run' for one case", file=path, key="sweep")
    mode, flat = parse_sweep_table(table, path)
    return base, mode, flat, cases_of(base, mode, flat, path, path.resolve().parent)


def cases_of(base, mode, flat, source, base_dir):
    """``[(overrides, RunConfig), ...]``: every case built, resolved (the wing model's solver
    defaults, :func:`exuflap.case.resolve`) and pre-flight checked before anything runs."""
    from .case import prepare

    cases = []
    for ov in case_overrides(mode, flat):
        label = "sweep case " + ", ".join(f"{k}={v!r}" for k, v in ov.items())
        cfg = build_case(base, ov, source, base_dir, label)
        cases.append((ov, prepare(cfg, f"{source} ({label})" if source else label)))
    return cases


# --------------------------------------------------------------------------------------------
# Running one case (in any process)


BROKEN_POOL = ("a worker process ended abruptly (a crash in the solver, the memory limit, or a script "
               "that calls exuflap.sweep(jobs > 1) without an 'if __name__ == \"__main__\":' guard); "
               "finished cases are kept: run the sweep again to retry this one")


def _resolve_runner(spec: str):
    mod, _, name = spec.partition(":")
    return getattr(importlib.import_module(mod), name)


def _pending() -> dict:
    return {"status": "pending", "error": "", "mean": {}}


def run_case(cfg_dict: dict, case_dir: str, plots: bool, runner: str = DEFAULT_RUNNER) -> dict:
    """Run one case and write its folder; returns ``{"status", "error", "mean"}`` (picklable).

    A failed simulation (or any other exception inside it) is reported, not raised, so that one
    case never stops a sweep. A stop (Ctrl-C, the sweep stopping its workers) returns
    ``pending`` with nothing written; once stopped, every further case returns ``pending`` at
    once. (Each case's numerics run on one BLAS thread: exuflap.threads.)
    """
    if interrupts.requested():
        return _pending()
    cfg = from_dict(RunConfig, cfg_dict)
    try:
        with interrupts.working():
            result = _resolve_runner(runner)(cfg, out_dir=case_dir, plots=plots)
        # The case folder is published: the case is finished whatever comes now (a worker's
        # SIGINT no longer raises here; the sweep reconciles pending cases with their folders).
        mean = (result.summary()["mean"] if result is not None
                else read_summary(Path(case_dir) / SUMMARY)["mean"])
        return {"status": "ok", "error": "", "mean": mean}
    except KeyboardInterrupt:
        interrupts.request()          # a Ctrl-C that reached Python's own handler stops the sweep too
        return _pending()
    except Exception as exc:  # noqa: BLE001 - recorded with its type so a bug is visible
        if interrupts.requested():
            # what a stop broke on its way (e.g. exudyn turns a KeyboardInterrupt during its import
            # into an ImportError) is not the case's failure
            return _pending()
        text = str(exc) if isinstance(exc, (SimulationError, OutputError, UserError)) else f"{type(exc).__name__}: {exc}"
        return {"status": "failed", "error": text, "mean": {}}


def _cached(case_dir: Path, h: str):
    """Means of a complete case folder with the same config hash, else None (a folder without
    its completeness marker, or of another config, is not trusted: the case runs again)."""
    if not outputs.is_complete(case_dir, outputs.RUN):
        return None
    try:
        s = read_summary(case_dir / SUMMARY)
    except UserError:
        return None
    return s.get("mean", {}) if s.get("config_hash") == h else None


# --------------------------------------------------------------------------------------------
# sweep.csv


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _mean_text(x) -> str:
    # JSON (summary.json) has no NaN: a non-finite mean is empty, whether it comes from a run in
    # this process or from a reused folder's summary (so reruns give the same bytes)
    if x is None:
        return ""
    x = float(x)
    return repr(x) if math.isfinite(x) else ""


def write_sweep_csv(path, keys, records):
    """``case, status, error, <swept keys...>, mean_<column>...`` into ``path`` (a staged file:
    the sweep publishes it through :mod:`exuflap.outputs`)."""
    mean_cols = []
    for r in records:
        for c in r.get("mean") or {}:
            if c not in mean_cols:
                mean_cols.append(c)
    header = ["case", "status", "error"] + list(keys) + [f"mean_{c}" for c in mean_cols]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(header)
        for r in records:
            m = r.get("mean") or {}
            w.writerow([r["case"], r["status"], _one_line(r.get("error", ""))]
                       + [_val(r["overrides"][k]) for k in keys]
                       + [_mean_text(m.get(c)) for c in mean_cols])
    return Path(path)


def read_sweep_csv(path, *, strict=False):
    """``sweep.csv`` -> (rows as dicts, swept keys = the columns between 'error' and the means).

    ``strict``: every row checked (what ``exuflap plot`` draws from): the header, the number of
    fields, the case name, the status word and numeric means; a UserError names the line."""
    path = Path(path)
    table = read_csv_rows(path)
    header = table[0] if table else []
    body = table[1:]
    keys = [h for h in header if h not in ("case", "status", "error") and not h.startswith("mean_")]
    if strict:
        if header[:3] != ["case", "status", "error"]:
            raise UserError("not an exuflap sweep.csv: the header must start with case,status,error", file=path)
        means = [j for j, h in enumerate(header) if h.startswith("mean_")]
        for i, r in enumerate(body, start=2):
            if len(r) != len(header):
                raise UserError(f"line {i}: {len(r)} fields, the header has {len(header)} (a damaged file)",
                                file=path)
            if not outputs.CASE_FOLDER.match(r[0]):
                raise UserError(f"line {i}: {r[0]!r} is not a case name (12 hex digits)", file=path)
            if r[1] not in STATUSES + ("cached",):
                raise UserError(f"line {i}: status {r[1]!r}; allowed: {', '.join(STATUSES)}", file=path)
            for j in means:
                if r[j] != "" and not _is_number(r[j]):
                    raise UserError(f"line {i}: column '{header[j]}': not a number: {r[j]!r}", file=path)
    rows = [dict(zip(header, r)) for r in body]
    return rows, keys


def _is_number(text) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _val(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    return repr(v) if isinstance(v, float) else str(v)


# --------------------------------------------------------------------------------------------
# The sweep


def _progress(total, quiet):
    from tqdm import tqdm

    disable = quiet or not (hasattr(sys.stderr, "isatty") and sys.stderr.isatty())
    return tqdm(total=total, desc="cases", unit="case", file=sys.stderr, disable=disable)


def run_sweep(base, mode, flat, cases, out_dir, *, jobs=1, scheduler=None, plots=None, quiet=False,
              runner=DEFAULT_RUNNER, sweep_plot=True) -> dict:
    """Run validated cases into ``out_dir``; returns ``{"out_dir", "csv", "records", "failed"}``.

    Before anything is written: the Dask scheduler (if any) is checked, the memory of ``jobs``
    cases at once, and the output folder (UserError for a path that cannot be used, or a file
    where a case folder goes). KeyboardInterrupt after a Ctrl-C, with ``sweep.csv`` written."""
    if jobs is None or int(jobs) < 1:
        raise UserError(f"must be a whole number >= 1, got {jobs!r}", key="--jobs")
    jobs = int(jobs)
    out_dir = Path(out_dir)
    keys = list(flat)
    plots = base.output.plots if plots is None else plots
    records, todo = [], []
    for ov, cfg in cases:
        h = config_hash(cfg)
        rec = {"case": h, "overrides": ov, "status": "pending", "error": "", "mean": {}, "reused": False}
        cached = _cached(out_dir / h, h)
        if cached is not None:
            rec.update(status="ok", mean=cached, reused=True)
        else:
            todo.append((rec, cfg, str(out_dir / h)))
        records.append(rec)
    # Two cases with the same resolved config (e.g. a repeated value) run once.
    seen, unique = {}, []
    for rec, cfg, cdir in todo:
        if rec["case"] in seen:
            seen[rec["case"]].append(rec)
        else:
            seen[rec["case"]] = [rec]
            unique.append((rec, cfg, cdir))
    # Checks before anything is written: the scheduler, the memory, the output folder.
    client = _dask_client(scheduler) if scheduler and unique else None
    try:
        workers = min(jobs, len(unique))
        if client is None and workers > 1:
            from .case import check_memory, memory_estimate_bytes

            biggest = max((c for _, c, _ in unique), key=lambda c: memory_estimate_bytes(c) or 0)
            check_memory(biggest, processes=workers)
        target = outputs.prepare(out_dir, outputs.SWEEP, key="--out")
        for _, _, cdir in unique:
            if Path(cdir).exists() and not Path(cdir).is_dir():
                raise UserError(f"{cdir}: is a file where exuflap writes a case folder of this sweep; "
                                "move it away or choose another folder", key="--out")
    except BaseException:
        if client is not None:
            client.close()
        raise
    csv_path = out_dir / "sweep.csv"
    n_failed = 0

    def publish(final=False):
        with outputs.replacing(out_dir, outputs.SWEEP, target=target) as st:
            write_sweep_csv(st.path("sweep.csv"), keys, records)
            if final and sweep_plot and any(r["status"] == "ok" for r in records):
                from .plots import plot_sweep

                rows, k = read_sweep_csv(st.path("sweep.csv"))
                plot_sweep(rows, k, st.dir)

    publish()                     # every case listed from the start (pending until it finishes)
    bar = _progress(len(records), quiet)
    bar.update(len(records) - len(todo))

    def done(h, res):
        nonlocal n_failed
        for r in seen[h]:
            r.update(status=res["status"], error=res["error"], mean=res["mean"])
            n_failed += res["status"] == "failed"
            bar.update(1)
        bar.set_postfix(failed=n_failed)
        publish()                 # kept current as cases finish

    try:
        if client is not None:
            _run_dask(client, unique, plots, runner, done)
        elif workers <= 1:
            for rec, cfg, cdir in unique:
                interrupts.check()
                res = run_case(to_dict(cfg), cdir, plots, runner)
                if res["status"] == "pending":
                    raise KeyboardInterrupt
                done(rec["case"], res)
        else:
            from . import local_pool
            from .plots import warm_up

            local_pool.run_pool([(rec["case"], (to_dict(cfg), cdir, plots, runner)) for rec, cfg, cdir in unique],
                                run_case, workers, done,
                                broken=lambda h: {"status": "failed", "error": BROKEN_POOL, "mean": {}},
                                # once a worker has no case left, start the sweep plot's matplotlib
                                # on that idle core rather than after the last case
                                on_last_round=warm_up if sweep_plot else None)
    except KeyboardInterrupt:
        bar.close()
        with interrupts.held():
            for rec, _, cdir in unique:
                if rec["status"] != "pending":
                    continue
                mean = _cached(Path(cdir), rec["case"])
                if mean is not None:           # finished just as the stop came: it is done
                    for r in seen[rec["case"]]:
                        r.update(status="ok", error="", mean=mean)
                else:                          # what killed workers may have left (no half case)
                    _remove_debris(Path(cdir))
            publish()                          # finished cases and the pending ones
        raise
    finally:
        bar.close()
    publish(final=True)
    return {"out_dir": out_dir, "csv": csv_path, "records": records, "failed": n_failed}


def _remove_debris(case_dir: Path):
    """A pending case's folder: staging of dead processes removed, the folder too if empty."""
    if case_dir.is_dir():
        outputs.remove_dead_staging(case_dir)
        try:
            case_dir.rmdir()
        except OSError:
            pass


def _dask_client(scheduler):
    from .dask_connect import connect

    return connect(scheduler, DASK_CONNECT_TIMEOUT_S)


def _run_dask(client, unique, plots, runner, done):
    from distributed import as_completed

    futs = {}
    try:
        for rec, cfg, cdir in unique:
            # pure=False: every case is its own task even if two dicts were equal
            futs[client.submit(run_case, to_dict(cfg), cdir, plots, runner, pure=False)] = rec
        for f in as_completed(list(futs)):
            try:
                res = f.result()
            except Exception as exc:  # noqa: BLE001 - e.g. KilledWorker: the cluster lost the task's worker
                res = {"status": "failed", "error": f"{type(exc).__name__}: {exc}", "mean": {}}
            if res["status"] != "pending":
                done(futs[f]["case"], res)
    except KeyboardInterrupt:
        client.cancel(list(futs))
        raise
    finally:
        client.close()
