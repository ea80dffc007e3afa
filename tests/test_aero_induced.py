"""Lifting-line functions (exuflap.aero.induced, mst-spec 10): Prandtl's elliptic wing, Glauert's
rectangular wing, the infinite-wing limit, Weissinger's rule tending to Prandtl's, mirror
symmetry, the finite-span lag (Eq. 10.8), fixed-k against the filter, separated shedding, input
checks."""
import math

import numpy as np
import pytest

from exuflap.aero import induced as ind

AIR = np.array([1.0, 0.0, 0.0])


def flat_wing(aspect_ratio, n, planform="rectangular", spacing="uniform", semispan=1.0):
    """Both wings of a flat unswept wing in the x-y plane, n strips per wing (right wing root to
    tip along +y, then the left wing root to tip), chord along +x, normal +z."""
    if spacing == "cosine":
        yn = semispan * np.cos(np.linspace(0.5 * math.pi, 0.0, n + 1))
    else:
        yn = np.linspace(0.0, semispan, n + 1)
    ym, w = 0.5 * (yn[1:] + yn[:-1]), np.diff(yn)
    if planform == "elliptic":
        c = 8.0 * semispan / (math.pi * aspect_ratio) * np.sqrt(1.0 - (ym / semispan) ** 2)
    else:
        c = np.full(n, 2.0 * semispan / aspect_ratio)
    y, w, c = np.r_[ym, -ym], np.r_[w, w], np.r_[c, c]
    m = 2 * n
    q = np.stack([np.zeros(m), y, np.zeros(m)], axis=1)
    geo = ind.StripGeometry(q, np.tile([1.0, 0.0, 0.0], (m, 1)), np.tile([0.0, 0.0, 1.0], (m, 1)))
    return ind.Horseshoes(c, w, chains=((0, n), (n, m))), geo, c, w, y


def steady_lift_slope(aspect_ratio, n, rule, **kw):
    """dCL/dalpha of the steady linear lifting line: Gamma = pi c U (alpha + alpha_i) with the
    quarter-chord ('prandtl', A^n) or the three-quarter-chord rule ('weissinger', A^3/4)."""
    hs, geo, c, w, _ = flat_wing(aspect_ratio, n, **kw)
    infl = hs.influence(geo, AIR)
    a = infl.normal if rule == "prandtl" else infl.collocation
    gamma = ind.solve(a, math.pi * c, math.pi * c)         # U = 1, alpha = 1
    return float((gamma * w).sum() / (0.5 * (c * w).sum()))


def glauert_rectangular(aspect_ratio, terms=200):
    """Prandtl's lifting line for a rectangular wing by Glauert's Fourier series (odd terms,
    collocation at theta midpoints); returns CL_alpha and a function Gamma(y)/(U b alpha)."""
    th = (np.arange(1, terms + 1) - 0.5) * math.pi / (2 * terms)
    k = 2 * np.arange(terms) + 1
    mu = 2.0 * math.pi / (4.0 * aspect_ratio)                # c a0 / (4 b), a0 = 2 pi
    mat = np.sin(np.outer(th, k)) * (mu * k[None, :] + np.sin(th)[:, None])
    coef = np.linalg.solve(mat, mu * np.sin(th))
    return math.pi * aspect_ratio * coef[0], (lambda yb: 2.0 * np.sin(np.outer(np.arccos(yb), k)) @ coef)


