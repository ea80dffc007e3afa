"""``structure.model = "ancf"``: the wing as a geometrically nonlinear ANCF Kirchhoff plate.

The large-deformation reference of the other wing models (issue 13): Exudyn's
``ObjectANCFThinPlate`` (4 ``NodePointSlope12`` nodes: position and the two in-plane slopes, 36
absolute coordinates per element; exudyn-notes 9.2) on a ``structure.ancf.span_elements x
structure.ancf.chord_elements`` grid of the planform, clamped to the root body node by node.
Nothing is linearized: membrane strains and curvatures are those of the current configuration,
so the plate stiffens under twist (the trapeze effect) and bends, twists and cambers by any
amount. A leading-edge spar (``wing.structure.spar``) is a chain of geometrically exact beam
elements on the LE line (:mod:`exuflap.rig.wings.ancf_spar`), its nodes tied to the LE plate
nodes.

Sections. The element has no rotation output; a strip's frame comes from points. Along an
element edge the plate's position is the cubic Hermite interpolation of the edge nodes'
positions and tangential slopes (checked against Exudyn's own Position output to round-off),
so the strips' LE and TE points (and their span tangents) are one product of fixed Hermite
rows with the LE / TE nodes' coordinates, for q, q_t and q_tt alike. ``e_c`` runs along TE - LE
(the deformed chord line: the plate may camber), ``e_n`` is normal to it and the span tangent
(:func:`exuflap.aero.sections.sections_from_rows`, as the ffrf wing).

Loads. Each strip's LE and TE forces are ``LoadForceVector`` on a ``MarkerBodyPosition`` of
the element at that point (unit coordinates, Exudyn's own shape functions: work-equivalent and
the same points the section state reads).

Solver. The plate's Jacobian is Exudyn's numerical one (most of the cost). At the project's
1/256 s modified Newton fails (the plate turns ~3 deg per step and its absolute coordinates'
membrane forces swing with the rotation) and full Newton needs a fresh Jacobian at every
iteration; at 1/1024 s modified Newton keeps its Jacobian over several steps: the model's
``solver_defaults`` step (docs/validation.md section 9 has the measured alternatives). Exudyn
computes no load Jacobians, so for a skin not much heavier than the air it moves (apparent
mass rho pi c^2 / 4 per span, Eq. 2) Newton would contract only by the mass ratio per
iteration: such wings get the spar model's remedy, an ObjectGenericODE2 on the edge nodes whose
mass and damping matrices carry the apparent mass and circulatory damping (rho pi U c) of every
strip on its mid-chord normal motion, with ``M q_tt + D q_t`` of the current iterate in its force
vector (they cancel in every residual; only the iteration matrix gains them).

Mass, momentum and energies use the constant ANCF mass matrix ``M`` (read once from Exudyn):
``sum m a = T^T M q_tt`` and ``sum m r = T^T M q`` with ``T`` the rigid translations of the
absolute coordinates (positions move, slopes do not), kinetic energy ``q_t^T M q_t / 2``.
"""
from __future__ import annotations

import functools
import math
from types import MappingProxyType

import numpy as np

from ...aero.sections import SectionState, row_cross, sections_from_rows
from ...errors import UserError
from ...threads import one_blas_thread
from .. import joints
from .base import (PLATE_COLOR, PROCESS_BYTES, WingModel, newton_damping_factor, sparse_container,
                   stiffness_damping_beta, strip_widths)
from .modes import mode_list
from .section import euler_bernoulli_frequencies, spar_tube

# coordinates of a NodePointSlope12 node: position, slope along x (chord), slope along y (span)
NODE_COORDS = 9
# Measured peak RSS of a run with the 10 x 3 mesh: ~70 MB; the per-element share
# (the system's sparse Jacobian and the element data) is an upper estimate from 10 x 3 .. 20 x 6.
_BYTES_PER_ELEMENT = 400_000
MAX_ELEMENT_ASPECT = 20.0
# The air's apparent mass goes into Newton's matrix for skins lighter than this many times the
# apparent mass per area (rho pi c / 4): measured, the 1.5 mm skin (1.3 x) does not converge
# without it (contraction ~0.8 per iteration); the default 6 mm plate (5.2 x) gains nothing from
# it (7.3 -> 6.8 iterations a step at the same wall time, with the one sparse matrix M + f D;
# 1.5 x slower with the dense M and D blocks of before, docs/validation.md section 9).
ADDED_MASS_RATIO = 3.0


