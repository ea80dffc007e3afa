"""Identification of a wing's aerodynamic parameters from static CL/CD data (paper Sec. 2.4).

The paper estimates eta_s, (Cd)c, (Cd)f, alpha0 and the stall limits "by using both the
aerodynamic model and the experimental data measured from steady aerodynamic tests". Here:

* ``steady_polar``: closed-form steady coefficients of the model (mst-spec 6.1), written
  independently of ``strips.evaluate`` (the tests check that the two agree);
* ``fit_static``: least squares on (CL, CD). The stall limits make the objective piecewise
  constant in those angles (it only changes when a data point changes regime), so they are
  searched over the midpoints between the data points' criterion angles (coordinate search,
  repeated until no change), with a bounded smooth least-squares solve
  (``scipy.optimize.least_squares``) of the other parameters for every candidate;
* ``read_static_csv``, ``write_wing_aero``, ``identify_file``: file handling for the CLI
  (``exuflap identify``). Errors are ``StaticDataError`` (a ValueError carrying ``file`` and
  ``key`` so the CLI can turn it into a UserError, exit 2).

Pure numpy/scipy + stdlib tomllib; no exuflap.config (DESIGN.md import direction).
"""
from __future__ import annotations

import csv
import math
import os
import re
import sys
import tempfile
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from .params import AeroOptions, AeroParams
from .strips import _window

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

TWO_PI = 2.0 * math.pi
DEFAULT_FIT = ("eta_s", "cd_cross", "cd_friction", "alpha_stall_max", "alpha_stall_min")
SMOOTH_NAMES = ("eta_s", "cd_friction", "cd_cross", "cd_cross_upper", "cd_cross_lower", "alpha0", "cm_ac")
STALL_NAMES = ("alpha_stall_max", "alpha_stall_min")
_BOUNDS = {"eta_s": (0.0, 1.0), "cd_friction": (0.0, 1.0), "cd_cross": (0.0, 10.0),
           "cd_cross_upper": (0.0, 10.0), "cd_cross_lower": (0.0, 10.0),
           "alpha0": (-0.3, 0.3), "cm_ac": (-1.0, 1.0)}


class StaticDataError(ValueError):
    """Bad static-data or wing file; ``file`` and ``key`` name what is wrong (UserError-ready)."""

    def __init__(self, message, *, file=None, key=None):
        self.file = None if file is None else str(file)
        self.key = key
        self.message = message
        prefix = ": ".join(p for p in (self.file, f"key '{key}'" if key else None) if p)
        super().__init__(f"{prefix}: {message}" if prefix else message)


# --------------------------------------------------------------------------------------------
# Steady polar (mst-spec 6.1)


def _criterion(theta, aspect_ratio, params, options):
    """Attached-flow test angle of a static strip: alpha_eff (MST, Eq. 6) or gamma (Eq. 17)."""
    f = 1.0 / (1.0 + 2.0 / aspect_ratio)
    a0 = params.alpha0
    a_e = f * (theta + a0) - a0
    if options.model == "mst":
        return a_e
    if options.downwash == "w0":
        num = np.sin(theta) - (2.0 * (a0 + theta) / (2.0 + aspect_ratio) if math.isfinite(aspect_ratio) else 0.0)
    else:
        num = a_e
    return np.arctan2(num, np.cos(theta))