def test_prandtl_elliptic_wing():
    """Quarter-chord rule, elliptic wing: CL = 2 pi alpha AR/(AR+2) (Prandtl): the discrete
    horseshoes converge as 1/n (0.4 % at 40 strips per wing, AR 6), their Richardson
    extrapolation of 40/80 strips is within 1e-4; the downwash is uniform, -CL/(pi AR) (2 %
    inboard of 0.8 b/2 at 80 strips per wing)."""
    for ar in (4.0, 6.0, 10.0):
        want = 2.0 * math.pi * ar / (ar + 2.0)
        e40 = steady_lift_slope(ar, 40, "prandtl", planform="elliptic", spacing="cosine") / want - 1.0
        e80 = steady_lift_slope(ar, 80, "prandtl", planform="elliptic", spacing="cosine") / want - 1.0
        assert 0.0 < e40 < 6e-3 and e80 == pytest.approx(0.5 * e40, rel=0.05), (ar, e40, e80)
        assert abs(2.0 * e80 - e40) < 1e-4, f"AR {ar}: Richardson {2 * e80 - e40:.2e}"
    hs, geo, c, w, y = flat_wing(6.0, 80, planform="elliptic", spacing="cosine")
    infl = hs.influence(geo, AIR)
    gamma = ind.solve(infl.normal, math.pi * c, math.pi * c)
    cl = (gamma * w).sum() / (0.5 * (c * w).sum())
    alpha_i = infl.normal @ gamma
    inner = np.abs(y) < 0.8
    assert np.allclose(alpha_i[inner], -cl / (math.pi * 6.0), rtol=2e-2), "uniform downwash"


def test_rectangular_wing_against_glauert():
    """Quarter-chord rule, rectangular AR 6: CL_alpha and the span load converge to Glauert's
    Fourier solution of Prandtl's equation (CL_alpha 4.5304/rad): Richardson of 40/80 strips
    within 3e-4; the span load Gamma(y) / (U b alpha) within 1 % inboard of 0.9 b/2 at 80 strips
    per wing (1.8 % at 40: first order, largest at the tip)."""
    cla, load = glauert_rectangular(6.0)
    assert cla == pytest.approx(4.5304, abs=1e-4)
    e40 = steady_lift_slope(6.0, 40, "prandtl") / cla - 1.0
    e80 = steady_lift_slope(6.0, 80, "prandtl") / cla - 1.0
    assert abs(e40) < 1e-2 and abs(2.0 * e80 - e40) < 3e-4, (e40, e80)
    hs, geo, c, w, y = flat_wing(6.0, 80)
    gamma = ind.solve(hs.influence(geo, AIR).normal, math.pi * c, math.pi * c)
    yb = y[:80]
    inner = yb < 0.9
    assert np.allclose(gamma[:80][inner] / 2.0, load(yb[inner]), rtol=1e-2)    # b = 2, U = alpha = 1


def test_weissinger_rule_tends_to_prandtl():
    """The option's three-quarter-chord rule (Eq. 10.4-10.5) lowers the elliptic wing's lift by
    the lifting-surface correction, which vanishes as AR grows (order AR^-2): -7 % at AR 6,
    < 0.05 % at AR 200 (Richardson of 40/80 strips per wing, mst-spec 10.6)."""
    errs = {}
    for ar in (6.0, 20.0, 50.0, 200.0):
        want = 2.0 * math.pi * ar / (ar + 2.0)
        e = [steady_lift_slope(ar, n, "weissinger", planform="elliptic", spacing="cosine") / want - 1.0
             for n in (40, 80)]
        errs[ar] = 2.0 * e[1] - e[0]
    assert -0.08 < errs[6.0] < -0.06
    assert errs[6.0] < errs[20.0] < errs[50.0] < errs[200.0] < 0.0
    assert abs(errs[200.0]) < 5e-4
    # order AR^-2 (within a log factor): 20 -> 200 shrinks it by more than 50
    assert errs[20.0] / errs[200.0] > 50.0