def hermite(s, h):
    """Cubic Hermite weights ``(n0, d0, n1, d1)`` at ``s`` in [0, 1] of an edge of length ``h``
    (position 0, slope 0 x h, position 1, slope 1 x h) and their derivatives by the arc length."""
    s = np.asarray(s, float)
    w = np.stack([1 - 3 * s ** 2 + 2 * s ** 3, (s - 2 * s ** 2 + s ** 3) * h, 3 * s ** 2 - 2 * s ** 3,
                  (-s ** 2 + s ** 3) * h], -1)
    dw = np.stack([(-6 * s + 6 * s ** 2) / h, 1 - 4 * s + 3 * s ** 2, (6 * s - 6 * s ** 2) / h,
                   -2 * s + 3 * s ** 2], -1)
    return w, dw


def edge_rows(stations, y_nodes):
    """(m, 2 (ns+1)) Hermite rows over an edge's node [positions, span slopes] at ``stations``
    (from the root), and their span derivative rows; element index and unit coordinate eta."""
    y = np.asarray(stations, float)
    h = np.diff(y_nodes)
    k = np.clip(np.searchsorted(y_nodes, y, side="right") - 1, 0, len(h) - 1)
    s = np.clip((y - y_nodes[k]) / h[k], 0.0, 1.0)
    w, dw = hermite(s, h[k])
    nn = len(y_nodes)
    W = np.zeros((len(y), 2 * nn))
    D = np.zeros((len(y), 2 * nn))
    r = np.arange(len(y))
    for col, off in ((0, 0), (1, nn), (2, 1), (3, nn + 1)):
        W[r, k + off] = w[:, col]
        D[r, k + off] = dw[:, col]
    return W, D, k, 2.0 * s - 1.0


def plate_law(p):
    """(membrane, bending) 3 x 3 stiffness of the isotropic plate ``p``: E t Db and E t^3/12 Db,
    Db the plane-stress law in (xx, yy, 2 xy)."""
    nu, t, e = p.poisson_ratio, p.thickness_m, p.youngs_modulus_pa
    Db = np.array([[1.0, nu, 0.0], [nu, 1.0, 0.0], [0.0, 0.0, 0.5 * (1.0 - nu)]]) / (1.0 - nu * nu)
    return e * t * Db, e * t ** 3 / 12.0 * Db


def plate_first_frequency(cfg) -> float:
    """The clamped first bending frequency (Hz) of the uniform plate strip, Euler-Bernoulli (the
    frequency the stiffness-proportional damping is matched at)."""
    return float(euler_bernoulli_frequencies(cfg)["bending 1"])


