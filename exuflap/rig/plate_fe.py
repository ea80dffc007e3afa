"""Thin rectangular plate FE model of the wing (numpy/scipy), condensed to position nodes.

Elements on a structured grid of ``n_chord x n_span`` rectangles (x = chord from the LE,
y = span from the root, z = plate normal):

* bending: Bogner-Fox-Schmit (BFS) conforming Kirchhoff rectangle, nodal DOFs
  (w, w_x, w_y, w_xy), bicubic Hermite shape functions. Conforming and free of shear locking
  (no transverse shear at all), so the 6 mm plate is not over-stiff as a one-layer hex8 is
  (exudyn-notes 1b); it converges from below in energy.
* membrane: Wilson-Taylor QM6 rectangle (bilinear + two incompatible bubble modes per
  direction, condensed per element), which removes the parasitic shear of the bilinear Q4 in
  in-plane (chordwise) bending.
* optional leading-edge spar: Hermite beam on the LE nodes' (w, w_y) (flapwise bending),
  (w_x, w_xy) (torsion: the section rotation about the span is w_x) and linear axial on v;
  conforming with the BFS edge interpolation.

``exudyn.FEM.FEMinterface`` accepts 3-DOF position nodes only, so :func:`condense` statically
(Guyan) condenses the slopes w_x, w_y, w_xy onto the translations. The slopes of the root
nodes are not condensed but set to zero (a clamped root: w = 0 along the edge implies w_x =
w_xy = 0, and w_y = 0 is the clamp), so that fixing the root translations (the Craig-Bampton
interface) clamps the plate exactly.

Global DOF order of the uncondensed model: per node [u, v, w, w_x, w_y, w_xy]; node
``k = i_span * (n_chord + 1) + j_chord``. SI units.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

DOF_PER_NODE = 6  # u, v, w, w_x, w_y, w_xy

_G4 = np.polynomial.legendre.leggauss(4)
_G2 = np.polynomial.legendre.leggauss(2)


@dataclass(frozen=True)
class PlateMesh:
    """Structured rectangular grid; ``nodes`` (n, 3) at z = 0, x chord, y span (>= 0)."""

    chord: float
    span: float
    n_chord: int
    n_span: int

    @property
    def n_nodes(self) -> int:
        return (self.n_chord + 1) * (self.n_span + 1)

    @property
    def nodes(self) -> np.ndarray:
        x = np.linspace(0.0, self.chord, self.n_chord + 1)
        y = np.linspace(0.0, self.span, self.n_span + 1)
        X, Y = np.meshgrid(x, y)  # row = span index
        return np.column_stack([X.ravel(), Y.ravel(), np.zeros(X.size)])

    def node(self, i_span, j_chord):
        return np.asarray(i_span) * (self.n_chord + 1) + np.asarray(j_chord)

    @property
    def root_nodes(self) -> np.ndarray:
        return self.node(0, np.arange(self.n_chord + 1))

    @property
    def le_nodes(self) -> np.ndarray:
        """Leading-edge nodes, root to tip."""
        return self.node(np.arange(self.n_span + 1), 0)

    @property
    def te_nodes(self) -> np.ndarray:
        return self.node(np.arange(self.n_span + 1), self.n_chord)

    @property
    def elements(self) -> np.ndarray:
        """(ne, 4) node numbers, counter-clockwise from (x0, y0): (0,0), (a,0), (a,b), (0,b)."""
        i, j = np.meshgrid(np.arange(self.n_span), np.arange(self.n_chord), indexing="ij")
        i, j = i.ravel(), j.ravel()
        return np.column_stack([self.node(i, j), self.node(i, j + 1), self.node(i + 1, j + 1), self.node(i + 1, j)])


# --------------------------------------------------------------------------------------------
# 1-D Hermite cubics on [0, h] (value/slope at both ends) and their derivatives


def _hermite(xi, h):
    """Rows: H_v0, H_s0, H_v1, H_s1 at xi in [0, 1]; returns (H, dH/dx, d2H/dx2)."""
    H = np.array([1 - 3 * xi ** 2 + 2 * xi ** 3, h * (xi - 2 * xi ** 2 + xi ** 3),
                  3 * xi ** 2 - 2 * xi ** 3, h * (-xi ** 2 + xi ** 3)])
    dH = np.array([-6 * xi + 6 * xi ** 2, h * (1 - 4 * xi + 3 * xi ** 2), 6 * xi - 6 * xi ** 2,
                   h * (-2 * xi + 3 * xi ** 2)]) / h
    d2H = np.array([-6 + 12 * xi, h * (-4 + 6 * xi), 6 - 12 * xi, h * (-2 + 6 * xi)]) / h ** 2
    return H, dH, d2H


# element node corners (xi, eta) in [0,1]^2 in the element's node order
_CORNERS = ((0, 0), (1, 0), (1, 1), (0, 1))


def bfs_element(a: float, b: float, d: float, nu: float, rho_t: float, d66=None):
    """BFS plate bending rectangle a (x) by b (y): (K 16x16, M 16x16).

    DOFs per node (w, w_x, w_y, w_xy), nodes in ``PlateMesh.elements`` order. Kirchhoff
    energy U = 1/2 int k^T D k dA, k = (w_xx, w_yy, 2 w_xy), D = d [[1,nu,0],[nu,1,0],[0,0,(1-nu)/2]];
    consistent mass rho t int N N^T dA (translational inertia only; thin plate). 4x4 Gauss is
    exact for both (bicubic shape functions). ``d66``: twisting rigidity G t^3/12 of a plate whose
    shear modulus is not E/(2(1+nu)) (balsa); default the isotropic d (1-nu)/2.
    """
    Dm = d * np.array([[1, nu, 0], [nu, 1, 0], [0, 0, (1 - nu) / 2]])
    if d66 is not None:
        Dm[2, 2] = d66
    K = np.zeros((16, 16))
    M = np.zeros((16, 16))
    pts, wts = (_G4[0] + 1) / 2, _G4[1] / 2
    for xi, wx in zip(pts, wts):
        Hx, dHx, d2Hx = _hermite(xi, a)
        for eta, wy in zip(pts, wts):
            Hy, dHy, d2Hy = _hermite(eta, b)
            N = np.zeros(16)
            B = np.zeros((3, 16))
            for k, (cx, cy) in enumerate(_CORNERS):
                ix, iy = (0, 1) if cx == 0 else (2, 3)  # (value, slope) index in x
                jy, jy2 = (0, 1) if cy == 0 else (2, 3)
                # (w, w_x, w_y, w_xy) <-> (Hv Hv, Hs Hv, Hv Hs, Hs Hs)
                combos = ((ix, jy), (iy, jy), (ix, jy2), (iy, jy2))
                for m, (px, py) in enumerate(combos):
                    c = 4 * k + m
                    N[c] = Hx[px] * Hy[py]
                    B[0, c] = d2Hx[px] * Hy[py]
                    B[1, c] = Hx[px] * d2Hy[py]
                    B[2, c] = 2 * dHx[px] * dHy[py]
            w = wx * wy * a * b
            K += w * B.T @ Dm @ B
            M += w * rho_t * np.outer(N, N)
    return K, M


def membrane_element(a: float, b: float, e: float, nu: float, t: float, rho: float, g=None):
    """QM6 membrane rectangle a by b: (K 8x8, M 8x8), DOFs (u, v) per node.

    Bilinear Q4 plus incompatible modes (1 - xi^2), (1 - eta^2) in u and v (Wilson-Taylor),
    condensed statically per element; plane stress; consistent bilinear mass. ``g``: in-plane
    shear modulus if not the isotropic E/(2(1+nu)).
    """
    C = e / (1 - nu ** 2) * np.array([[1, nu, 0], [nu, 1, 0], [0, 0, (1 - nu) / 2]])
    if g is not None:
        C[2, 2] = g
    sx = np.array([-1, 1, 1, -1.0])
    sy = np.array([-1, -1, 1, 1.0])
    K = np.zeros((12, 12))
    M = np.zeros((8, 8))
    for xi, wx in zip(*_G2):
        for eta, wy in zip(*_G2):
            N = 0.25 * (1 + sx * xi) * (1 + sy * eta)
            dNx = 0.25 * sx * (1 + sy * eta) * 2 / a
            dNy = 0.25 * sy * (1 + sx * xi) * 2 / b
            # bubbles: P1 = 1 - xi^2, P2 = 1 - eta^2
            dP = np.array([[-2 * xi * 2 / a, 0.0], [0.0, -2 * eta * 2 / b]])  # rows P1,P2; cols d/dx,d/dy
            B = np.zeros((3, 12))
            B[0, 0:8:2] = dNx
            B[1, 1:8:2] = dNy
            B[2, 0:8:2] = dNy
            B[2, 1:8:2] = dNx
            for m in range(2):  # alpha_u,m at 8+m, alpha_v,m at 10+m
                B[0, 8 + m] = dP[m, 0]
                B[2, 8 + m] = dP[m, 1]
                B[1, 10 + m] = dP[m, 1]
                B[2, 10 + m] = dP[m, 0]
            w = wx * wy * a * b / 4
            K += w * t * B.T @ C @ B
            Nm = np.zeros((2, 8))
            Nm[0, 0::2] = N
            Nm[1, 1::2] = N
            M += w * rho * t * Nm.T @ Nm
    Kc = K[:8, :8] - K[:8, 8:] @ np.linalg.solve(K[8:, 8:], K[8:, :8])
    return Kc, M


def spar_element(h: float, ei: float, gj: float, ea: float, m_per_len: float):
    """LE spar segment of length h on the DOFs of its two nodes.

    Returns (K, M) as dicts over local DOF names per node: flapwise Hermite beam on (w, w_y),
    torsion with the section rotation phi = w_x interpolated as Hermite in (w_x, w_xy)
    (phi_y = w_xy at the nodes; conforming with the BFS edge), axial on v (linear).
    Mass: consistent Hermite translational mass on (w, w_y) (rotary inertia neglected).
    """
    kb = ei / h ** 3 * np.array([[12, 6 * h, -12, 6 * h], [6 * h, 4 * h * h, -6 * h, 2 * h * h],
                                 [-12, -6 * h, 12, -6 * h], [6 * h, 2 * h * h, -6 * h, 4 * h * h]])
    # Torsion energy 1/2 GJ int phi_y^2 with Hermite phi in (phi, phi_y): the same matrix shape
    # as a tension-string with Hermite interpolation: GJ/(30 h) [[36,3h,-36,3h],...].
    kt = gj / (30 * h) * np.array([[36, 3 * h, -36, 3 * h], [3 * h, 4 * h * h, -3 * h, -h * h],
                                   [-36, -3 * h, 36, -3 * h], [3 * h, -h * h, -3 * h, 4 * h * h]])
    ka = ea / h * np.array([[1, -1], [-1, 1.0]])
    mb = m_per_len * h / 420 * np.array([[156, 22 * h, 54, -13 * h], [22 * h, 4 * h * h, 13 * h, -3 * h * h],
                                         [54, 13 * h, 156, -22 * h], [-13 * h, -3 * h * h, -22 * h, 4 * h * h]])
    return kb, kt, ka, mb


# --------------------------------------------------------------------------------------------
# Assembly


def _scatter(rows, cols, vals, n):
    return sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)).tocsr()


def assemble(mesh: PlateMesh, *, e: float, nu: float, t: float, rho: float, spar=None, g=None):
    """Global (K, M) of the free plate, sparse, DOF order per node [u, v, w, w_x, w_y, w_xy].

    ``spar``: None or a dict with ``ei, gj, ea, mass_per_length`` of the LE spar. ``g``: shear
    modulus (twisting and in-plane shear) when it is not the isotropic E/(2(1+nu)).
    """
    a, b = mesh.chord / mesh.n_chord, mesh.span / mesh.n_span
    kb, mb = bfs_element(a, b, e * t ** 3 / (12 * (1 - nu ** 2)), nu, rho * t,
                         d66=None if g is None else g * t ** 3 / 12)
    km, mm = membrane_element(a, b, e, nu, t, rho, g=g)
    el = mesh.elements
    n = mesh.n_nodes * DOF_PER_NODE
    # element DOF maps
    bend = (el[:, :, None] * DOF_PER_NODE + np.array([2, 3, 4, 5])[None, None, :]).reshape(len(el), 16)
    memb = (el[:, :, None] * DOF_PER_NODE + np.array([0, 1])[None, None, :]).reshape(len(el), 8)
    rows, cols, kv, mv = [], [], [], []
    for dofs, ke, me in ((bend, kb, mb), (memb, km, mm)):
        r = np.repeat(dofs, dofs.shape[1], axis=1).ravel()
        c = np.tile(dofs, (1, dofs.shape[1])).ravel()
        rows.append(r)
        cols.append(c)
        kv.append(np.tile(ke.ravel(), len(el)))
        mv.append(np.tile(me.ravel(), len(el)))
    if spar is not None:
        kbs, kts, kas, mbs = spar_element(b, spar["ei"], spar["gj"], spar["ea"], spar["mass_per_length"])
        le = mesh.le_nodes
        n0, n1 = le[:-1], le[1:]
        for loc, ke, me in (((2, 4), kbs, mbs), ((3, 5), kts, None), ((1,), kas, None)):
            dofs = np.column_stack([n0 * DOF_PER_NODE + loc[0]] + ([n0 * DOF_PER_NODE + loc[1]] if len(loc) > 1 else [])
                                   + [n1 * DOF_PER_NODE + loc[0]] + ([n1 * DOF_PER_NODE + loc[1]] if len(loc) > 1 else []))
            r = np.repeat(dofs, dofs.shape[1], axis=1).ravel()
            c = np.tile(dofs, (1, dofs.shape[1])).ravel()
            rows.append(r)
            cols.append(c)
            kv.append(np.tile(ke.ravel(), len(n0)))
            mv.append(np.tile((me if me is not None else 0 * ke).ravel(), len(n0)))
        # the spar's translational mass in u and v (lumped: the in-plane inertia hardly matters)
        for loc in (0, 1):
            m_node = np.full(len(le), spar["mass_per_length"] * b)
            m_node[[0, -1]] *= 0.5
            rows.append(le * DOF_PER_NODE + loc)
            cols.append(le * DOF_PER_NODE + loc)
            kv.append(0 * m_node)
            mv.append(m_node)
    K = _scatter(rows, cols, kv, n)
    M = _scatter(rows, cols, mv, n)
    return K, M


@dataclass(frozen=True)
class CondensedPlate:
    """Position-node model: (3n x 3n) ``K`` (Guyan-condensed) and ``M``, DOFs interleaved xyz.

    ``M`` is the isotropic mass kron(M_w, I3) built from the condensed out-of-plane mass M_w:
    exudyn's FFRF terms assume the same mass distribution in x, y and z (Mtt diagonal, inertia
    = xRef~^T M xRef~), and M_w is exact for the rigid-body (linear) fields, so the mass, centre of
    mass and inertia tensor of the wing are exact. ``T`` maps condensed w to the full bending
    DOFs (for recovering slopes), ``M_w`` is the scalar mass matrix.
    """

    mesh: PlateMesh
    K: sp.csr_matrix
    M: sp.csr_matrix
    M_w: np.ndarray


def condense(mesh: PlateMesh, K, M, *, clamp_root: bool = True) -> CondensedPlate:
    """Guyan-condense the slopes (w_x, w_y, w_xy) onto the translations (u, v, w).

    With ``clamp_root`` the root nodes' slopes are set to zero instead of condensed in the
    stiffness (see module docstring); the mass is always condensed with the free plate's static
    shapes (exact rigid-body inertia). Dense linear algebra: the wing models have at most a few hundred nodes.
    """
    nn = mesh.n_nodes
    K = sp.csr_matrix(K)
    M = sp.csr_matrix(M)
    dof = np.arange(nn * DOF_PER_NODE).reshape(nn, DOF_PER_NODE)
    master = dof[:, :3].ravel()  # interleaved u, v, w per node
    slaves_nodes = np.setdiff1d(np.arange(nn), mesh.root_nodes) if clamp_root else np.arange(nn)
    slave = dof[slaves_nodes, 3:].ravel()
    Kmm = K[master][:, master].toarray()
    Kms = K[master][:, slave].toarray()
    Kss = K[slave][:, slave].toarray()
    X = sla.cho_solve(sla.cho_factor(Kss), Kms.T)  # Kss^-1 Ksm
    Kc = Kmm - Kms @ X
    Kc = 0.5 * (Kc + Kc.T)
    # Mass: full bending vector q_b = [w; s] = [I; -X_w] w (slopes from the static condensation)
    w_dofs = dof[:, 2]
    wcols = np.arange(nn) * 3 + 2  # position of w in the master vector
    if clamp_root:
        # Mass from the free-plate condensation: exact for the linear (rigid-body) w fields, so
        # the FFRF body's inertia tensor is exact; the clamped-root shapes differ from the free
        # ones only in the first element row, where the clamped modes hardly move.
        slave_m = dof[:, 3:].ravel()
        Xm = sla.cho_solve(sla.cho_factor(K[slave_m][:, slave_m].toarray()), K[slave_m][:, w_dofs].toarray())
    else:
        slave_m, Xm = slave, X[:, wcols]
    Mww = M[w_dofs][:, w_dofs].toarray()
    Mws = M[w_dofs][:, slave_m].toarray()
    Mss = M[slave_m][:, slave_m].toarray()
    Mw = Mww - Mws @ Xm - Xm.T @ Mws.T + Xm.T @ Mss @ Xm
    Mw = 0.5 * (Mw + Mw.T)
    Mc = np.kron(Mw, np.eye(3))
    return CondensedPlate(mesh=mesh, K=sp.csr_matrix(Kc), M=sp.csr_matrix(Mc), M_w=Mw)


def clamped_eigen(K, M, fixed_dofs, n: int):
    """Lowest ``n`` eigenpairs (Hz, vectors in the full DOF space) with ``fixed_dofs`` removed."""
    K = sp.csr_matrix(K)
    M = sp.csr_matrix(M)
    free = np.setdiff1d(np.arange(K.shape[0]), fixed_dofs)
    Kf = K[free][:, free].toarray()
    Mf = M[free][:, free].toarray()
    lam, V = sla.eigh(Kf, Mf, subset_by_index=[0, n - 1])
    X = np.zeros((K.shape[0], n))
    X[free] = V
    return np.sqrt(np.maximum(lam, 0.0)) / (2 * np.pi), X


def root_clamp_dofs(mesh: PlateMesh) -> np.ndarray:
    """All six DOFs of the root nodes (uncondensed model): the clamped root edge."""
    return (mesh.root_nodes[:, None] * DOF_PER_NODE + np.arange(DOF_PER_NODE)[None, :]).ravel()


def edge_shares(n: int) -> np.ndarray:
    """Trapezoidal shares of an edge total on the edge's n + 1 nodes (they sum to 1)."""
    s = np.array([1.0] + [2.0] * (n - 1) + [1.0])
    return s / s.sum()


def tip_torsional_stiffness(mesh: PlateMesh, *, e: float, nu: float, t: float, rho: float) -> float:
    """Tip torque / tip twist (N m / rad) of the root-clamped linear plate (BFS + membrane):
    a unit torque about the span axis as moments on the tip nodes' w_x in trapezoidal shares (a
    rotation theta about +y is w_x = -theta), the twist from the tip LE and TE deflections.
    The small-angle reference of the ANCF plate's torsion (trapeze stiffening, issue 13)."""
    import scipy.sparse.linalg as spla

    K, _ = assemble(mesh, e=e, nu=nu, t=t, rho=rho)
    n = DOF_PER_NODE
    f = np.zeros(n * mesh.n_nodes)
    for j, s in enumerate(edge_shares(mesh.n_chord)):
        f[n * mesh.node(mesh.n_span, j) + 3] = -s
    free = np.setdiff1d(np.arange(f.size), root_clamp_dofs(mesh))
    u = np.zeros_like(f)
    u[free] = spla.spsolve(K.tocsc()[free][:, free], f[free])
    le, te = mesh.le_nodes[-1], mesh.te_nodes[-1]
    return 1.0 / ((u[n * le + 2] - u[n * te + 2]) / mesh.chord)