def steady_polar(theta_rad, aspect_ratio, params: AeroParams, options: AeroOptions = None, reynolds=None):
    """Steady (CN, CL, CD, regime) of a wing at geometric incidence theta (mst-spec 6.1).

    Static strip: h_dot = theta_dot = 0, theta = theta_bar, so alpha' + theta_bar =
    AR/(2+AR)(theta + alpha0) - alpha0 = alpha_e, V/U = sqrt(cos^2 theta + alpha_e^2),
    V_x = U cos theta, V_n = U sin theta, V_hat = U. CL = CN cos + CFx sin,
    CD = CN sin - CFx cos (Eq. 9-10). ``reynolds`` (U c / nu) is needed for friction 'reynolds'.
    """
    options = options or AeroOptions()
    th = np.asarray(theta_rad, dtype=float)
    ar = float(aspect_ratio)
    if not ar > 0.0:
        raise ValueError(f"steady_polar: aspect_ratio must be > 0, got {aspect_ratio!r}")
    f = 1.0 / (1.0 + 2.0 / ar)
    a0 = params.alpha0
    a_e = f * (th + a0) - a0
    ct, st = np.cos(th), np.sin(th)
    V = np.sqrt(ct * ct + a_e * a_e)                       # V / U
    if options.friction == "constant":
        cdf = params.cd_friction
    else:
        if reynolds is None:
            raise ValueError("steady_polar: friction 'reynolds' needs reynolds = U c / nu")
        cdf = 0.89 / math.log10(max(reynolds, 10.0)) ** 2.58
    c_f = cdf * ct * np.abs(ct)
    if options.model == "mst":
        cn_att = TWO_PI * (a_e + a0) * V
        t_s = params.eta_s * TWO_PI * a_e * a_e * V
        d_c = -TWO_PI * a0 * a_e * V
        crit = a_e
    else:
        if options.downwash == "w0":
            num = st - (2.0 * (a0 + th) / (2.0 + ar) if math.isfinite(ar) else 0.0)
        else:
            num = a_e
        hyp = np.sqrt(ct * ct + num * num)
        cos_g, sin_g = ct / hyp, num / hyp
        crit = np.arctan2(num, ct)
        cn_att = TWO_PI * (a_e + a0) * cos_g * V
        t_s = params.eta_s * TWO_PI * a_e * sin_g * V
        d_c = -TWO_PI * a0 * a_e * cos_g * V
    cfx_att = t_s - d_c - c_f
    lower = st > 0.0
    if options.cross_flow == "swapped":
        lower = ~lower
    cn_sep = np.where(lower, params.cd_cross_lower, params.cd_cross_upper) * st
    blend = options.blend_rad
    w_att = _window(crit, params.alpha_stall_min, params.alpha_stall_max, blend)
    att = _window(crit, params.alpha_stall_min, params.alpha_stall_max, 0.0) > 0.5
    regime = np.where(att, 0, 2).astype(np.int8)
    if options.model == "mst":
        cn = w_att * cn_att + (1.0 - w_att) * cn_sep
        cfx = w_att * cfx_att
    else:
        w_band = _window(crit, params.alpha_dynamic_min, params.alpha_dynamic_max, blend)
        band = _window(crit, params.alpha_dynamic_min, params.alpha_dynamic_max, 0.0) > 0.5
        regime = np.where(~att & band, np.int8(1), regime).astype(np.int8)
        cn_dyn = cn_att + np.copysign(np.abs(t_s), crit)
        cfx_dyn = -d_c - c_f
        w_dyn = (1.0 - w_att) * w_band
        w_sep = (1.0 - w_att) - w_dyn
        cn = w_att * cn_att + w_dyn * cn_dyn + w_sep * cn_sep
        cfx = w_att * cfx_att + w_dyn * cfx_dyn
    cl = cn * ct + cfx * st
    cd = cn * st - cfx * ct
    return cn, cl, cd, regime


# --------------------------------------------------------------------------------------------
# Fit


@dataclass(frozen=True)
class FitResult:
    """Outcome of ``fit_static``.

    params        fitted AeroParams (the not-fitted ones as in ``initial``)
    residual_rms  RMS over all CL and CD residuals
    cl_rms, cd_rms  RMS of each
    n_points      data points used
    fitted        names of the fitted parameters
    success       False if a requested parameter could not be identified (see message)
    message       notes (e.g. no data beyond a stall limit)
    """

    params: AeroParams
    residual_rms: float
    cl_rms: float
    cd_rms: float
    n_points: int
    fitted: tuple
    success: bool
    message: str


