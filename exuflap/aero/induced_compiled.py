"""Compiled kernels of the lifting line's per-evaluation work (``aero.kernel = "compiled"``,
mst-spec 10.3, 10.7, 10.8).

The equations are :mod:`exuflap.aero.induced`'s: the same influence matrices (Eq. 10.3-10.5), LU
factorizations and substitutions of the lifting-line system (Eq. 10.7), fixed-k (Eq. 10.9) and
filter-lag solutions and reuse test of the influence (mst-spec 10.8), as loops compiled by numba
(the optional extra ``exuflap[fast]``). At 40 strips each of them is a few hundred to a few
thousand floating-point operations, which numpy spreads over dozens of array calls of a few
microseconds each; compiled, the influence costs about a sixth of the numpy path and the
factorizations about half of LAPACK's through scipy, and the solves factorize only the strips
that solve for their own circulation (a separated strip's is given, Eq. 10.10)
(benchmarks/aero_kernel.py, docs/validation.md section 8).

The price is numba's start-up, about 0.4-0.8 s per process (its import and the first load of the
cached machine code), which a short run does not earn back: the numpy path stays the default
and the reference, and tests/test_induced_compiled.py holds the two to round-off. The kernels
live in :mod:`.induced_kernels` (module level, so numba's on-disk cache keeps them and their
calls to each other) and are imported on first use only.

Results differ from the numpy path by round-off: the distances are formed directly
(r = x - N) where the numpy path expands |r|^2 = |x|^2 - 2 x.N + |N|^2 to use one matrix product.
"""
from __future__ import annotations

import threading
from types import SimpleNamespace

_lock = threading.Lock()
_kernels = None
_tried = False
_why = None            # why the kernels could not be loaded (the ImportError's text)


def kernels():
    """The compiled kernels (a namespace of numba functions), or None when numba cannot be
    imported. Loaded once per process."""
    global _kernels, _tried, _why
    if _tried:
        return _kernels
    with _lock:
        if not _tried:
            try:
                _kernels = _build()
            except ImportError as exc:      # numba missing, or one that refuses this numpy
                _kernels, _why = None, str(exc) or type(exc).__name__
            _tried = True
    return _kernels


def unavailable_reason():
    """Why :func:`kernels` gave None (the ImportError's text), or None."""
    return _why


def available() -> bool:
    """True when numba is importable (the ``exuflap[fast]`` extra), without importing it."""
    import importlib.util

    return _kernels is not None or importlib.util.find_spec("numba") is not None


def _build():
    from . import induced_kernels as k
    from . import section_kernels, strip_kernels

    return SimpleNamespace(sections=section_kernels.sections, mst_stall=strip_kernels.mst_stall,
                           pack_strips=strip_kernels.pack, influence=k.influence, factor_real=k.factor_real,
                           factor_complex=k.factor_complex, substitute_real=k.substitute_real,
                           substitute_complex=k.substitute_complex, close=k.close, harmonic=k.harmonic,
                           linear=k.linear)