class ANCFWing(WingModel):
    """ANCF thin-plate wing (module docstring). Node grid: ``i`` along the chord (0 = LE),
    ``j`` along the span (0 = root); node ``(i, j)`` is ``nodes[i + j (nc + 1)]`` (Exudyn's
    ShellMesh order); element ``(i, j)`` is ``elements[i + j nc]`` with its unit coordinates
    xi along the chord, eta along the span (outward, for both wings)."""

    name = "ancf"
    size_keys = ("structure.ancf.span_elements", "structure.ancf.chord_elements")
    # 1/1024 s with modified Newton: at the project's 1/256 s modified Newton fails (the plate
    # turns ~3 deg per step, and its membrane forces swing with the rotation), full Newton
    # converges but needs a numerical plate Jacobian (~90 % of the time) at every iteration;
    # four times the steps with the Jacobian kept over several steps cost ~5x less
    # (docs/validation.md section 9, measured table).
    # (solver.jacobian_iterations = 20, solver.jacobian_contractivity = 0.9 keep the Jacobian
    # longer: 0.59 instead of 1.0 Jacobians per step, 7 % less wall time on the fast Exudyn
    # module, but Newton then stops farther from the solution: load cell = aero + inertial to
    # 6e-3 of the peak instead of 1.2e-3; not the default, docs/validation.md section 9)
    # a Jacobian on demand, not at every step (solver.jacobian_update 'auto'): the plate's
    # numerical element Jacobian costs more than the iterations it saves (one cycle: 1801 Newton
    # iterations on demand, 936 every step, 6.4 s against 8.1 s)
    solver_defaults = MappingProxyType({"step_s": 0.0009765625, "jacobian_update": "on-demand"})

    # -- class level ----------------------------------------------------------------------
    @classmethod
    def memory_estimate_bytes(cls, cfg) -> int:
        a = cfg.structure.ancf
        return int(PROCESS_BYTES + 2 * _BYTES_PER_ELEMENT * a.span_elements * a.chord_elements)

    @classmethod
    def check_config(cls, cfg) -> None:
        cls._require_rectangle(cfg, "its plate mesh is a grid of ANCF rectangles")
        if cfg.wing.structure.plate.shear_modulus_pa is not None:
            raise UserError("structure.model 'ancf' takes an isotropic plate (its element has no orthotropic law): "
                            "leave wing.structure.plate.shear_modulus_pa out", key="wing.structure.plate.shear_modulus_pa")
        a = cfg.structure.ancf
        dx, dy = cfg.wing.chord_m / a.chord_elements, cfg.wing.half_span_m / a.span_elements
        ratio = max(dx / dy, dy / dx)
        if ratio > MAX_ELEMENT_ASPECT:
            raise UserError(f"the ANCF plate elements would be {ratio:.3g} times longer than wide ({dy:.3g} m along "
                            f"the span, {dx:.3g} m along the chord); the model takes at most {MAX_ELEMENT_ASPECT:g}: "
                            "choose structure.ancf.span_elements / structure.ancf.chord_elements for elements of "
                            "similar sides", key="structure.ancf.span_elements")

    @classmethod
    def clamped_frequencies(cls, cfg, n: int = 6) -> list:
        """Exudyn ComputeODE2Eigenvalues of the wing on ground, root nodes' coordinates fixed (and
        the spar's root node), in vacuo; labels from the tip LE and TE nodes' motion."""
        import exudyn as exu
        import exudyn.itemInterface as ii

        from .base import mount_root, quiet_exudyn
        from .modes import clamped_ode2_modes

        SC = exu.SystemContainer()
        mbs = SC.AddSystem()
        g = mbs.AddObject(ii.ObjectGround())
        w = cls(mbs, cfg, 1, mount_root(mbs, g, np.eye(4)), [0.0], gravity=False, newton_added_mass=False)
        mbs.Assemble()
        with one_blas_thread():     # a dense eigen-solve of a few hundred coordinates: threads only cost
            if w.spar is None:
                hz, vec = clamped_ode2_modes(mbs, w.clamped_coordinates(mbs), n)
            else:   # the spar's ties are constraints: Exudyn's eigen-solve in their null space, clamps included
                with quiet_exudyn():
                    hz, vec = mbs.ComputeODE2Eigenvalues(numberOfEigenvalues=n, convert2Frequencies=True)
                hz = np.asarray(hz)[:n]
        nc = w.nc
        le = mbs.GetNodeODE2Index(w.nodes[w.node_index(0, w.ns)])
        te = mbs.GetNodeODE2Index(w.nodes[w.node_index(nc, w.ns)])
        meas = []
        for k in range(len(hz)):
            ul, ut = vec[le:le + 3, k], vec[te:te + 3, k]
            meas.append({"bending": abs(ul[2] + ut[2]) / 2, "torsion": abs(ut[2] - ul[2]) / 2,
                         "chordwise": abs(ul[0] + ut[0]) / 2, "axial": abs(ul[1] + ut[1]) / 2})
        return mode_list(hz, meas)

    # -- construction ---------------------------------------------------------------------
    def __init__(self, mbs, cfg, side, mount, strip_y, *, gravity=True, spar=True, newton_added_mass=None):
        super().__init__(mbs, cfg, side, mount, strip_y, gravity=gravity)
        import exudyn as exu
        import exudyn.itemInterface as ii

        a = cfg.structure.ancf
        self.nc, self.ns = nc, ns = a.chord_elements, a.span_elements
        p = cfg.wing.structure.plate
        c, L = self.chord, self.half_span
        self.x_nodes = np.linspace(0.0, c, nc + 1)
        self.y_nodes = y_n = np.linspace(0.0, L, ns + 1)
        p_r, R_r = mount.position0, mount.rotation0
        sx, sy = R_r[:, 0], self.side * R_r[:, 1]
        # node frame in the root frame (slope x, slope y, their normal): diag(1, side, side)
        self.node_in_root = np.diag([1.0, float(self.side), float(self.side)])
        om = mount.angular_velocity0
        self.nodes, self._x0 = [], []
        for j in range(ns + 1):
            for i in range(nc + 1):
                loc = np.array([self.x_nodes[i], self.side * y_n[j], 0.0])
                pt = p_r + R_r @ loc
                v = mount.point_velocity0(pt)
                self.nodes.append(mbs.AddNode(ii.NodePointSlope12(
                    referenceCoordinates=list(pt) + list(sx) + list(sy),
                    initialVelocities=list(v) + list(np.cross(om, sx)) + list(np.cross(om, sy)))))
                self._x0.append(loc)
        self._x0 = np.array(self._x0)
        self.thickness_m = t = p.thickness_m
        Ds, Dk = exu.Matrix3DList(), exu.Matrix3DList()
        for lst, D in zip((Ds, Dk), plate_law(p)):
            lst.Append(D)
        self.f1_estimate_hz = plate_first_frequency(cfg)
        self.beta = stiffness_damping_beta(cfg, self.f1_estimate_hz)
        reduced = 1 if a.integration == "reduced" else 0
        vis = ii.VObjectANCFThinPlate(color=PLATE_COLOR)
        self.elements = []
        for j in range(ns):
            for i in range(nc):
                nn = [self.nodes[self.node_index(i, j)], self.nodes[self.node_index(i + 1, j)],
                      self.nodes[self.node_index(i + 1, j + 1)], self.nodes[self.node_index(i, j + 1)]]
                self.elements.append(mbs.AddObject(ii.ObjectANCFThinPlate(
                    nodeNumbers=nn, thickness=[t], density=p.density_kg_m3, strainCoefficients=Ds,
                    curvatureCoefficients=Dk, stiffnessProportionalDamping=self.beta,
                    useReducedOrderIntegration=reduced, visualization=vis)))
        self.mass_kg = float(p.density_kg_m3 * t * c * L)
        if gravity:
            for el in self.elements:
                mk = mbs.AddMarker(ii.MarkerBodyMass(bodyNumber=el))
                self.gravity_loads.append(mbs.AddLoad(ii.LoadMassProportional(markerNumber=mk,
                                                                              loadVector=[0.0, 0.0, -self.g])))
        # the clamp: every root node tied to the root body in all 6 axes (its position and the
        # frame of its slopes), each joint frame = the node's frame
        self.clamp_joints, self._clamp_in_root = [], []
        for i in range(nc + 1):
            HT = np.eye(4)
            HT[:3, :3] = self.node_in_root
            HT[:3, 3] = self._x0[self.node_index(i, 0)]
            m0 = mbs.AddMarker(ii.MarkerBodyRigid(bodyNumber=mount.body, localHT=mount.local_HT @ HT))
            m1 = mbs.AddMarker(ii.MarkerNodeRigid(nodeNumber=self.nodes[self.node_index(i, 0)]))
            self.clamp_joints.append(mbs.AddObject(ii.ObjectJointGeneric(markerNumbers=[m0, m1], constrainedAxes=[1] * 6)))
            self._clamp_in_root.append(HT)
        self._set_clamp(self.clamp_joints[0], self._clamp_in_root[0])
        self.spar = None
        if spar and spar_tube(cfg.wing.structure.spar) is not None:
            from .ancf_spar import LeadingEdgeSpar

            self.spar = LeadingEdgeSpar(mbs, self, cfg.wing.structure.spar)
            self.mass_kg += self.spar.mass_kg
        # strip points: LE on element column 0 at xi = -1, TE on column nc-1 at xi = +1
        self._W, self._D, k, eta = edge_rows(self.strip_y, y_n)
        self.loads = []
        for which, i_el, xi in (("le", 0, -1.0), ("te", nc - 1, 1.0)):
            for kk, et in zip(k, eta):
                mk = mbs.AddMarker(ii.MarkerBodyPosition(bodyNumber=self.elements[i_el + kk * nc],
                                                         localPosition=[xi, float(et), 0.0]))
                self.loads.append(mbs.AddLoad(ii.LoadForceVector(markerNumber=mk, loadVector=[0.0, 0.0, 0.0])))
        self.le_nodes = [self.nodes[self.node_index(0, j)] for j in range(ns + 1)]
        self.te_nodes = [self.nodes[self.node_index(nc, j)] for j in range(ns + 1)]
        self.items.update(nodes=list(self.nodes), elements=list(self.elements), clamp_joints=list(self.clamp_joints),
                          strip_loads=list(self.loads))
        if self.spar is not None:
            self.items.update(self.spar.items)
        self._mbs = mbs
        self._idx = None
        self._edge_rows_last = None
        self._M = self._TM = None        # the plate's mass matrix and T^T M (_mass_sums), on first use
        # Newton's matrix: the air's apparent mass and circulatory damping (module docstring), for
        # skins not much heavier than the air they move
        rho, c_s = cfg.flow.density_kg_m3, self.strip_chord
        if newton_added_mass is None:
            newton_added_mass = (cfg.aero.model != "none" and p.density_kg_m3 * t
                                 < ADDED_MASS_RATIO * rho * math.pi * float(np.max(c_s)) / 4.0)
        self.load_object = None
        if newton_added_mass:
            nd = NODE_COORDS * 2 * (ns + 1)
            # sparse and empty until the matrices are set: a dense zero square would put all its
            # entries into every Jacobian and mass matrix
            z = sparse_container(np.zeros((nd, nd)))
            self.load_object = mbs.AddObject(ii.ObjectGenericODE2(
                nodeNumbers=self.le_nodes + self.te_nodes, massMatrix=z, stiffnessMatrix=z, dampingMatrix=z,
                forceVector=np.zeros(nd)))
            self.items["load_object"] = self.load_object
            width = strip_widths(self.strip_y, L)
            self._ma = rho * math.pi * c_s * c_s / 4.0 * width
            self._da = rho * math.pi * cfg.flow.speed_m_s * c_s * width
            self._M_newton = self._en_set = self._obj_idx = None
            self._f_newton = newton_damping_factor(cfg.solver)

    def node_index(self, i: int, j: int) -> int:
        """Index in ``nodes`` of grid node ``i`` (chord, 0 = LE) and ``j`` (span, 0 = root)."""
        return i + j * (self.nc + 1)

    def clamped_coordinates(self, mbs) -> list:
        """ODE2 indices fixed by a clamp on ground: the root nodes' (and the spar root node's)."""
        out = []
        for i in range(self.nc + 1):
            i0 = mbs.GetNodeODE2Index(self.nodes[self.node_index(i, 0)])
            out += list(range(i0, i0 + NODE_COORDS))
        if self.spar is not None:
            out += self.spar.clamped_coordinates(mbs)
        return out

    # -- state reads ----------------------------------------------------------------------
    def _index(self, mbs):
        if self._idx is None:     # ODE2 indices exist after Assemble: looked up on first use
            def rows(nodes, off):
                return np.array([[mbs.GetNodeODE2Index(nd) + off + c for c in range(3)] for nd in nodes])
            # edge coordinates [LE positions, LE span slopes, TE positions, TE span slopes]
            self._idx = np.concatenate([rows(self.le_nodes, 0), rows(self.le_nodes, 6),
                                        rows(self.te_nodes, 0), rows(self.te_nodes, 6)])
            self._ref = np.array([np.asarray(mbs.GetNode(nd)["referenceCoordinates"], float)
                                  for nd in self.le_nodes + self.te_nodes])
            ref = self._ref
            nn = self.ns + 1
            self._ref_edge = np.concatenate([ref[:nn, 0:3], ref[:nn, 6:9], ref[nn:, 0:3], ref[nn:, 6:9]])
            self._all_idx = np.array([mbs.GetNodeODE2Index(nd) + c for nd in self.nodes for c in range(NODE_COORDS)])
            self._all_ref = np.concatenate([np.asarray(mbs.GetNode(nd)["referenceCoordinates"], float)
                                            for nd in self.nodes])
        return self._idx

    def _edges(self, mbs, acc=True):
        """(4 (ns+1), 3[, 3]) edge coordinates: absolute positions / slopes, their rates."""
        idx = self._index(mbs)
        sd = mbs.systemData
        q = np.asarray(sd.GetODE2Coordinates())[idx] + self._ref_edge
        qt = np.asarray(sd.GetODE2Coordinates_t())[idx]
        if not acc:
            return q, qt, None
        return q, qt, np.asarray(sd.GetODE2Coordinates_tt())[idx]

    def strip_rows(self, mbs, W=None, D=None):
        """[P, V, A] (3m, 9): LE points, TE points and span tangents (LE + TE) at the strips
        (or at the stations of the rows ``W``, ``D``)."""
        W = self._W if W is None else W
        D = self._D if D is None else D
        q, qt, qtt = self._edges(mbs)
        nn2 = 2 * (self.ns + 1)
        X = np.hstack([q, qt, qtt])                         # (4 (ns+1), 9)
        le, te = X[:nn2], X[nn2:]
        return np.vstack([W @ le, W @ te, D @ (le + te)])

    def section_state(self, mbs) -> SectionState:
        return sections_from_rows([self.strip_rows(mbs)], [self.side])

    def apply_strip_loads(self, mbs, f_le, f_te, *, same_iterate=False):
        """Point loads at the strips' LE and TE points of the elements (Exudyn's shape functions:
        the virtual work of the points the section state reads)."""
        f_le, f_te = self._check_loads(f_le, f_te)
        f = np.concatenate([f_le, f_te])
        for ld, v in zip(self.loads, f.tolist()):
            mbs.SetLoadParameter(ld, "loadVector", v)
        if self.load_object is not None:
            self._added_mass_terms(mbs)

    # -- Newton's matrix: the air's apparent mass and damping ----------------------------------
    def _added_mass_terms(self, mbs):
        """M q_tt + D q_t of the added matrices into the load object's force vector, as
        (M + f D) q_tt with the one matrix M + f D that carries both (base.newton_damping_factor;
        they cancel in the residual: only the iteration matrix gains them); rebuilt when a
        strip's normal has turned more than ~5 deg since they were built."""
        q = self._edges(mbs, acc=False)[0]          # positions only: the rates are the object's own
        nn2 = 2 * (self.ns + 1)
        d = self._W @ (q[nn2:] - q[:nn2])           # TE - LE of the strips
        tan = self._D @ (q[:nn2] + q[nn2:])
        e_n = row_cross(d, tan) * self.side
        e_n /= np.linalg.norm(e_n, axis=1)[:, None]
        if self._en_set is None or np.min(np.einsum("ij,ij->i", e_n, self._en_set)) < 0.996:
            self._set_added_matrices(mbs, e_n)
        sd = mbs.systemData
        qtt_o = np.asarray(sd.GetODE2Coordinates_tt())[self._obj_idx]
        mbs.SetObjectParameter(self.load_object, "forceVector", self._M_newton @ qtt_o)

    def _set_added_matrices(self, mbs, e_n):
        """Apparent mass rho pi c^2/4 and damping rho pi U c per strip width on the normal motion
        of the strip's mid-chord point, in the load object's coordinates (LE nodes, TE nodes)."""
        if self._obj_idx is None:
            self._obj_idx = np.array([mbs.GetNodeODE2Index(nd) + k for nd in self.le_nodes + self.te_nodes
                                      for k in range(NODE_COORDS)])
        nn = self.ns + 1
        G = np.zeros((self.n, 2 * nn, NODE_COORDS))
        for edge in (0, 1):
            G[:, edge * nn:(edge + 1) * nn, 0:3] += 0.5 * self._W[:, :nn, None] * e_n[:, None, :]
            G[:, edge * nn:(edge + 1) * nn, 6:9] += 0.5 * self._W[:, nn:, None] * e_n[:, None, :]
        G = G.reshape(self.n, -1)
        self._en_set = e_n.copy()
        # one mass matrix M + f D for both (base.newton_damping_factor: the same Newton matrix)
        self._M_newton = (G.T * (self._ma + self._f_newton * self._da)) @ G
        mbs.SetObjectParameter(self.load_object, "massMatrix", sparse_container(self._M_newton))

    # -- read-outs --------------------------------------------------------------------------
    def edge_points(self, mbs, y_m=None):
        if y_m is None:
            W = self._W
        else:
            y = np.asarray(y_m, float).reshape(-1)
            last = self._edge_rows_last
            if last is None or last[0].shape != y.shape or np.any(last[0] != y):
                self._edge_rows_last = last = (y.copy(), edge_rows(y, self.y_nodes)[0])
            W = last[1]
        q, _, _ = self._edges(mbs, acc=False)
        nn2 = 2 * (self.ns + 1)
        return W @ q[:nn2], W @ q[nn2:]

    def tip_deflection_m(self, mbs) -> float:
        """Normal deflection of the tip section's mid-chord point in the root frame (m)."""
        p_le, p_te = self.edge_points(mbs, [self.half_span])
        p_r, R_r = self.root_frame(mbs)
        return float((R_r.T @ (0.5 * (p_le[0] + p_te[0]) - p_r))[2])

    def _mass_sums(self, mbs):
        """T^T M (3, n coords) of the wing's plate coordinates (module docstring), once."""
        if self._TM is None:
            self._index(mbs)
            M = plate_mass_matrix(self.cfg.wing, self.cfg.structure)
            T = np.zeros((len(self._all_idx), 3))
            for k in range(len(self.nodes)):
                T[NODE_COORDS * k:NODE_COORDS * k + 3] = np.eye(3)
            self._M = M
            self._TM = T.T @ M
        return self._TM

    def _all(self, mbs, what):
        sd = mbs.systemData
        get = {"q": sd.GetODE2Coordinates, "qt": sd.GetODE2Coordinates_t, "qtt": sd.GetODE2Coordinates_tt}[what]
        return np.asarray(get())[self._all_idx]

    def momentum_rate(self, mbs) -> np.ndarray:
        """sum m a = T^T M q_tt of the plate (+ the spar's)."""
        out = self._mass_sums(mbs) @ self._all(mbs, "qtt")
        if self.spar is not None:
            out = out + self.spar.momentum_rate(mbs)
        return out

    def kinetic_energy(self, mbs) -> float:
        self._mass_sums(mbs)
        qt = self._all(mbs, "qt")
        ke = 0.5 * float(qt @ (self._M @ qt))
        if self.spar is not None:
            ke += self.spar.kinetic_energy(mbs)
        return ke

    def gravitational_energy(self, mbs) -> float:
        """g (T^T M q)_z: the plate's first mass moment (+ the spar's)."""
        r = self._mass_sums(mbs) @ (self._all(mbs, "q") + self._all_ref)
        e = float(self.g * r[2])
        if self.spar is not None:
            e += self.spar.gravitational_energy(mbs)
        return e

    def elastic_energy(self, mbs) -> float:
        """Membrane and bending energy of the plate, 1/2 (eps D_eps eps + kappa D_kappa kappa), at
        the element's own integration points (reduced: membrane Lobatto 3 x 3, bending Gauss
        2 x 2; full: Gauss 5 x 5 for both), so it is the energy the element's forces derive from
        (+ the spar's)."""
        import exudyn as exu

        ot = exu.OutputVariableType
        Ds, Dk = plate_law(self.cfg.wing.structure.plate)
        if self.cfg.structure.ancf.integration == "reduced":
            rule_m = (np.array([-1.0, 0.0, 1.0]), np.array([1.0, 4.0, 1.0]) / 3.0)
            rule_b = (np.array([-1.0, 1.0]) / math.sqrt(3.0), np.array([1.0, 1.0]))
        else:
            rule_m = rule_b = np.polynomial.legendre.leggauss(5)
        area = (self.chord / self.nc) * (self.half_span / self.ns) / 4.0
        U = 0.0
        for el in self.elements:
            for out, D, (xg, wg) in ((ot.StrainLocal, Ds, rule_m), (ot.CurvatureLocal, Dk, rule_b)):
                for a, wa in zip(xg, wg):
                    for b, wb in zip(xg, wg):
                        v = _voigt(mbs.GetObjectOutputBody(el, out, localPosition=[float(a), float(b), 0.0]))
                        U += 0.5 * wa * wb * area * float(v @ D @ v)
        if self.spar is not None:
            U += self.spar.elastic_energy(mbs)
        return U

    def root_load(self, mbs, solver: str = "dynamic"):
        """Force and moment (about the root-frame origin) of all root-node clamps (and the spar's
        root clamp) on the root body (global frame)."""
        p_r, R_r = self.root_frame(mbs)
        f_tot, m_tot = np.zeros(3), np.zeros(3)
        pairs = list(zip(self.clamp_joints, self._clamp_in_root))
        if self.spar is not None:
            pairs.append((self.spar.clamp_joint, self.spar.clamp_in_root))
        for j, HT in pairs:
            Rj = R_r @ HT[:3, :3]
            f = Rj @ joints.force_on(mbs, j, 0, solver)
            m = Rj @ joints.torque_on(mbs, j, 0, solver)
            f_tot += f
            m_tot += m + row_cross(R_r @ HT[:3, 3], f)
        return f_tot, m_tot


