"""``structure.model = "spar"``: a geometrically exact spar on the leading edge with a rigid rib per node.

The construction of ornithopter wings of this size (issue 12): a tube along the leading edge and a
thin skin behind it that twists with the tube. The spar is a chain of ObjectBeamGeometricallyExact
(``structure.spar_elements``) on NodeRigidBodyRotVecLG nodes along the LE line; on every beam node
sits a second ObjectRigidBody (exudyn-notes 9.1: no joint), the *rib*, carrying the skin of the
node's tributary strip of the planform (its own local chord, centroid at the strip's mid-chord)
and, through its node, the strips' loads.

Section law of the spar model (the beam model keeps its own):

* torsion ``GJ = G_s J_s + G c t^3 / 3`` (tube, thin skin), flapwise ``EI = E_s I_s + D c`` with
  ``D = E t^3 / (12 (1 - nu^2))``; skin = ``wing.structure.plate``, spar = ``wing.structure.spar``;
* in the skin's plane (axial, chordwise shear, edgewise bending) the skin acts with its membrane
  stiffness ``E t c``, ``5/6 G t c``, ``E t c^3 / 12`` beside the tube's ``E_s A_s``,
  ``G_s A_s / 2``, ``E_s I_s``; the axial stiffness enters scaled by :data:`AXIAL_STIFFNESS_FACTOR`;
* the spar's mass is on its axis (beam section), the skin's in the ribs (mid-chord centroid).

Stated limits: the chord stays straight (no camber); the skin carries no spanwise tension from
twisting -- a slack film, not a plate: a twisted plate's stiffening is not in this law (the ANCF
wing's to quantify); the rib inertia is lumped at the nodes (about 1 % in torsion at 10 elements).

Section frame of a strip at any span station ``s``: LE point on the spar axis, hat interpolation
of the node positions; ``e_c`` along the interpolated rib chord lines; TE = LE + c(s) e_c (rigid
chord), moving with the interpolated angular velocity. Strip loads go to the nodes with the same
hat weights as generalized forces -- force ``f_le + f_te`` and moment ``c e_c x f_te`` about the
LE point (the virtual power of the point forces at the LE and TE the section state moves) -- in
one ObjectGenericODE2 per wing (one parameter write per residual).

Newton's matrix: the skin is much lighter than the air it moves (apparent mass rho pi c^2/4, Eq. 2,
about 5 x the film's mass), and Exudyn computes no load Jacobians, so Newton would not converge
on the strip loads' acceleration dependence. The same ObjectGenericODE2 therefore carries mass and
damping matrices -- the coupling's finite-difference derivatives of the strip loads
(``"modal_aero_jacobian"`` on two nodal modes per free node: normal translation and twist), and
before the first of them an analytic estimate (apparent mass at mid-chord, circulatory damping
rho pi U c) that also enters the solver's initial accelerations -- with ``M q_tt + D q_t`` of the
current iterate added to its force vector: they cancel in every residual (the equations are the
structure's under the strip loads), only the iteration matrix gains them. Both go in as one mass
matrix ``M + f D`` (``f = gamma'/beta'`` of the integrator, base.newton_damping_factor) with
``(M + f D) q_tt`` in the force vector: the same Newton matrix from half the sparse entries (the
analytic estimate alone stays two matrices, so that the initial accelerations see the apparent
mass alone).
"""
from __future__ import annotations

import math
from types import MappingProxyType

import numpy as np

from ...aero.sections import SectionState, from_kernel_arrays, row_cross
from ...errors import UserError
from .base import (BATCHED_SECTIONS, LOCAL_MODES, MODAL_AERO_JACOBIAN, PLATE_COLOR, PROCESS_BYTES, WingModel,
                   chord_twist_deg, compiled_kernels, hat_matrix, newton_damping_factor, sparse_container,
                   strip_widths, system_coordinates)
from .le_beam import (add_le_beam, corotating_dampers, elastic_energy, line_kinetic_energy, lumped_masses,
                      node_axes_in_root, root_clamp)
