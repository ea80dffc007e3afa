"""Exudyn's compiled module (exuflap.rig.exudyn_module): exuflap runs on the fast one where the
CPU allows, says so nowhere on stdout, leaves an explicit choice alone, and the checked module
gives the same loads to round-off."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from exuflap.rig import exudyn_module

CASE = ["--set", "solver.cycles=1.0", "--set", "solver.step_s=0.002", "--set", "aero.strips=6",
        "--set", "motion.pitch_deg=20.0", "--no-plots", "--set", "output.states=false"]


def _cpu_has_avx2():
    try:
        with open("/proc/cpuinfo") as f:
            return any(line.startswith("flags") and " avx2" in line for line in f)
    except OSError:
        return False


def _probe(env_module, first=""):
    """stdout of a fresh interpreter that imports ``first``, then exuflap.rig, and prints the
    compiled module exuflap reports (``exuflap.versions()``, summary.json's read-out);
    EXUDYN_MODULE set to ``env_module`` (None: unset)."""
    env = {k: v for k, v in os.environ.items() if k != "EXUDYN_MODULE"}
    if env_module is not None:
        env["EXUDYN_MODULE"] = env_module
    code = f"{first}import exuflap.rig, exuflap; print(exuflap.versions()['exudyn_module'])"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return out.stdout


@pytest.mark.skipif(not _cpu_has_avx2(), reason="Exudyn loads its fast module only on CPUs with AVX2")
def test_fast_module_by_default_and_no_notice_on_stdout():
    assert _probe(None) == "exudynCPPfast\n"      # the whole stdout: Exudyn's import notice is kept off it
    assert _probe("checked") == "exudynCPP\n"     # the user's EXUDYN_MODULE stands


def test_a_script_that_imported_exudyn_first_keeps_its_module():
    assert _probe(None, first="import exudyn; ").strip().splitlines()[-1] == "exudynCPP"


def test_checked_module_gives_the_same_load_cells(tmp_path):
    """The default rig (ffrf plate, crank-rocker, implicit coupling) at pitch 20 with each module:
    the load cells agree to round-off (1e-8 of their peak; measured 1.3e-9), the fast module's
    vector code only reorders sums. (Below 1e-9 before the aero Jacobian carried the floating
    frame's motion: its terms, added to the residual's force vector and cancelled by the mass
    matrix, now include the frame's large accelerations, and the iterates inherit their
    round-off.)"""
    cols = {}
    for mod in ("checked", "fast"):
        env = dict(os.environ, EXUDYN_MODULE=mod)
        subprocess.run([sys.executable, "-m", "exuflap", "run", *CASE, "--out", str(tmp_path / mod)],
                       check=True, env=env, capture_output=True)
        data = np.genfromtxt(tmp_path / mod / "timeseries.csv", delimiter=",", names=True)
        cols[mod] = data
        summary = json.loads((tmp_path / mod / "summary.json").read_text())
        assert summary["timing"]["simulated_s"] == pytest.approx(0.25)
        want = "exudynCPPfast" if mod == "fast" and _cpu_has_avx2() else "exudynCPP"
        assert summary["versions"]["exudyn_module"] == want
    for key in ("loadcell_vertical_N", "loadcell_horizontal_N"):
        a, b = cols["checked"][key], cols["fast"][key]
        peak = np.max(np.abs(a))
        assert peak > 1.0
        assert np.max(np.abs(a - b)) <= 1e-8 * peak, key