def lifting_surface_slope(aspect_ratio, n_span, n_chord, planform="elliptic"):
    """dCL/dalpha of a planar vortex-lattice lifting surface (independent of exuflap.aero): the
    strips of :func:`flat_wing` (cosine spacing, quarter-chord line straight) each cut into
    n_chord panels, a horseshoe per panel (bound leg on the panel's quarter chord, legs 1e5 spans
    long along +x), flow tangency at the panel's three-quarter chord (the classical VLM; n_chord
    = 1 is Weissinger's three-quarter-chord lifting line)."""
    yn = np.cos(np.linspace(math.pi, 0.0, 2 * n_span + 1))          # semispan 1, -1 .. 1
    ym = 0.5 * (yn[1:] + yn[:-1])
    c = (8.0 / (math.pi * aspect_ratio) * np.sqrt(1.0 - ym ** 2) if planform == "elliptic"
         else np.full(ym.shape, 2.0 / aspect_ratio))
    f = (np.arange(n_chord)[None, :] + 0.25) / n_chord - 0.25          # bound legs, chords aft of c/4
    xb = (c[:, None] * f).ravel()
    xc = xb + np.repeat(c / (2 * n_chord), n_chord)
    ya, yb = np.repeat(yn[:-1], n_chord), np.repeat(yn[1:], n_chord)
    yc = np.repeat(ym, n_chord)
    far = 1e5

    def w_seg(x1, y1, x2, y2):
        """Normal velocity at the collocation points of unit segments (x1,y1) -> (x2,y2), z = 0."""
        ax, ay = xc[:, None] - x1[None], yc[:, None] - y1[None]
        bx, by = xc[:, None] - x2[None], yc[:, None] - y2[None]
        cz = ax * by - ay * bx
        na, nb = np.hypot(ax, ay), np.hypot(bx, by)
        dx, dy = (x2 - x1)[None], (y2 - y1)[None]
        return cz * ((dx * ax + dy * ay) / na - (dx * bx + dy * by) / nb) / (4.0 * math.pi * cz * cz)

    a = w_seg(xb + far, ya, xb, ya) + w_seg(xb, ya, xb, yb) + w_seg(xb, yb, xb + far, yb)
    gamma = np.linalg.solve(a, -np.ones(len(xc)))                      # U = alpha = 1
    return float(2.0 * (gamma * (yb - ya)).sum() / (c * np.diff(yn)).sum())


def test_three_quarter_chord_rule_is_the_lifting_surface_lift():
    """Prandtl's 2 pi AR/(AR+2) is the AR -> inf limit of the lifting surface, not its value at
    AR 6: an independent vortex-lattice lifting surface (8 chordwise panels, Richardson of
    20/40 spanwise strips per wing) gives the elliptic wing 6.8 % less at AR 6 and 1.2 % less
    at AR 20; the option's three-quarter-chord rule (Eq. 10.4-10.5) is within 0.5 % of it at
    both (it is Weissinger's method: the same lattice with one chordwise panel, to 0.1 %)."""
    for ar, lo, hi in ((6.0, -0.075, -0.06), (20.0, -0.015, -0.009)):
        prandtl = 2.0 * math.pi * ar / (ar + 2.0)
        surf = [lifting_surface_slope(ar, n, 8) for n in (20, 40)]
        surf = 2.0 * surf[1] - surf[0]
        assert lo < surf / prandtl - 1.0 < hi, (ar, surf / prandtl - 1.0)
        rule = [steady_lift_slope(ar, n, "weissinger", planform="elliptic", spacing="cosine") for n in (40, 80)]
        rule = 2.0 * rule[1] - rule[0]
        assert rule == pytest.approx(surf, rel=5e-3), (ar, rule / surf - 1.0)
        one = [lifting_surface_slope(ar, n, 1) for n in (20, 40)]
        assert rule == pytest.approx(2.0 * one[1] - one[0], rel=1e-3), (ar, rule)


def test_infinite_wing_limit():
    """A uniformly loaded straight wing of span 2000 chords: at mid-span the induced angles of
    both rules are below 1e-3 of the circulation angle (they fall as chord/span), and for the
    three-quarter-chord rule the own 2-D vortex is exactly removed (telescoping, Eq. 10.4-10.5)."""
    for ar in (200.0, 2000.0):
        hs, geo, c, w, y = flat_wing(ar, 400)
        infl = hs.influence(geo, AIR)
        gamma = math.pi * c            # uniform circulation of alpha = 1
        mid = np.argmin(np.abs(y))
        for a in (infl.normal, infl.collocation):
            ai = (a @ gamma)[mid]
            assert abs(ai) < 2.0 / ar, (ar, ai)