def _voigt(v):
    """Exudyn's local strain / curvature output -> (xx, yy, 2 xy) Voigt vector."""
    a = np.asarray(v, float).reshape(-1)
    if a.size == 9:
        a = a.reshape(3, 3)
        return np.array([a[0, 0], a[1, 1], 2.0 * a[0, 1]])
    if a.size == 6:       # Exudyn's 6-vector (xx, yy, zz, yz, xz, xy) of a symmetric tensor
        return np.array([a[0], a[1], 2.0 * a[5]])
    return a[:3]


@functools.lru_cache(maxsize=4)
def plate_mass_matrix(wing, structure) -> np.ndarray:
    """The plate's constant ANCF mass matrix (dense, the wing's node order, 9 coordinates per
    node): Exudyn's, from a copy of the wing on ground (the same for any pose and either side:
    it depends on the element sides only)."""
    import exudyn as exu
    import exudyn.itemInterface as ii

    from ...config import RunConfig
    from .base import mount_root, quiet_exudyn

    cfg = RunConfig(wing=wing, structure=structure)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    g = mbs.AddObject(ii.ObjectGround())
    w = ANCFWing(mbs, cfg, 1, mount_root(mbs, g, np.eye(4)), [0.0], gravity=False, spar=False,
                 newton_added_mass=False)
    mbs.Assemble()
    with quiet_exudyn():
        M = np.asarray(mbs.ComputeLinearizedSystem()[0])
    w._index(mbs)
    return M[np.ix_(w._all_idx, w._all_idx)]