from .modes import clamped_ode2_modes, mode_list
from .section import spar_tube
from .spar_kinematics import rotation_matrices, sections, unit
from .spar_section import chord_at, first_frequency_estimate, section_stiffness, skin_piece

__all__ = ["SparWing", "chord_at", "section_stiffness", "skin_piece"]



class SparWing(WingModel):
    """GE-beam spar on the leading edge with rigid ribs on its nodes (module docstring).

    Node local axes (as the beam model's): x = span outward, y = -side * chord, z = normal.
    Model option ``newton_added_mass``: the analytic apparent mass / damping estimate in Newton's
    matrix before the coupling's derivatives arrive (default: when ``aero.model`` is not 'none';
    it is cancelled only where the strip loads are applied, so a wing that nobody loads is built
    without it).
    """

    name = "spar"
    size_keys = ("structure.spar_elements",)
    capabilities = frozenset({MODAL_AERO_JACOBIAN, BATCHED_SECTIONS, LOCAL_MODES})
    # One Newton solve per step: MST-Stall's dynamic band drives the film wing's torsion (wind-on
    # ~28 Hz) into a limit cycle whose twist rate moves strips in and out of the band, so the
    # regimes of a converged state differ again and again (3.7 solves per step with re-solves
    # allowed). With max_iterations = 1 the coupling takes the regimes once from the second
    # Newton iterate; the limit cycle and the multi-cycle mean load cells are those of the
    # re-solving scheme (docs/validation.md section 7) at a third of its cost, at the project's
    # 1/256 s step.
    solver_defaults = MappingProxyType({"max_iterations": 1})

    # -- class level ----------------------------------------------------------------------
    @classmethod
    def check_config(cls, cfg) -> None:
        """The spar is the straight line x = 0 of the root frame: planforms whose leading edge is
        that line (rectangles, unswept tapered wings, tables with x_le = 0); the ribs take the
        local chord. UserError (key ``wing.planform.kind``) otherwise; and the iterative coupling
        with a single solve a step (key ``solver.max_iterations``)."""
        shape = cfg.wing.shape
        y = np.linspace(0.0, shape.half_span_m, 101)
        if not (shape.has_straight_le and np.all(np.abs(shape.x_le(y)) <= 1e-9 * shape.chord_m)):
            raise UserError(f"structure.model 'spar' takes planforms whose leading edge is the straight, unswept "
                            f"line of its spar (x_le = 0 along the span); planform kind '{shape.kind}' has another "
                            f"leading edge (rectangular, tapered with tip_le_offset_m = 0, or a table with x_le_m = 0 "
                            f"work; structure.model 'rigid' or 'none' take every planform)", key="wing.planform.kind")
        if cfg.solver.coupling == "iterative" and cfg.solver.max_iterations < 2:
            raise UserError("solver.coupling 'iterative' solves every step again with the loads of its converged "
                            "state and needs solver.max_iterations >= 2; the spar model's default is 1 (one solve "
                            "a step, for the implicit coupling): set solver.max_iterations", key="solver.max_iterations")

    @classmethod
    def wing_mass_kg(cls, cfg) -> float:
        """Tube along the span + skin over the planform (kg)."""
        L = cfg.wing.half_span_m
        sp = cfg.wing.structure.spar
        tube = spar_tube(sp)
        m_spar = sp.density_kg_m3 * tube.area * L if tube is not None else 0.0
        return float(m_spar + skin_piece(cfg, 0.0, L, 0.0)[0])

    @classmethod
    def memory_estimate_bytes(cls, cfg) -> int:
        """Nodes, elements, ribs and the dense (6 (ne+1))^2 load-object matrices per wing."""
        ne = cfg.structure.spar_elements
        nd = 6 * (ne + 1)
        return int(PROCESS_BYTES + 2 * (80_000 * (ne + 1) + 6 * 8 * nd * nd))

    @classmethod
    def clamped_frequencies(cls, cfg, n: int = 6) -> list:
        """Exudyn ComputeODE2Eigenvalues of the wing clamped at its root node, in vacuo; labels
        from the tip node's motion (bending: normal translation, torsion: half chord x twist,
        chordwise, axial)."""
        import exudyn as exu
        import exudyn.itemInterface as ii

        from .base import mount_root

        SC = exu.SystemContainer()
        mbs = SC.AddSystem()
        g = mbs.AddObject(ii.ObjectGround())
        w = cls(mbs, cfg, 1, mount_root(mbs, g, np.eye(4)), [0.0], gravity=False, newton_added_mass=False)
        mbs.Assemble()
        hz, vec = clamped_ode2_modes(mbs, [mbs.GetNodeODE2Index(w.nodes[0]) + k for k in range(6)], n)
        i0 = mbs.GetNodeODE2Index(w.nodes[-1])
        meas = []
        for k in range(len(hz)):
            d = w.R_nr.T @ vec[i0:i0 + 3, k]
            phi = vec[i0 + 3:i0 + 6, k]
            meas.append({"axial": abs(d[0]), "chordwise": abs(d[1]), "bending": abs(d[2]),
                         "torsion": abs(phi[0]) * w.chord / 2.0})
        return mode_list(hz, meas)

    # -- construction ---------------------------------------------------------------------
    def __init__(self, mbs, cfg, side, mount, strip_y, *, gravity=True, newton_added_mass=None):
        super().__init__(mbs, cfg, side, mount, strip_y, gravity=gravity)
        import exudyn.graphics as graphics
        import exudyn.itemInterface as ii

        ne, side = cfg.structure.spar_elements, self.side
        L = self.half_span
        sp, p = cfg.wing.structure.spar, cfg.wing.structure.plate
        tube = spar_tube(sp)
        a_s, i_s = (tube.area, tube.second_moment) if tube is not None else (0.0, 0.0)
        self.ne = ne
        self.s_nodes = s_n = np.linspace(0.0, L, ne + 1)
        self.h = h = np.diff(s_n)
        self.R_nr = R_nr = node_axes_in_root(side)
        self.K6 = K6 = section_stiffness(cfg, chord_at(cfg, 0.5 * (s_n[1:] + s_n[:-1])))
        self.mass_per_length_spar = ms = sp.density_kg_m3 * a_s
        ro = 0.5 * (tube.outer_diameter if tube is not None else p.thickness_m)   # drawn by Exudyn
        self.nodes, self.elements, self.markers = add_le_beam(
            mbs, mount, side, s_n, K6, ms, sp.density_kg_m3 * np.diag([2.0 * i_s, i_s, i_s]), ro)
        # ribs: the skin over each node's tributary strip [mid(k-1, k), mid(k, k+1)], drawn as a
        # thin plate of that strip
        edges = np.concatenate([[0.0], 0.5 * (s_n[1:] + s_n[:-1]), [L]])
        P = np.diag([1.0, float(side), 1.0])
        self.ribs, rm, rc, rJ = [], [], [], []
        for k, nd in enumerate(self.nodes):
            m, s1, Q = skin_piece(cfg, edges[k], edges[k + 1], s_n[k])
            Qr = P @ Q @ P
            J = R_nr.T @ (np.trace(Qr) * np.eye(3) - Qr) @ R_nr      # about the node, node axes
            com = R_nr.T @ (P @ s1) / m
            ck = float(chord_at(cfg, s_n[k]))
            plate = graphics.Brick(centerPoint=list(R_nr.T @ np.array([ck / 2.0, side * (0.5 * (edges[k] + edges[k + 1]) - s_n[k]), 0.0])),
                                   size=[edges[k + 1] - edges[k], ck, max(p.thickness_m, 1e-4)], color=PLATE_COLOR)
            self.ribs.append(mbs.AddObject(ii.ObjectRigidBody(
                nodeNumber=nd, mass=m, inertia=[J[0, 0], J[1, 1], J[2, 2], J[1, 2], J[0, 2], J[0, 1]],
                centerOfMass=list(com), visualization=ii.VObjectRigidBody(graphicsData=[plate]))))
            rm.append(m), rc.append(com), rJ.append(J)
        self.rib_m, self.rib_com, self.rib_J = np.array(rm), np.array(rc), np.array(rJ)
        # the spar's mass lumped at the nodes (momentum and energy read-outs, weight)
        self.m_node, self.J_node = lumped_masses(h, ms, sp.density_kg_m3 * np.array([2.0 * i_s, i_s, i_s]))
        self.mass_kg = float(self.m_node.sum() + self.rib_m.sum())
        # the section damping as co-rotating dampers (le_beam.corotating_dampers)
        self.beta = 0.0
        if cfg.structure.damping_ratio > 0.0:
            self.beta = 2.0 * cfg.structure.damping_ratio / (2.0 * math.pi * first_frequency_estimate(cfg))
        self.dampers = corotating_dampers(mbs, self.markers, K6, h, self.beta)
        if gravity:
            g = self.g
            for mk, mi in zip(self.markers, self.m_node):
                if mi > 0.0:
                    self.gravity_loads.append(mbs.AddLoad(ii.LoadForceVector(markerNumber=mk, loadVector=[0.0, 0.0, -mi * g])))
            for rb in self.ribs:
                mm = mbs.AddMarker(ii.MarkerBodyMass(bodyNumber=rb))
                self.gravity_loads.append(mbs.AddLoad(ii.LoadMassProportional(markerNumber=mm, loadVector=[0.0, 0.0, -g])))
        # strips: hat weights on the nodes, local chords, tributary widths
        self._Wb = hat_matrix(self.strip_y, s_n)
        self._Wb_T = self._Wb.T.copy()
        # self.strip_chord (WingModel): the planform's chords of the strips the loads are for
        self.strip_width = strip_widths(self.strip_y, L)
        # the load object: strip loads as generalized forces + Newton-matrix terms (docstring)
        self._nd = nd6 = 6 * (ne + 1)
        z = np.zeros((nd6, nd6))
        self.load_object = mbs.AddObject(ii.ObjectGenericODE2(nodeNumbers=list(self.nodes), massMatrix=sparse_container(z),
                                                             stiffnessMatrix=sparse_container(z),
                                                             dampingMatrix=sparse_container(z),
                                                             forceVector=np.zeros(nd6)))
        self._mbs = mbs
        self._Ma = self._Da = self._M_newton = self._D_newton = None
        self._f_newton = newton_damping_factor(cfg.solver)
        joint, joint_in_root, m0 = root_clamp(mbs, mount, R_nr, self.markers[0])
        self._set_clamp(joint, joint_in_root)
        self.items.update(nodes=list(self.nodes), elements=list(self.elements), ribs=list(self.ribs),
                          markers=list(self.markers), dampers=list(self.dampers), load_object=self.load_object,
                          marker_clamp=m0)
        self._ref = np.array([mbs.GetNode(nd)["referenceCoordinates"] for nd in self.nodes], float)
        self._idx = None
        self._read_last = self._tip_last = self._edge_rows = None
        self._pack = None               # section_states' stacked indices of the wings (on the first wing)
        # aero.kernel = "compiled": section states and node forces as compiled loops (spar_kernels)
        self._wing_kernels = None
        if compiled_kernels(cfg) is not None:
            from . import spar_kernels

            self._wing_kernels = spar_kernels
        self._tip_chord = float(chord_at(cfg, L))
        if newton_added_mass is None:
            newton_added_mass = cfg.aero.model != "none"
        if newton_added_mass:
            rho = cfg.flow.density_kg_m3
            c = self.strip_chord
            # as two matrices: the solver's initial accelerations see the apparent mass alone
            self._set_matrices(*self._analytic_matrices(rho * math.pi * c * c / 4.0 * self.strip_width,
                                                        rho * math.pi * cfg.flow.speed_m_s * c * self.strip_width),
                               merged=False)

    def _analytic_matrices(self, ma, da):
        """Apparent mass ``ma`` and normal-force damping ``da`` per strip, acting on the normal
        motion of the strip's mid-chord point, in the nodes' coordinates (undeformed wing)."""
        R = np.repeat((self.mount.rotation0 @ self.R_nr)[None], self.ne + 1, 0)
        X = self._Wb @ np.hstack([R[:, :, 1], R[:, :, 2]])
        e_c = unit(-self.side * X[:, 0:3])
        e_n = unit(X[:, 3:6])
        rxn = row_cross(0.5 * self.strip_chord[:, None] * e_c, e_n)      # mid-chord arm x normal
        G = np.einsum("sk,si->ski", self._Wb, np.hstack([e_n, rxn @ R[0]]))   # (strip, node, 6)
        G = G.reshape(self.n, -1)
        return (G.T * ma) @ G, (G.T * da) @ G

    def _set_matrices(self, Ma, Da, *, merged=True):
        # sparse: the dense 6 (ne+1) square would put every zero into each Jacobian and mass
        # matrix (about half of Exudyn's Jacobian time at 10 elements, measured); merged: one
        # matrix M + f D for both (module docstring) and an empty damping matrix
        self._Ma, self._Da = Ma, Da
        self._M_newton, self._D_newton = (Ma + self._f_newton * Da, None) if merged else (Ma, Da)
        mbs = self._mbs
        mbs.SetObjectParameter(self.load_object, "massMatrix", sparse_container(self._M_newton))
        mbs.SetObjectParameter(self.load_object, "dampingMatrix", sparse_container(np.zeros_like(Da) if merged else Da))

    # -- state reads ----------------------------------------------------------------------
    def _index(self, mbs):
        if self._idx is None:   # ODE2 indices exist after Assemble: looked up on first use
            i0 = np.array([mbs.GetNodeODE2Index(nd) for nd in self.nodes])
            self._idx = i0[:, None] + np.arange(6)[None, :]
        return self._idx

    def _nodes_state(self, q, qt, qtt):
        """Node positions, velocities, rotations, angular velocities (and accelerations) from the
        system's coordinate vectors (RotVecLG: rotation = reference + coordinate rotation vector,
        velocity coordinates = body-fixed angular velocity; checked against GetNodeOutput)."""
        ix = self._idx
        qn, qtn = q[ix], qt[ix]
        R = rotation_matrices(self._ref[:, 3:] + qn[:, 3:])
        P = self._ref[:, :3] + qn[:, :3]
        Wg = np.einsum("nij,nj->ni", R, qtn[:, 3:])
        if qtt is None:
            return P, qtn[:, :3], Wg, R, None, None, qtn, None
        qttn = qtt[ix]
        return P, qtn[:, :3], Wg, R, qttn[:, :3], np.einsum("nij,nj->ni", R, qttn[:, 3:]), qtn, qttn

    def _read(self, mbs, acc=True):
        self._index(mbs)
        sd = mbs.systemData
        q = np.asarray(sd.GetODE2Coordinates())
        qt = np.asarray(sd.GetODE2Coordinates_t())
        qtt = np.asarray(sd.GetODE2Coordinates_tt()) if acc else None
        # the read-outs of one output step (momentum, tip, energies) read the same state: the
        # node states are computed once per state
        last = self._read_last
        if (last is not None and np.array_equal(last[0], q) and np.array_equal(last[1], qt)
                and (qtt is None or (last[2] is not None and np.array_equal(last[2], qtt)))):
            return last[3]
        out = self._nodes_state(q, qt, qtt)
        self._read_last = (q, qt, qtt, out)
        return out

    def _section(self, state):
        P, V, Wg, R, A, AL, qtn, qttn = state
        st, frame = sections(P, V, Wg, R, A, AL, self._Wb, float(self.side), self.strip_chord)
        self._iterate = (R, qtn, qttn) + frame
        return st

    def section_state(self, mbs) -> SectionState:
        return self._section(self._read(mbs))

    @classmethod
    def section_states(cls, wings, mbs) -> SectionState:
        """All strips of ``wings`` (spar wings) in one vectorized pass: the system's coordinates
        read once, the nodes of all wings stacked, a block-diagonal interpolation matrix."""
        wings = list(wings)
        key = tuple(id(w) for w in wings)
        pack = wings[0]._pack     # kept by the first wing: lives as long as the wings
        if pack is None or pack[0] != key:
            from scipy.linalg import block_diag

            for w in wings:
                w._index(mbs)
            idx = np.concatenate([w._idx for w in wings])
            ref = np.concatenate([w._ref for w in wings])
            W = block_diag(*[w._Wb for w in wings])
            side = np.concatenate([np.full(w.n, float(w.side)) for w in wings])[:, None]
            chord = np.concatenate([w.strip_chord for w in wings])
            cuts = np.cumsum([0] + [w.ne + 1 for w in wings])
            rows = np.cumsum([0] + [w.n for w in wings])
            wings[0]._pack = pack = (key, idx, ref, W, side, chord, cuts, rows)
        _, idx, ref, W, side, chord, cuts, rows = pack
        if wings[0]._wing_kernels is not None:
            return cls._section_states_compiled(wings, mbs, pack)
        q, qt, qtt = (a[idx] for a in system_coordinates(mbs))
        R = rotation_matrices(ref[:, 3:] + q[:, 3:])
        Wg = np.einsum("nij,nj->ni", R, qt[:, 3:])
        AL = np.einsum("nij,nj->ni", R, qtt[:, 3:])
        st, (e_c, e_n, e_p, om) = sections(ref[:, :3] + q[:, :3], qt[:, :3], Wg, R, qtt[:, :3], AL, W, side, chord)
        for k, w in enumerate(wings):
            a, b, r0, r1 = cuts[k], cuts[k + 1], rows[k], rows[k + 1]
            w._iterate = (R[a:b], qt[a:b], qtt[a:b], e_c[r0:r1], e_n[r0:r1], e_p[r0:r1], om[r0:r1])
        return st

    @staticmethod
    def _section_states_compiled(wings, mbs, pack):
        # section_states' arithmetic in one compiled loop (spar_kernels.sections)
        _, idx, ref, W, side, chord, cuts, rows = pack
        q, qt, qtt = system_coordinates(mbs)
        m = W.shape[0]
        vec, rate, R, frame = np.empty((8, m, 3)), np.empty((2, m)), np.empty((len(idx), 3, 3)), np.empty((4, m, 3))
        wings[0]._wing_kernels.sections(q, qt, qtt, idx, ref, W, side[:, 0], chord, vec, rate, R, frame)
        qt_n, qtt_n = qt[idx], qtt[idx]
        for k, w in enumerate(wings):
            a, b, r0, r1 = cuts[k], cuts[k + 1], rows[k], rows[k + 1]
            w._iterate = (R[a:b], qt_n[a:b], qtt_n[a:b]) + tuple(f[r0:r1] for f in frame)
        return from_kernel_arrays(vec, rate)

    def _generalized_forces(self, f_le, f_te, R, e_c):
        """(6 (ne+1),) node forces (global) and moments (node axes) of the strip point forces."""
        if self._wing_kernels is not None:
            Q = np.empty(6 * (self.ne + 1))
            self._wing_kernels.generalized_forces(f_le, f_te, R, e_c, self.strip_chord, self._Wb_T, Q)
            return Q
        NF = self._Wb_T @ (f_le + f_te)
        NM = self._Wb_T @ row_cross(self.strip_chord[:, None] * e_c, f_te)
        return np.hstack([NF, np.matmul(NM[:, None, :], R)[:, 0, :]]).ravel()

    def apply_strip_loads(self, mbs, f_le, f_te, *, same_iterate=False):
        f_le, f_te = self._check_loads(f_le, f_te)
        if not same_iterate:
            self._section(self._read(mbs))
        R, qtn, qttn, e_c = self._iterate[:4]
        Q = self._generalized_forces(f_le, f_te, R, e_c)
        if self._M_newton is not None:
            Q = Q + self._M_newton @ qttn.ravel()
            if self._D_newton is not None:
                Q = Q + self._D_newton @ qtn.ravel()
        mbs.SetObjectParameter(self.load_object, "forceVector", Q)

    # -- modal aero Jacobian: two modes per free node, normal translation and twist --------
    @property
    def n_modes(self) -> int:
        return 2 * self.ne

    def strip_rows(self, mbs):
        """[P, V, A] (3n, 9) rows of the LE points, TE points and span tangents (side * e_p, its
        rate omega x e_p) from which ``sections_from_rows`` rebuilds this wing's section state."""
        st = self.section_state(mbs)
        R, qtn, qttn, e_c, e_n, e_p, om = self._iterate
        n = self.n
        out = np.zeros((3 * n, 9))
        out[:n] = np.hstack([st.p_le, st.v_le, st.a_le])
        out[n:2 * n] = np.hstack([st.p_te, st.v_te, st.a_te])
        out[2 * n:, 0:3] = self.side * e_p
        out[2 * n:, 3:6] = self.side * row_cross(om, e_p)
        self._rows = (e_c, e_p, om, R[1:, :, 2].copy(), R[1:, :, 0].copy())
        return out

    def mode_row_changes(self, dq):
        """Row changes ``(d_vel, d_acc)`` (n_modes, 3n, 9) when one mode's velocity or
        acceleration moves by ``dq``: mode 2j = normal translation of free node j (along its
        normal), 2j+1 = its twist (about its span axis); the hat weights spread them."""
        e_c, e_p, om, nk, sk = self._rows
        n, ne = self.n, self.ne
        r = self.strip_chord[:, None] * e_c
        w = self._Wb[:, 1:].T[:, :, None] * dq          # (ne, n, 1)
        dn, da = w * nk[:, None, :], w * sk[:, None, :]
        dar = row_cross(da, r[None])
        d_vel = np.zeros((2 * ne, 3 * n, 9))
        d_acc = np.zeros((2 * ne, 3 * n, 9))
        d_acc[0::2, :n, 6:9] = d_acc[0::2, n:2 * n, 6:9] = dn
        d_vel[0::2, :n, 3:6] = d_vel[0::2, n:2 * n, 3:6] = dn
        d_acc[1::2, n:2 * n, 6:9] = dar
        d_vel[1::2, n:2 * n, 3:6] = dar
        d_vel[1::2, n:2 * n, 6:9] = row_cross(da, row_cross(om, r)[None]) + row_cross(om[None], dar)
        d_vel[1::2, 2 * n:, 3:6] = self.side * row_cross(da, e_p[None])
        return d_vel, d_acc

    def modal_force(self, f_le, f_te):
        """Generalized forces of the strip point forces on the modes of :meth:`mode_row_changes`
        (state of the last :meth:`strip_rows`)."""
        return self.modal_forces(f_le, f_te)

    # -- capability "local_modes": each mode moves only the strips of its node's hat ---------
    def mode_reach(self) -> np.ndarray:
        """(n_modes, n_modes) bool: modal force i can depend on mode j (their nodes' hats share a
        strip); the strip loads are local in the span (no lifting line), so the coupling may
        perturb modes that reach no common modal force in one copy."""
        S = (self._Wb[:, 1:] != 0.0).astype(float)        # strips x free nodes
        node = (S.T @ S) > 0.0
        return np.repeat(np.repeat(node, 2, 0), 2, 1)

    def modal_forces(self, f_le, f_te):
        """:meth:`modal_force` of stacked copies: ``f_le, f_te`` (..., n, 3) -> (..., n_modes)."""
        e_c, e_p, om, nk, sk = self._rows
        W = self._Wb_T[1:]
        NF = np.matmul(W, f_le + f_te)
        NM = np.matmul(W, row_cross(self.strip_chord[:, None] * e_c, f_te))
        Q = np.empty(NF.shape[:-2] + (2 * self.ne,))
        Q[..., 0::2] = np.einsum("...ij,ij->...i", NF, nk)
        Q[..., 1::2] = np.einsum("...ij,ij->...i", NM, sk)
        return Q

    def set_aero_matrices(self, M, D):
        """-dQ/dq_tt and -dQ/dq_t on the modes (n_modes^2) into Newton's matrix, in the nodes'
        coordinates (translations global, rotations node-local: mode 2j+1 = local x rotation)."""
        nk = self._rows[3]
        Phi = np.zeros((self._nd, 2 * self.ne))
        for j in range(self.ne):
            Phi[6 * (j + 1):6 * (j + 1) + 3, 2 * j] = nk[j]
            Phi[6 * (j + 1) + 3, 2 * j + 1] = 1.0
        self._set_matrices(Phi @ np.asarray(M, float) @ Phi.T, Phi @ np.asarray(D, float) @ Phi.T)

    # -- read-outs --------------------------------------------------------------------------
    def edge_points(self, mbs, y_m=None):
        if y_m is None:
            W, c = self._Wb, self.strip_chord
        else:
            y = np.asarray(y_m, float).reshape(-1)
            last = self._edge_rows       # the stored states ask for the same stations every step
            if last is None or last[0].shape != y.shape or np.any(last[0] != y):
                self._edge_rows = last = (y.copy(), hat_matrix(y, self.s_nodes), chord_at(self.cfg, y))
            W, c = last[1], last[2]
        P, V, Wg, R, *_ = self._read(mbs, acc=False)
        p_le = W @ P
        return p_le, p_le + c[:, None] * unit(-self.side * (W @ R[:, :, 1]))

    def _tip_in_root(self, mbs):
        state = self._read(mbs, acc=False)
        last = self._tip_last            # deflection and twist of one output step: one read-out
        if last is not None and last[0] is state:
            return last[1]
        P, V, Wg, R, *_ = state
        p_r, R_r = self.root_frame(mbs)
        ec = -self.side * R[-1][:, 1]
        out = (R_r.T @ (P[-1] + 0.5 * self._tip_chord * ec - p_r), R_r.T @ ec)
        self._tip_last = (state, out)
        return out

    def tip_deflection_m(self, mbs) -> float:
        """Normal deflection of the tip section's mid-chord point in the root frame (m)."""
        return float(self._tip_in_root(mbs)[0][2])

    def tip_twist_deg(self, mbs) -> float:
        return chord_twist_deg(self._tip_in_root(mbs)[1])

    def momentum_rate(self, mbs) -> np.ndarray:
        """sum m a: the spar's lumped node masses (the GE beam's mass interpolates the node
        motion linearly, so this is its exact momentum rate) + each rib's m a_cm."""
        P, V, Wg, R, A, AL, *_ = self._read(mbs)
        r = np.einsum("nij,nj->ni", R, self.rib_com)
        return self.m_node @ A + self.rib_m @ (A + row_cross(AL, r) + row_cross(Wg, row_cross(Wg, r)))

    def kinetic_energy(self, mbs) -> float:
        """Spar: m' h/3 (v0^2 + v0.v1 + v1^2) per element (linear interpolation) + lumped rotary
        inertia; ribs: 1/2 m v^2 + m v.(w x r_cm) + 1/2 w.J.w about their node."""
        P, V, Wg, R, *_ = self._read(mbs, acc=False)
        Wl = np.einsum("nji,nj->ni", R, Wg)
        ke = line_kinetic_energy(self.h, self.mass_per_length_spar, self.J_node, V, Wl)
        r = np.einsum("nij,nj->ni", R, self.rib_com)
        ke += float(0.5 * self.rib_m @ np.sum(V * V, 1) + self.rib_m @ np.sum(V * row_cross(Wg, r), 1)
                    + 0.5 * np.einsum("ni,nij,nj->", Wl, self.rib_J, Wl))
        return ke

    def gravitational_energy(self, mbs) -> float:
        """m g z of the spar's node masses and the ribs' centres of mass (the weight loads)."""
        P, V, Wg, R, *_ = self._read(mbs, acc=False)
        r = np.einsum("nij,nj->ni", R, self.rib_com)
        return float(self.g * (self.m_node @ P[:, 2] + self.rib_m @ (P[:, 2] + r[:, 2])))

    def elastic_energy(self, mbs) -> float:
        """Sum over elements of h/2 e^T K6 e (le_beam.elastic_energy)."""
        return elastic_energy(mbs, self.elements, self.h, self.K6)
