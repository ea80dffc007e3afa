"""Small helpers shared by the tests (imported as ``support``; pytest puts tests/ on sys.path)."""
import time
from pathlib import Path

import pytest

from exuflap.results import cycle_stats
from exuflap.rig.solver import solve_static


def mean_and_amplitude(cfg, cols, key, n_cycles=1.0):
    """Mean and half the peak-to-peak of column ``key`` over the last ``n_cycles`` flap cycles."""
    mean, lo, hi = cycle_stats(cols["time_s"], cols[key], cfg.period_s, n_cycles)
    return mean, 0.5 * (hi - lo)


# Exudyn's static solve without its console output and without a solution file (the tests' name)
quiet_static = solve_static


def wait_for(pred, timeout, what, poll_s=0.02):
    """Poll ``pred`` until it holds; fail the test naming ``what`` after ``timeout`` seconds."""
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        if pred():
            return
        time.sleep(poll_s)
    pytest.fail(f"timed out waiting for {what}")


def make_tree(root: Path, files: dict):
    """Files under ``root`` from ``{relative path: text}``; a text of None makes a folder."""
    for rel, text in files.items():
        p = Path(root) / rel
        if text is None:
            p.mkdir(parents=True, exist_ok=True)
        else:
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_text(text)