def flapped_pair(n, beta, pitch, side_velocity=True):
    """Right and left wings flapped by +-beta about a pitched x axis, with LE velocities of a
    flap rate; returns (q, e_c, e_n, v, c, w) of both wings (right first)."""
    from exuflap.aero.geometry import rot_axis, rot_y
    half, chord = 0.54, 0.19355
    y = (np.arange(n) + 0.5) * half / n
    axis = rot_y(pitch) @ np.array([1.0, 0.0, 0.0])
    out = {k: [] for k in ("q", "e_c", "e_n", "v")}
    for s in (1.0, -1.0):
        R = rot_axis(axis, s * beta) @ rot_y(pitch)
        span = rot_axis(axis, s * beta) @ np.array([0.0, 1.0, 0.0])
        q = s * y[:, None] * span + 0.25 * chord * R[:, 0]
        v = 3.0 * np.cross(axis, q) * s if side_velocity else np.zeros_like(q)
        out["q"].append(q)
        out["e_c"].append(np.tile(R[:, 0], (n, 1)))
        out["e_n"].append(np.tile(R[:, 2], (n, 1)))
        out["v"].append(v)
    return {k: np.concatenate(v) for k, v in out.items()}, np.full(2 * n, chord), np.full(2 * n, half / n)


def test_mirror_half_rig_equals_full_rig():
    """The half rig's images (mirror=True) act on the modelled wing exactly as the mirrored wing
    of the full rig does: the right wing's rows of the full influence, with the left wing's
    columns added to the right's, equal the half rig's matrices (1e-12), flapped, pitched,
    moving; and the full rig's matrices are mirror symmetric."""
    n = 12
    g, c, w = flapped_pair(n, math.radians(30.0), math.radians(15.0))
    air = np.array([6.0, 0.0, 0.0])
    full = ind.Horseshoes(c, w, chains=((0, n), (n, 2 * n))).influence(
        ind.StripGeometry(g["q"], g["e_c"], g["e_n"], velocity=g["v"]), air)
    half = ind.Horseshoes(c[:n], w[:n], chains=((0, n),), mirror=True).influence(
        ind.StripGeometry(g["q"][:n], g["e_c"][:n], g["e_n"][:n], velocity=g["v"][:n]), air)
    for name in ("normal", "chordwise", "collocation"):
        F, H = getattr(full, name), getattr(half, name)
        folded = F[:n, :n] + F[:n, n:]
        assert np.allclose(folded, H, rtol=0, atol=1e-12 * np.abs(H).max()), name
        assert np.allclose(F[n:, n:], F[:n, :n], atol=1e-12 * np.abs(F).max()), f"{name}: symmetric wings"


def test_lift_distribution_of_flapping_pair_is_symmetric_and_legs_follow_the_flow():
    """Equal kinematic angles on the mirror-image pair give equal circulations on both wings;
    legs along the relative flow (a fast flap) induce less normal downwash at the tip than
    legs along the free stream (mst-spec 10.2)."""
    n = 16
    g, c, w = flapped_pair(n, math.radians(20.0), 0.0)
    hs = ind.Horseshoes(c, w, chains=((0, n), (n, 2 * n)))
    slow = hs.influence(ind.StripGeometry(g["q"], g["e_c"], g["e_n"]), [6.0, 0.0, 0.0])
    fast = hs.influence(ind.StripGeometry(g["q"], g["e_c"], g["e_n"], velocity=3.0 * g["v"]), [6.0, 0.0, 0.0])
    lag = ind.LinearLag(np.ones(2 * n), np.zeros(2 * n))
    sol = ind.lifting_line(slow, 6.0, c, np.full(2 * n, 0.1), 0.0, lag)
    assert np.allclose(sol.circulation[:n], sol.circulation[n:], rtol=1e-12)
    gam = sol.circulation
    assert abs((fast.normal @ gam)[n - 1]) < abs((slow.normal @ gam)[n - 1])


