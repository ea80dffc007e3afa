"""Plate FE (BFS bending + QM6 membrane, Guyan-condensed): patch/consistency and beam-theory limits."""
import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp

from exuflap.rig import plate_fe as pf

E, NU, T, RHO = 2.8e9, 0.3, 0.006, 160.0
L, C = 0.54, 2 * 0.54 / 5.58


def _plate(ns=12, nc=4, **kw):
    mesh = pf.PlateMesh(C, L, nc, ns)
    K, M = pf.assemble(mesh, e=E, nu=NU, t=T, rho=RHO, **kw)
    return mesh, K, M


def test_free_plate_has_six_zero_energy_modes():
    """Free plate: exactly 6 rigid-body modes (eigenvalues < 1e-9 x the first elastic one), in the
    full model and after Guyan condensation without the root clamp."""
    mesh, K, M = _plate(6, 3)
    lam = sla.eigh(K.toarray(), M.toarray(), eigvals_only=True)
    assert np.sum(np.abs(lam) < 1e-9 * lam[6]) == 6, lam[:8]
    cp = pf.condense(mesh, K, M, clamp_root=False)
    lam_c = sla.eigh(cp.K.toarray(), cp.M.toarray(), eigvals_only=True)
    assert np.sum(np.abs(lam_c) < 1e-9 * lam_c[6]) == 6, lam_c[:8]


def test_rigid_body_fields_are_strain_free():
    """Patch check: nodal values of the 6 rigid motions (translations and small rotations with the
    consistent slopes) give K q = 0 to round-off."""
    mesh, K, M = _plate(5, 3)
    X, Y = mesh.nodes[:, 0], mesh.nodes[:, 1]
    n = mesh.n_nodes
    fields = []
    for tx, ty, tz, rx, ry, rz in np.eye(6):
        q = np.zeros((n, 6))
        q[:, 0] = tx - rz * Y
        q[:, 1] = ty + rz * X
        q[:, 2] = tz + rx * Y - ry * X
        q[:, 3] = -ry  # w_x
        q[:, 4] = rx   # w_y
        fields.append(q.ravel())
    for q in fields:
        assert np.abs(K @ q).max() < 1e-9 * abs(K).max(), "rigid motion must be strain-free"


def test_constant_curvature_patch():
    """Constant-curvature patch w = k x^2/2 + k y^2/2 (a BFS-exact field): internal nodes are in
    equilibrium (K q = 0 away from the boundary) and the energy equals D k^2 (1+nu) A exactly."""
    mesh, K, M = _plate(4, 4)
    X, Y = mesh.nodes[:, 0], mesh.nodes[:, 1]
    k = 0.1
    q = np.zeros((mesh.n_nodes, 6))
    q[:, 2] = 0.5 * k * (X ** 2 + Y ** 2)
    q[:, 3] = k * X
    q[:, 4] = k * Y
    q = q.ravel()
    D = E * T ** 3 / (12 * (1 - NU ** 2))
    U = 0.5 * q @ (K @ q)
    # kappa = (k, k, 0): U = 1/2 D (k^2 + k^2 + 2 nu k^2) A
    assert U == pytest.approx(D * k ** 2 * (1 + NU) * C * L, rel=1e-10)
    interior = [i for i in range(mesh.n_nodes) if 0 < X[i] < C and 0 < Y[i] < L]
    r = (K @ q).reshape(-1, 6)[interior]
    assert np.abs(r).max() < 1e-9 * np.abs(K @ q).max()


def test_mass_matrix_total_mass_and_inertia():
    """Consistent mass: total mass rho t c L (1e-12) in u, v, w; the condensed scalar mass M_w is
    exact for linear fields: sum M_w y_i y_j = rho t c L^3 / 3, sum M_w x_i x_j = rho t L c^3 / 3."""
    mesh, K, M = _plate()
    m = RHO * T * C * L
    Md = M.toarray()
    for d in (0, 1, 2):
        assert Md[d::6, d::6].sum() == pytest.approx(m, rel=1e-12)
    cp = pf.condense(mesh, K, M, clamp_root=False)
    X, Y = mesh.nodes[:, 0], mesh.nodes[:, 1]
    assert cp.M_w.sum() == pytest.approx(m, rel=1e-12)
    assert Y @ cp.M_w @ Y == pytest.approx(m * L ** 2 / 3, rel=1e-10)
    assert X @ cp.M_w @ X == pytest.approx(m * C ** 2 / 3, rel=1e-10)
    # the root-clamped model keeps the exact rigid-body inertia (mass from the free condensation)
    cpc = pf.condense(mesh, K, M, clamp_root=True)
    assert Y @ cpc.M_w @ Y == pytest.approx(m * L ** 2 / 3, rel=1e-10)