def _apply(params, names, x):
    kw = {}
    for name, v in zip(names, x):
        if name == "cd_cross":
            kw["cd_cross_upper"] = float(v)
            kw["cd_cross_lower"] = float(v)
        else:
            kw[name] = float(v)
    return replace(params, alpha_dynamic_max=None, alpha_dynamic_min=None, **kw) if kw else params


def _get(params, name):
    if name == "cd_cross":
        return 0.5 * (params.cd_cross_upper + params.cd_cross_lower)
    return getattr(params, name)


def _candidates(crit_values, lo, hi):
    """Midpoints between consecutive distinct criterion angles in (lo, hi), plus the ends."""
    v = np.unique(crit_values[(crit_values > lo) & (crit_values < hi)])
    if v.size == 0:
        return np.array([])
    mids = 0.5 * (v[1:] + v[:-1])
    step = np.diff(v).min() if v.size > 1 else abs(v[0]) * 0.05 + 1e-3
    ends = [v[-1] + 0.5 * step] if hi > 0 else [v[0] - 0.5 * step]
    return np.concatenate([mids, ends])


def fit_static(alpha_deg, cl, cd, aspect_ratio, initial: AeroParams = None, fit=DEFAULT_FIT,
               options: AeroOptions = None, reynolds=None) -> FitResult:
    """Fit aerodynamic parameters to static CL(alpha), CD(alpha) (paper Sec. 2.4, Eq. 19/21).

    alpha_deg, cl, cd   1-D arrays of equal length (geometric incidence in degrees)
    aspect_ratio        of the whole wing
    initial             start values / the values of the parameters not fitted
    fit                 names among eta_s, cd_friction, cd_cross (both surfaces tied),
                        cd_cross_upper, cd_cross_lower, alpha0, alpha_stall_max, alpha_stall_min
    options             model options; default MST (the paper fits the static data with its
                        static model; MST-Stall's dynamic band would otherwise extend the
                        attached range in steady flow, see mst-spec 4.3)
    """
    from scipy.optimize import least_squares

    options = options or AeroOptions(model="mst")
    initial = initial or AeroParams()
    a = np.asarray(alpha_deg, dtype=float).ravel()
    cl = np.asarray(cl, dtype=float).ravel()
    cd = np.asarray(cd, dtype=float).ravel()
    if not (a.shape == cl.shape == cd.shape) or a.size < 3:
        raise ValueError("fit_static: alpha_deg, cl, cd must be 1-D arrays of equal length >= 3")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(cl)) and np.all(np.isfinite(cd))):
        raise ValueError("fit_static: data must be finite")
    fit = tuple(fit)
    known = SMOOTH_NAMES + STALL_NAMES
    for name in fit:
        if name not in known:
            raise ValueError(f"fit_static: cannot fit {name!r}; allowed names: " + ", ".join(known))
    smooth = [n for n in fit if n in SMOOTH_NAMES]
    th = np.radians(a)
    ar = float(aspect_ratio)

    def residual_vec(params):
        _, l, d, _ = steady_polar(th, ar, params, options, reynolds)
        return np.concatenate([l - cl, d - cd])

    def solve_smooth(params):
        if not smooth:
            return params, residual_vec(params)
        lo = np.array([_BOUNDS[n][0] for n in smooth])
        hi = np.array([_BOUNDS[n][1] for n in smooth])
        x0 = np.clip([_get(params, n) for n in smooth], lo + 1e-9, hi - 1e-9)

        def fun(x):
            try:
                return residual_vec(_apply(params, smooth, x))
            except ValueError:                          # e.g. alpha0 outside the stall range
                return np.full(2 * a.size, 1e3)
        sol = least_squares(fun, x0, bounds=(lo, hi), method="trf", x_scale="jac")
        p = _apply(params, smooth, sol.x)
        return p, sol.fun

    notes = []
    params = initial
    # Criterion angles of the data (alpha0 of the start values; good enough to place candidates)
    crit = _criterion(th, ar, initial, options)
    cand = {}
    if "alpha_stall_max" in fit:
        cand["alpha_stall_max"] = _candidates(crit, max(initial.alpha0, 0.0) + 1e-9, 0.5 * math.pi - 1e-6)
    if "alpha_stall_min" in fit:
        cand["alpha_stall_min"] = _candidates(crit, -0.5 * math.pi + 1e-6, min(initial.alpha0, 0.0) - 1e-9)
    for name, values in list(cand.items()):
        if values.size == 0:
            notes.append(f"no data on the {'positive' if name.endswith('max') else 'negative'} side: "
                         f"{name} kept at its start value")
            del cand[name]
    params, res = solve_smooth(params)
    best = float(np.sum(res * res))
    for _ in range(6):                                  # coordinate search over the stall limits
        changed = False
        for name, values in cand.items():
            for v in values:
                kw = {name.replace("alpha_stall_", ""): float(v)}
                try:
                    trial = params.with_stall(alpha_stall_max=kw.get("max"), alpha_stall_min=kw.get("min"))
                except ValueError:
                    continue
                p, r = solve_smooth(trial)
                s = float(np.sum(r * r))
                if s < best * (1.0 - 1e-12) - 1e-15:
                    best, params, changed = s, p, True
        if not changed:
            break
    res = residual_vec(params)
    n = a.size
    return FitResult(params=params, residual_rms=float(np.sqrt(np.mean(res * res))),
                     cl_rms=float(np.sqrt(np.mean(res[:n] ** 2))), cd_rms=float(np.sqrt(np.mean(res[n:] ** 2))),
                     n_points=n, fitted=fit, success=not notes, message="; ".join(notes) or "ok")


