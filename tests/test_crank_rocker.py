"""Crank-rocker synthesis and closed-form four-bar (exuflap.rig.crank_rocker), pure numpy."""
import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import quad

from exuflap.config import RunConfig
from exuflap.errors import UserError
from exuflap.rig.crank_rocker import CrankRocker

TH0, TH1 = math.radians(3.16), math.radians(33.13)   # paper Eq. 20 values (Sec. 3.2)


def mech(synthesis="extremes", **kw):
    cfg = RunConfig()
    return CrankRocker.from_config(replace(cfg, rig=replace(cfg.rig, synthesis=synthesis, **kw)))


def test_extremes_match_theta0_pm_theta1():
    m = mech("extremes")
    # Dead centres at psi = -pi/2 and +pi/2 (time ratio 1: 180 deg of crank per stroke).
    lo, hi = m.flap_angle(np.array([-np.pi / 2, np.pi / 2]))
    assert abs(lo - (TH0 - TH1)) < 1e-9, f"min flap {lo} vs theta0-theta1 (tol 1e-9 rad)"
    assert abs(hi - (TH0 + TH1)) < 1e-9, f"max flap {hi} vs theta0+theta1 (tol 1e-9 rad)"
    # ... and they are the global extremes of the waveform (dense sampling, no overshoot).
    b = m.flap_angle(np.linspace(-np.pi, np.pi, 200001))
    assert b.max() <= hi + 1e-12 and b.min() >= lo - 1e-12, "extremes must be at the dead centres"
    # At the dead centres the rocker is at rest (derivative zero).
    _, d1, _ = m.flap_angle_derivatives(np.array([-np.pi / 2, np.pi / 2]))
    assert np.all(np.abs(d1) < 1e-9), f"dbeta/dpsi at the dead centres {d1} (tol 1e-9)"


def test_harmonic_synthesis_first_harmonic_and_mean():
    m = mech("harmonic")
    # Independent of the FFT in the code: adaptive quadrature over one crank turn.
    f = lambda p: float(m.flap_angle(np.array(p)))  # noqa: E731
    mean = quad(f, 0, 2 * np.pi, limit=200, epsabs=1e-13)[0] / (2 * np.pi)
    a1 = quad(lambda p: f(p) * math.cos(p), 0, 2 * np.pi, limit=200, epsabs=1e-13)[0] / np.pi
    b1 = quad(lambda p: f(p) * math.sin(p), 0, 2 * np.pi, limit=200, epsabs=1e-13)[0] / np.pi
    assert abs(math.hypot(a1, b1) - TH1) < 1e-6, f"first harmonic {math.hypot(a1, b1)} vs theta1 (tol 1e-6 rad)"
    assert abs(mean - TH0) < 1e-6, f"mean {mean} vs theta0 (tol 1e-6 rad)"
    # The extremes synthesis does not have that property (its time mean is not theta0):
    e = mech("extremes").harmonics_rad(1)
    assert abs(e[0] - TH0) > 1e-3, "sanity: extremes synthesis mean differs from theta0"


def test_loop_closure_and_link_lengths():
    for syn in ("extremes", "harmonic"):
        m = mech(syn)
        psi = np.linspace(0, 2 * np.pi, 1001)
        a, b = m.crank_pin(psi), m.rocker_pin(m.flap_angle(psi))
        assert np.allclose(np.linalg.norm(b - a, axis=1), m.coupler_m, atol=1e-12), "coupler length (1e-12 m)"
        assert abs(math.hypot(*m.pivot) - 0.06) < 1e-12, "ground length = rig.ground_length_m"
        assert np.allclose(np.linalg.norm(b, axis=1), 0.03, atol=1e-12), "rocker length = rig.rocker_length_m"
        # Continuous waveform (one assembly branch over the whole turn).
        assert np.abs(np.diff(m.flap_angle(psi))).max() < 0.02, "flap angle jumps: branch switch"
        assert m.grashof_margin_m > 0
        # Dead-centre construction: r = |P1 P2| / 2 = b sin(swing half range).
        assert abs(m.crank_m - 0.03 * math.sin(0.5 * (m.beta_max - m.beta_min))) < 1e-12
        info = m.link_lengths()
        assert {"ground_m", "crank_m", "coupler_m", "rocker_m"} <= set(info)
        assert 0 < info["min_transmission_angle_deg"] <= 90