def test_cantilever_tip_line_load_between_beam_and_plate_theory():
    """Clamped root, uniform line load P along the tip edge: tip deflection between the plate-strip
    limit P L^3/(3 D c) and the beam limit P L^3/(3 E I), I = c t^3/12 (ratio beam/FE in
    [1, 1/(1-nu^2)] = [1, 1.099]); and within 5 % of the beam value (measured 3.4 %) for this planform (L/c = 2.8)."""
    mesh, K, M = _plate(24, 8)
    cp = pf.condense(mesh, K, M)
    P = 0.1
    f = np.zeros(cp.K.shape[0])
    tip = mesh.node(mesh.n_span, np.arange(mesh.n_chord + 1))
    wts = np.full(len(tip), 1.0 / mesh.n_chord)
    wts[[0, -1]] *= 0.5  # consistent for a linear edge interpolation of w under uniform load
    f[3 * tip + 2] = P * wts
    fixed = (mesh.root_nodes[:, None] * 3 + np.arange(3)).ravel()
    free = np.setdiff1d(np.arange(len(f)), fixed)
    u = np.zeros_like(f)
    u[free] = sp.linalg.spsolve(cp.K[free][:, free].tocsc(), f[free])
    d_fe = u[3 * tip + 2].mean()
    d_beam = P * L ** 3 / (3 * E * C * T ** 3 / 12)
    assert 1.0 <= d_beam / d_fe <= 1.0 / (1 - NU ** 2), (d_beam, d_fe)
    assert d_fe == pytest.approx(d_beam, rel=0.05), "within 5 % of beam theory for L/c = 2.8"


def test_condensation_keeps_clamped_frequencies():
    """Guyan condensation of the slopes (root slopes clamped) does not spoil the lowest clamped
    modes, torsion included: condensed vs full BFS model within 0.1 % (12 x 4 mesh)."""
    mesh, K, M = _plate()
    f_full, _ = pf.clamped_eigen(K, M, pf.root_clamp_dofs(mesh), 4)
    cp = pf.condense(mesh, K, M)
    fixed = (mesh.root_nodes[:, None] * 3 + np.arange(3)).ravel()
    f_c, _ = pf.clamped_eigen(cp.K, cp.M, fixed, 4)
    assert np.allclose(f_c, f_full, rtol=1e-3), (f_c, f_full)


def test_mesh_convergence_of_first_modes():
    """12 x 4 (the default ffrf mesh) vs 24 x 8: first bending and torsion within 0.2 %."""
    out = []
    for ns, nc in ((12, 4), (24, 8)):
        mesh, K, M = _plate(ns, nc)
        f, _ = pf.clamped_eigen(K, M, pf.root_clamp_dofs(mesh), 2)
        out.append(f)
    assert np.allclose(out[0], out[1], rtol=2e-3), out


def test_spar_adds_bending_stiffness_as_beam_theory():
    """A LE spar with EI_s: the clamped first bending frequency scales like sqrt((EI_p + EI_s)/(m_p + m_s))
    relative to the bare plate (beam theory on the summed section), within 2 %."""
    mesh, K0, M0 = _plate(12, 4)
    ei_s, m_s = 2.0, 0.05
    mesh, K1, M1 = _plate(12, 4, spar={"ei": ei_s, "gj": 0.0, "ea": 0.0, "mass_per_length": m_s})
    f0, _ = pf.clamped_eigen(K0, M0, pf.root_clamp_dofs(mesh), 1)
    f1, _ = pf.clamped_eigen(K1, M1, pf.root_clamp_dofs(mesh), 1)
    ei_p, m_p = E * C * T ** 3 / 12, RHO * T * C
    expect = np.sqrt((ei_p + ei_s) / ei_p * m_p / (m_p + m_s))
    assert f1[0] / f0[0] == pytest.approx(expect, rel=0.02)
