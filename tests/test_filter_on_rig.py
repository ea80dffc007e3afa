"""The one-state filter lag on the rig: the coupling carries the filter memory from accepted step
to accepted step, so a rigid wing on the rig (sinusoid drive) reproduces the prescribed analysis
with the filter in the implicit and the paper's iterative coupling (a memory that does not
advance, for one, fails this by far)."""
import pytest

from exuflap import simulate
from exuflap.config import RunConfig
from exuflap.results import cycle_stats

OVER = {"solver.cycles": 2.0, "aero.strips": 8, "aero.lag": "filter", "motion.drive": "sinusoid",
        "output.plots": False}


@pytest.fixture(scope="module")
def prescribed():
    cfg = RunConfig().with_overrides({**OVER, "structure.model": "none"})
    cols = simulate.run(cfg).columns
    return {k: cycle_stats(cols["time_s"], cols[k], cfg.period_s, 1.0) for k in ("lift_N", "thrust_N")}


@pytest.mark.parametrize("coupling", ["implicit", "iterative"])
def test_filter_lag_on_rig_equals_prescribed(prescribed, coupling):
    """Mean and range of lift and thrust within 0.5 % of the prescribed analysis (same filter)."""
    cfg = RunConfig().with_overrides({**OVER, "structure.model": "rigid", "solver.coupling": coupling})
    cols = simulate.run(cfg).columns
    for key, (m_p, lo_p, hi_p) in prescribed.items():
        m, lo, hi = cycle_stats(cols["time_s"], cols[key], cfg.period_s, 1.0)
        rng = hi_p - lo_p
        assert abs(m - m_p) < 0.005 * rng, f"{coupling} {key} mean {m} vs {m_p}"
        assert abs((hi - lo) - rng) < 0.005 * rng, f"{coupling} {key} range {hi - lo} vs {rng}"