# --------------------------------------------------------------------------------------------
# Files


def read_static_csv(path):
    """Read a static polar ``alpha_deg,CL,CD`` (header required, extra columns ignored).

    Returns (alpha_deg, cl, cd) arrays sorted by angle. Raises StaticDataError naming the file,
    the line and the column for a missing file, header or a non-numeric / non-finite value.
    """
    path = Path(path)
    if not path.is_file():
        raise StaticDataError("file not found" if not path.exists() else "not a file", file=path)
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            rows = [r for r in csv.reader(fh) if r and not r[0].lstrip().startswith("#")]
    except (OSError, UnicodeDecodeError) as exc:
        raise StaticDataError(f"cannot read: {exc}", file=path) from None
    if not rows:
        raise StaticDataError("empty file; expected a header 'alpha_deg,CL,CD' and data rows", file=path)
    header = [h.strip() for h in rows[0]]
    lower = [h.lower() for h in header]
    idx = {}
    for want in ("alpha_deg", "cl", "cd"):
        if want not in lower:
            raise StaticDataError(f"header {','.join(header)!r} lacks column '{want if want == 'alpha_deg' else want.upper()}'; "
                                  "expected 'alpha_deg,CL,CD'", file=path)
        idx[want] = lower.index(want)
    data = []
    for lineno, row in enumerate(rows[1:], start=2):
        vals = []
        for want in ("alpha_deg", "cl", "cd"):
            i = idx[want]
            try:
                v = float(row[i])
            except (IndexError, ValueError):
                raise StaticDataError(f"line {lineno}: column {header[i]!r}: expected a number, got "
                                      f"{row[i] if i < len(row) else ''!r}", file=path) from None
            if not math.isfinite(v):
                raise StaticDataError(f"line {lineno}: column {header[i]!r}: value must be finite", file=path)
            vals.append(v)
        data.append(vals)
    if len(data) < 3:
        raise StaticDataError(f"need at least 3 data rows, found {len(data)}", file=path)
    arr = np.array(data)
    if np.any(np.abs(arr[:, 0]) >= 90.0):
        raise StaticDataError("alpha_deg must lie in (-90, 90)", file=path, key="alpha_deg")
    arr = arr[np.argsort(arr[:, 0], kind="stable")]
    return arr[:, 0], arr[:, 1], arr[:, 2]


