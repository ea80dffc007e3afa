"""Which of Exudyn's two compiled modules the rig runs on.

Exudyn 1.13 ships ``exudynCPP`` (range checks on every index) and ``exudynCPPfast`` (no range
checks, AVX2 vector code). The fast one halves the ANCF plate's solve (its numerical element
Jacobian is most of it, docs/validation.md section 9) and gives the same results to round-off
(the default rig's load cells within 1e-9 of their peak, tests/test_exudyn_module.py; the spar
wing's 4-cycle means within 2e-12, the ANCF plate's within 1e-14, measured), so exuflap takes it
unless the user has chosen:

* ``EXUDYN_MODULE`` in the environment (Exudyn's own switch: ``fast``, or anything else for the
  checked module, e.g. ``EXUDYN_MODULE=checked`` to debug an index error), or ``sys.exudynFast``
  set before the import;
* exudyn already imported by the caller's script (then its choice stands).

Exudyn picks the checked module itself where the CPU lacks AVX2. Its import notice ("Imported
exudyn fast version without range checks") is kept off stdout, which a command's output owns;
``exuflap --version`` and summary.json's ``versions.exudyn_module`` tell which module ran.
"""
from __future__ import annotations

import contextlib
import io
import os
import sys

_NOTICE = io.StringIO()


def select() -> None:
    """Import exudyn, with the fast module unless the user chose (module docstring)."""
    if "exudyn" in sys.modules:
        return
    if not hasattr(sys, "exudynFast") and not os.environ.get("EXUDYN_MODULE", "").strip():
        sys.exudynFast = True
    with contextlib.redirect_stdout(_NOTICE):
        import exudyn  # noqa: F401


@contextlib.contextmanager
def argument_checks():
    """Exudyn's Python helpers with their argument checks on, whichever module runs.

    ``MainSystem.CreateFFRFReducedOrderObject`` sets a local it needs later (whether the FE
    interface has boundary node sets) only inside its argument checks, which it skips under the
    fast module, and then fails with UnboundLocalError. The checks are Python only; turning
    them on for that call costs nothing and leaves the compiled module as it is.
    """
    import exudyn

    flag = "__useExudynFast"     # exudyn's module-level switch for its Python-side checks
    old = getattr(exudyn, flag, False)
    setattr(exudyn, flag, False)
    try:
        yield
    finally:
        setattr(exudyn, flag, old)