def test_derivatives_match_finite_differences():
    m = mech()
    psi = np.linspace(0, 2 * np.pi, 37)
    b, d1, d2 = m.flap_angle_derivatives(psi)
    h = 1e-4
    bp, bm = m.flap_angle(psi + h), m.flap_angle(psi - h)
    assert np.allclose(d1, (bp - bm) / (2 * h), atol=1e-7), "dbeta/dpsi vs central difference (O(h^2) ~ 1e-8)"
    assert np.allclose(d2, (bp - 2 * b + bm) / h ** 2, atol=1e-5), "d2beta/dpsi2 vs central difference"


def test_waveform_resembles_eq20_phase():
    m = mech()
    mean, amp, ph = m.harmonics_rad(3)
    # psi = 0 half way between the dead centres: phase of the first harmonic near 0 (sin-like).
    assert abs(ph[0]) < math.radians(10), f"first-harmonic phase {math.degrees(ph[0])} deg"
    assert amp[0] > 5 * amp[1] > 0, "first harmonic dominates"
    h = m.harmonics(3)
    assert abs(h["max_deg"] - 36.29) < 1e-9 and abs(h["min_deg"] + 29.97) < 1e-9


@pytest.mark.parametrize("kw, key", [
    (dict(ground_length_m=0.03), "rig.ground_length_m"),        # pivot inside the rocker circle
    (dict(ground_length_m=0.02), "rig.ground_length_m"),
])
def test_bad_geometry_is_user_error(kw, key):
    with pytest.raises(UserError) as e:
        mech(**kw)
    assert e.value.key == key and "rig.rocker_length_m" in str(e.value)


def test_bad_motion_is_user_error():
    with pytest.raises(UserError) as e:
        CrankRocker.synthesize(0.0, math.radians(0.001), rocker_m=0.03, ground_m=0.06)
    assert e.value.key == "motion.flap_amplitude_deg" and "sinusoid" in str(e.value)
    with pytest.raises(UserError) as e:
        CrankRocker.synthesize(math.radians(50), math.radians(45), rocker_m=0.03, ground_m=0.06)
    assert e.value.key == "motion.flap_amplitude_deg"
    with pytest.raises(UserError) as e:
        CrankRocker.synthesize(0.0, 0.5, rocker_m=0.03, ground_m=0.06, synthesis="best")
    assert e.value.key == "rig.synthesis" and "'harmonic'" in str(e.value)


def test_grashof_violation_is_user_error():
    m = mech()
    # A linkage whose longest link is too long for the crank to turn: s + l > p + q.
    bad = replace(m, ground_m=0.2)
    with pytest.raises(UserError) as e:
        bad.check_grashof()
    assert "Grashof" in str(e.value) and e.value.key == "rig.ground_length_m"
    # Crank not the shortest link -> not a crank-rocker either.
    with pytest.raises(UserError):
        replace(m, crank_m=0.04, coupler_m=0.045, rocker_m=0.05, ground_m=0.06).check_grashof()


@pytest.mark.parametrize("synthesis", ["extremes", "harmonic"])
def test_zero_amplitude_is_a_steady_linkage(synthesis):
    """interface.md: a flap amplitude of 0 is a steady case -> zero-length crank, beta = theta_0."""
    m = CrankRocker.synthesize(TH0, 0.0, rocker_m=0.03, ground_m=0.06, synthesis=synthesis)
    assert m.is_steady and m.crank_m == 0.0
    assert np.allclose(m.flap_angle(np.linspace(0, 2 * np.pi, 50)), TH0, atol=1e-12), "rocker held at theta_0"