def _read_wing(path):
    path = Path(path)
    if not path.is_file():
        raise StaticDataError("wing file not found" if not path.exists() else "not a file", file=path)
    try:
        text = path.read_text(encoding="utf-8")
        data = tomllib.loads(text)
    except (OSError, UnicodeDecodeError) as exc:
        raise StaticDataError(f"cannot read: {exc}", file=path) from None
    except tomllib.TOMLDecodeError as exc:
        raise StaticDataError(f"TOML syntax error: {exc}", file=path) from None
    return text, data


_AERO_KEYS = ("eta_s", "cd_friction", "cd_cross_upper", "cd_cross_lower", "alpha0_deg",
              "alpha_stall_max_deg", "alpha_stall_min_deg", "alpha_dynamic_max_deg",
              "alpha_dynamic_min_deg", "cm_ac")


def params_from_wing_table(aero: dict, *, file=None, dynamic_band_factor=2.0) -> AeroParams:
    """AeroParams from a wing file's ``aero`` table (degrees; missing keys = Eq. 21 defaults)."""
    if not isinstance(aero, dict):
        raise StaticDataError("expected a table", file=file, key="aero")
    for k in aero:
        if k not in _AERO_KEYS:
            raise StaticDataError("unknown key; known keys: " + ", ".join(_AERO_KEYS), file=file, key=f"aero.{k}")
    d = AeroParams().to_degrees()
    d.pop("alpha_dynamic_max_deg")
    d.pop("alpha_dynamic_min_deg")
    d.update(aero)
    try:
        return AeroParams.from_degrees(dynamic_band_factor=dynamic_band_factor, **d)
    except (ValueError, TypeError) as exc:
        raise StaticDataError(str(exc), file=file, key="aero") from None


def _fmt(v):
    return repr(round(float(v), 6))


def write_wing_aero(wing_file, params: AeroParams, write_to, *, keep_dynamic=None):
    """Write a copy of ``wing_file`` with its ``[aero]`` table replaced by ``params``.

    Everything else (comments, other tables) is kept verbatim. The new text is parsed back and
    checked before an atomic rename, so a failure never leaves a half-written or corrupted file
    (and ``write_to`` may be the original itself). ``keep_dynamic``: explicit dynamic-band
    limits (deg) to write, or None to leave the default band (factor x stall).
    """
    text, data = _read_wing(wing_file)
    if "aero" in data and not re.search(r"^\s*\[\s*aero\s*\]\s*(#.*)?$", text, flags=re.M):
        raise StaticDataError("the aero table must be a [aero] section to be rewritten "
                              "(dotted or inline aero keys are not supported)", file=wing_file, key="aero")
    d = params.to_degrees()
    lines_new = ["[aero]", "# fitted by exuflap identify (static CL/CD least squares, paper Sec. 2.4)"]
    for k in ("eta_s", "cd_friction", "cd_cross_upper", "cd_cross_lower", "alpha0_deg",
              "alpha_stall_max_deg", "alpha_stall_min_deg"):
        lines_new.append(f"{k} = {_fmt(d[k])}")
    if keep_dynamic:
        for k, v in keep_dynamic.items():
            lines_new.append(f"{k} = {_fmt(v)}")
    lines_new.append(f"cm_ac = {_fmt(d['cm_ac'])}")
    lines = text.splitlines()
    out, i, replaced = [], 0, False
    header = re.compile(r"^\s*\[\s*aero\s*\]\s*(#.*)?$")
    other = re.compile(r"^\s*\[")
    while i < len(lines):
        if header.match(lines[i]):
            out.extend(lines_new)
            replaced = True
            i += 1
            while i < len(lines) and not other.match(lines[i]):
                i += 1
            out.append("")
            continue
        out.append(lines[i])
        i += 1
    if not replaced:
        out.extend(["", *lines_new])
    new_text = "\n".join(out).rstrip() + "\n"
    # Parse back and compare before anything touches the disk.
    try:
        check = tomllib.loads(new_text)
    except tomllib.TOMLDecodeError as exc:  # pragma: no cover - guarded by construction
        raise StaticDataError(f"internal error: rewritten wing file does not parse ({exc})", file=wing_file)
    for k in ("eta_s", "alpha_stall_max_deg"):
        if abs(check["aero"][k] - round(d[k], 6)) > 1e-9:  # pragma: no cover
            raise StaticDataError("internal error: rewritten aero table does not round-trip", file=wing_file)
    write_to = Path(write_to)
    fd, tmp = tempfile.mkstemp(prefix=".identify-", suffix=".toml", dir=str(write_to.parent.resolve()))
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(new_text)
        os.replace(tmp, write_to)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return write_to