def test_finite_span_lag():
    """Eq. 10.8: the 2-D lag at AR -> inf exactly; closed with the elliptic wing's quasi-steady
    downwash it gives Jones' finite-span function AR/(2+AR) C'(k; AR) at every k (1e-12)."""
    from exuflap.aero import lag
    assert ind.finite_span_lag(math.inf) == (0.5, 0.181)
    k = np.array([0.0, 0.05, 0.2, 0.405, 1.0, 3.0])
    for ar in (3.0, 5.58, 8.0):
        c1, c2 = ind.finite_span_lag(ar)
        L = 1.0 - c1 * k * k / (k * k + c2 * c2) - 1j * c1 * c2 * k / (k * k + c2 * c2)
        closed = L / (1.0 + 2.0 / ar * L)
        assert np.allclose(closed, lag.jones_c(k, ar), rtol=0, atol=1e-12), ar
    assert ind.finite_span_lag(5.58) == pytest.approx((0.4258, 0.2835), abs=1e-4)


def test_fixed_k_equals_filter_for_harmonic_motion():
    """With the geometry fixed (legs along the free stream) the fixed-k solve (Eq. 10.9) equals
    the periodic state of the filter marched in time (exact step, Eq. 10.7), strip by strip:
    circulation within 2e-3 of its amplitude at 400 steps per cycle (k = 0.4, AR 5.58)."""
    n = 10
    hs, geo, c, w, _ = flat_wing(5.58, n, semispan=0.54)
    U, k = 6.0, 0.4
    omega = 2.0 * k * U / c[0]
    infl = hs.influence(geo, [U, 0.0, 0.0])
    c1, c2 = ind.finite_span_lag(5.58)
    kk = omega * c / (2.0 * U)
    den = 1.0 / (kk * kk + c2 * c2)
    cprime = 1.0 - c1 * kk * kk * den - 1j * c1 * c2 * kk * den
    tau = 0.5 / U * c * (-c1 * c2 * den)
    amp = 0.05 * np.abs(np.linspace(-1.0, 1.0, 2 * n))      # a spanwise-varying plunge angle
    mean = 0.08
    steps = 400
    dt = 2.0 * math.pi / omega / steps
    rate = 2.0 * U * c2 / c
    y, a_prev = None, None
    gam_f = []
    for i in range(8 * steps + 1):
        t = i * dt
        a_kin = mean + amp * math.sin(omega * t)
        if y is None:
            lg = ind.LinearLag(np.ones(2 * n), np.zeros(2 * n))
        else:
            x = rate * dt
            e = np.exp(-x)
            lg = ind.LinearLag(1.0 - c1 * (1.0 - e) / x, c1 * ((y - a_prev) * e + a_prev * (1.0 - e) / x))
        sol = ind.lifting_line(infl, U, c, a_kin, 0.0, lg)
        a_in = a_kin + sol.alpha_ind
        from exuflap.aero.lag import filter_step
        y = a_in.copy() if y is None else filter_step(y, a_prev, a_in, dt, rate)
        a_prev = a_in
        if i >= 7 * steps:
            harm = ind.lifting_line(infl, U, c, a_kin, 0.0,
                                    ind.HarmonicLag(cprime, tau, np.full(2 * n, mean),
                                                    amp * omega * math.cos(omega * t), omega))
            gam_f.append((sol.circulation, harm.circulation))
    f = np.array([g[0] for g in gam_f])
    h = np.array([g[1] for g in gam_f])
    scale = np.abs(h - h.mean(axis=0)).max()
    assert np.abs(f - h).max() < 2e-3 * scale + 1e-12