def identify_file(static_csv, wing_file, write_to=None, *, fit=DEFAULT_FIT, options=None) -> dict:
    """``exuflap identify STATIC_CSV --wing WING_FILE``: fit, optionally write a new wing file.

    Returns {"params": {wing-file aero keys in degrees}, "residual_rms", "cl_rms", "cd_rms",
    "n_points", "fitted", "model", "success", "message", "aspect_ratio", "written_to"}.
    Raises StaticDataError (a ValueError with ``file``/``key``) for bad input files.
    """
    alpha, cl, cd = read_static_csv(static_csv)
    text, data = _read_wing(wing_file)
    try:
        half_span, chord = float(data["half_span_m"]), float(data["chord_m"])
    except KeyError as exc:
        raise StaticDataError("missing key (a wing file needs half_span_m and chord_m)", file=wing_file,
                              key=str(exc.args[0])) from None
    except (TypeError, ValueError):
        raise StaticDataError("half_span_m and chord_m must be numbers", file=wing_file) from None
    if not (half_span > 0 and chord > 0):
        raise StaticDataError("half_span_m and chord_m must be > 0", file=wing_file)
    ar = 2.0 * half_span / chord
    aero = data.get("aero", {})
    initial = params_from_wing_table(aero, file=wing_file)
    options = options or AeroOptions(model="mst")
    res = fit_static(alpha, cl, cd, ar, initial=initial, fit=fit, options=options)
    out_params = res.params.to_degrees()
    keep = None
    dyn = {k: aero[k] for k in ("alpha_dynamic_max_deg", "alpha_dynamic_min_deg") if k in aero}
    notes = [res.message] if res.message != "ok" else []
    if dyn:
        ok = (dyn.get("alpha_dynamic_max_deg", 90) >= out_params["alpha_stall_max_deg"]
              and dyn.get("alpha_dynamic_min_deg", -90) <= out_params["alpha_stall_min_deg"])
        if ok:
            keep = dyn
            out_params.update(dyn)
        else:
            notes.append("explicit dynamic-band limits of the wing file no longer contain the fitted "
                         "stall limits: dropped (default band = factor x stall)")
    if keep is None:
        out_params.pop("alpha_dynamic_max_deg")
        out_params.pop("alpha_dynamic_min_deg")
    written = None
    if write_to is not None:
        written = str(write_wing_aero(wing_file, res.params, write_to, keep_dynamic=keep))
    return {"params": out_params, "residual_rms": res.residual_rms, "cl_rms": res.cl_rms,
            "cd_rms": res.cd_rms, "n_points": res.n_points, "fitted": list(res.fitted),
            "model": options.model, "success": res.success, "message": "; ".join(notes) or "ok",
            "aspect_ratio": ar, "written_to": written}