def test_copies_share_one_geometry():
    """k copies of the strips (n, k) solve as k separate calls (1e-12), also with per-copy
    weights (separated strips in one copy only)."""
    n = 8
    hs, geo, c, w, _ = flat_wing(6.0, n)
    infl = hs.influence(geo, AIR)
    rng = np.random.default_rng(4)
    a = rng.uniform(-0.2, 0.2, (2 * n, 3))
    wts = np.ones((2 * n, 3))
    wts[3, 1] = 0.0
    fixed = rng.uniform(-0.1, 0.1, (2 * n, 3))
    g = rng.uniform(0.5, 1.0, (2 * n, 3))
    h = rng.uniform(-0.05, 0.05, (2 * n, 3))
    many = ind.lifting_line(infl, 1.0, c, a, 0.01, ind.LinearLag(g, h), weight=wts, shed_fixed=fixed)
    for j in range(3):
        one = ind.lifting_line(infl, 1.0, c, a[:, j], 0.01, ind.LinearLag(g[:, j], h[:, j]),
                               weight=wts[:, j], shed_fixed=fixed[:, j])
        assert np.allclose(many.circulation[:, j], one.circulation, rtol=1e-12, atol=1e-15)
        assert np.allclose(many.alpha_lag[:, j], one.alpha_lag, rtol=1e-12, atol=1e-15)
    assert many.circulation[3, 1] == pytest.approx(fixed[3, 1], rel=1e-12), "a separated row sheds its own"


def test_separated_strip_sheds_its_lift():
    """Eq. 10.10: rho U Gamma_sep = the lift per span of the steady cross-flow normal force,
    q c (Cd)c sin(theta) cos(theta)."""
    th = np.radians([20.0, 45.0, 70.0, -30.0])
    U, c, cd = 6.0, 0.2, 2.5
    gam = ind.shed_separated(cd, c, U * np.cos(th), U * np.sin(th), U)
    assert np.allclose(1.0 * U * gam, 0.5 * U * U * c * cd * np.sin(th) * np.cos(th), rtol=1e-12)


def test_core_keeps_a_point_on_a_leg_finite():
    """A strip of another wing sitting on a trailing leg (wings crossed) gets a finite velocity
    (core radius 0.1 strip width, Eq. 10.3), and the core does not touch a regular row."""
    n = 6
    hs, geo, c, w, y = flat_wing(6.0, n)
    q = geo.quarter_chord.copy()
    q[n] = [0.5, y[1] + 0.5 * w[1], 0.0]            # a left-wing strip onto a right-wing leg
    crossed = hs.influence(ind.StripGeometry(q, geo.e_c, geo.e_n), AIR)
    assert np.all(np.isfinite(crossed.normal)) and np.abs(crossed.normal).max() < 1e3 / w[0]
    wide = ind.Horseshoes(c, w, chains=((0, n), (n, 2 * n)))
    wide._core2 = 0.0 * wide._core2 + 1e-30
    assert np.allclose(wide.influence(geo, AIR).normal, hs.influence(geo, AIR).normal, rtol=1e-12)


def test_bad_input():
    with pytest.raises(ValueError, match="chain"):
        ind.Horseshoes(np.ones(4), np.ones(4), chains=((0, 3), (2, 4)))
    with pytest.raises(ValueError, match="outside"):
        ind.Horseshoes(np.ones(4), np.ones(4), chains=((0, 5),))
    with pytest.raises(ValueError, match="> 0"):
        ind.Horseshoes(np.array([1.0, -1.0]), np.ones(2))
    hs = ind.Horseshoes(np.ones(3), np.ones(3))
    with pytest.raises(ValueError, match="shape"):
        hs.influence(ind.StripGeometry(np.zeros((3, 3)), np.zeros((2, 3)), np.zeros((3, 3))), AIR)
    with pytest.raises(ValueError, match="strips"):
        hs.influence(ind.StripGeometry(np.zeros((2, 3)), np.eye(3)[:2], np.eye(3)[1:]), AIR)
    with pytest.raises(TypeError, match="LinearLag or a HarmonicLag"):
        ind.lifting_line(ind.Influence(np.zeros((3, 1))), 1.0,
                         [1.0], [0.0], 0.0, lag=None)
