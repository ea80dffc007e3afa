"""``structure.model = "ffrf"``: ObjectFFRFreducedOrder from the wing's own plate FE model."""
from __future__ import annotations

import math

import numpy as np

from ...aero.sections import SectionState, row_cross, sections_from_rows
from ...errors import UserError
from ..exudyn_module import argument_checks
from .base import (BATCHED_SECTIONS, MODAL_AERO_JACOBIAN, PLATE_COLOR, PROCESS_BYTES, WingModel, compiled_kernels,
                   hat_weights, skew, sparse_container, stiffness_damping_beta, system_coordinates)
from .ffrf_frame import N_FRAME_MODES, coordinate_map, frame_forces, frame_row_changes
from .ffrf_plate import (BYTES_PER_NODE, DENSE_ARRAYS, FE_MODULES_BYTES, build_plate_model, craig_bampton,
                         fem_interface, plate_model_cached)
from .modes import mode_list, plate_tip_measures

MAX_ELEMENT_ASPECT = 100.0


def _sp_diag(v):
    import scipy.sparse as sps
    return sps.diags(v)


class FFRFWing(WingModel):
    """ObjectFFRFreducedOrder from the wing's own plate FE model (plate_fe), Craig-Bampton reduced.

    Mesh ``structure.span_elements x structure.chord_elements`` (BFS bending + QM6 membrane,
    slopes Guyan-condensed, root slopes clamped); Craig-Bampton with the root-edge nodes as the
    (RBE2) interface, ``structure.modes`` fixed-interface eigenmodes, the rigid-body interface
    modes excluded, so the floating frame *is* the clamped root frame. The clamp therefore
    acts on the floating frame's rigid-body node (MarkerNodeRigid), exactly equivalent to a
    MarkerSuperElementRigid over the root nodes (all modes vanish there) and free of the
    singularity of a rigid marker over the collinear root-edge nodes. The left wing is built
    from the mirrored mesh (y -> -y, stiffness P K P with P = diag(1, -1, 1) per node).
    Sections: LE / TE points interpolated linearly along the plate's LE / TE node lines (strip
    rows W); the strip points follow from the floating frame and the modal coordinates by one
    product with Psi_s = W Psi_edge. Strip loads act at the same points as generalized forces
    (frame force and moment, modal forces Psi_s^T R^T f): the virtual work of point loads at
    those nodes with the same weights. Graphics: the FE surface (Exudyn draws it deformed).
    """

    name = "ffrf"
    size_keys = ("structure.span_elements", "structure.chord_elements")
    capabilities = frozenset({MODAL_AERO_JACOBIAN, BATCHED_SECTIONS})

    # -- class level ----------------------------------------------------------------------
    @staticmethod
    def _mesh_nodes(cfg) -> int:
        return (cfg.structure.span_elements + 1) * (cfg.structure.chord_elements + 1)

    @classmethod
    def memory_estimate_bytes(cls, cfg) -> int:
        """The plate model's dense linear algebra dominates (measured: ffrf_plate)."""
        n = cls._mesh_nodes(cfg)
        return int(PROCESS_BYTES + FE_MODULES_BYTES + DENSE_ARRAYS * (3 * n) ** 2 * 8 + BYTES_PER_NODE * n)

    @classmethod
    def check_config(cls, cfg) -> None:
        cls._require_rectangle(cfg, "its plate mesh is a grid of Bogner-Fox-Schmit rectangles, which "
                                    "cannot follow a tapered, swept or rounded edge")
        st = cfg.structure
        # Element sides: beyond ~100:1 the BFS plate element's stiffness is ill-conditioned (the
        # clamped frequencies leave the 1/L^2 scaling at 930:1 and the condensation's Cholesky
        # fails at 1e4:1; measured with a 0.54 m .. 5.4e5 m half span on the 12 x 4 mesh).
        a = cfg.wing.chord_m / st.chord_elements
        b = cfg.wing.half_span_m / st.span_elements
        ratio = max(a / b, b / a)
        if ratio > MAX_ELEMENT_ASPECT:
            key = "wing.half_span_m" if b > a else "wing.chord_m"
            raise UserError(f"the plate elements would be {ratio:.3g} times longer than wide ({b:.3g} m along the "
                            f"span, {a:.3g} m along the chord); the plate model takes at most "
                            f"{MAX_ELEMENT_ASPECT:g}: check wing.half_span_m and wing.chord_m, or choose "
                            "structure.span_elements / structure.chord_elements for elements of similar sides",
                            key=key)
        free = 3 * (cls._mesh_nodes(cfg) - (st.chord_elements + 1))   # coordinates off the root edge
        if st.modes > free:
            raise UserError(f"{st.modes} modes exceed the {free} free coordinates of the "
                            f"{st.span_elements} x {st.chord_elements} plate mesh; use at most {free} "
                            "or a finer mesh (structure.span_elements, structure.chord_elements)",
                            key="structure.modes")

    @classmethod
    def clamped_frequencies(cls, cfg, n: int = 6) -> list:
        """The Craig-Bampton fixed-interface eigenmodes of the reduced plate model (Exudyn
        FEMinterface.ComputeHurtyCraigBamptonModes) = clamped-root modes of the plate FE model;
        labels from the tip LE and TE nodes' motion."""
        fe = build_plate_model(cfg)
        mesh, cp = fe["mesh"], fe["condensed"]
        fem = fem_interface(mesh.nodes, cp.M, cp.K, mesh.root_nodes)
        craig_bampton(fem, mesh.root_nodes, n)
        hz = np.asarray(fem.GetEigenFrequenciesHz())[:n]
        Psi = fem.modeBasis["matrix"]
        return mode_list(hz, plate_tip_measures(Psi, mesh.le_nodes[-1], mesh.te_nodes[-1], n))

    @classmethod
    def section_states(cls, wings, mbs) -> SectionState:
        """All strips of several ffrf wings in one vectorized pass (``batched_sections``)."""
        kernels = wings[0]._kernels
        coordinates = None if kernels is None else system_coordinates(mbs)   # compiled: read once for all wings
        return sections_from_rows([w.strip_rows(mbs, coordinates) for w in wings], [w.side for w in wings],
                                  compiled=kernels)

    # -- construction ---------------------------------------------------------------------
    def __init__(self, mbs, cfg, side, mount, strip_y, *, gravity=True):
        super().__init__(mbs, cfg, side, mount, strip_y, gravity=gravity)
        import exudyn.itemInterface as ii

        fe = plate_model_cached(cfg.wing, cfg.structure)
        mesh, cp = fe["mesh"], fe["condensed"]
        P = np.tile([1.0, float(self.side), 1.0], mesh.n_nodes)
        Kmir = _sp_diag(P) @ cp.K @ _sp_diag(P)
        pos = mesh.nodes * np.array([1.0, self.side, 1.0])
        fem = fem_interface(pos, cp.M, Kmir.tocsr(), mesh.root_nodes, mesh.elements)
        craig_bampton(fem, mesh.root_nodes, cfg.structure.modes)
        self.fem = fem
        self.freqs_hz = np.asarray(fem.GetEigenFrequenciesHz())
        self.beta = stiffness_damping_beta(cfg, self.freqs_hz[0])
        p_r, R_r = mount.position0, mount.rotation0
        g = [0.0, 0.0, -cfg.structure.gravity_m_s2] if gravity else [0.0, 0.0, 0.0]
        with argument_checks():     # needed under the fast module (exudyn_module.argument_checks)
            d = mbs.CreateFFRFReducedOrderObject(
                name=f"wing{self.side:+d}", femInterface=fem, referencePosition=list(p_r),
                referenceRotationMatrix=R_r, initialVelocity=list(mount.velocity0),
                initialAngularVelocity=list(mount.angular_velocity0), stiffnessProportionalDamping=self.beta,
                gravity=g, color=PLATE_COLOR, showMarkers=False)
        dd = d["FFRFReducedOrderObjectDict"] if "FFRFReducedOrderObjectDict" in d else d
        self.node_rigid, self.node_modal = dd["nRigidBody"], dd["nGenericODE2"]
        self.body = dd["oFFRFreducedOrder"]
        self.mesh = mesh
        self.Psi = fem.modeBasis["matrix"]  # (3n, nm)
        self.x_ref = pos
        self.M_w = cp.M_w
        self.K_red = self.Psi.T @ Kmir @ self.Psi
        self.mass_kg = float(cp.M_w.sum())
        m_frame = mbs.AddMarker(ii.MarkerNodeRigid(nodeNumber=self.node_rigid))
        self._set_clamp(mbs.AddObject(ii.ObjectJointGeneric(markerNumbers=[mount.marker, m_frame],
                                                            constrainedAxes=[1] * 6)), np.eye(4))
        # LE / TE node lines and strip weights along the span
        self.le_nodes, self.te_nodes = mesh.le_nodes, mesh.te_nodes
        self._s_nodes = np.linspace(0.0, mesh.span, mesh.n_span + 1)
        self._edge = np.concatenate([self.le_nodes, self.te_nodes])
        self._rows = (self._edge[:, None] * 3 + np.arange(3)[None, :])  # (2(ns+1), 3)
        self._Psi_edge = self.Psi[self._rows.ravel()].reshape(len(self._edge), 3, -1)
        self._x_edge = pos[self._edge]
        ne = len(self.le_nodes)
        self._ne = ne
        # Interpolation matrices over the edge nodes [LE nodes, TE nodes]: rows = strips.
        # W_le / W_te give the LE / TE points, D the span tangent (LE + TE segment differences).
        # apply_strip_loads uses the same rows (Psi_s): the same weights (virtual work).
        W = self._edge_rows(self.strip_y, tangents=True)
        self._W = W
        n = self.n
        # The strip rows of W applied to the mode shapes once, here: the strip points (and span
        # tangents) in the floating frame are then x_s + Psi_s q, so a residual needs one matrix
        # product Psi_s @ [q, q_t, q_tt] instead of interpolating every edge node's motion.
        nm = self.Psi.shape[1]
        self._x_s = W @ self._x_edge                                           # (3n, 3)
        self._Psi_s = np.einsum("re,ecm->rcm", W, self._Psi_edge).reshape(-1, nm)   # (9n, nm)
        self._w_sum = W.sum(1)[:, None]          # 1 for point rows, 0 for tangent rows
        # Strip loads as generalized forces of the wing's own coordinates (virtual work of the
        # point forces f_i at the strip points x_i = x_s,i + Psi_s,i q of the floating frame):
        # resultant force on the frame node, moment sum (R x_i) x f_i about its origin, and
        # modal forces Q = sum Psi_s,i^T R^T f_i -- exactly what per-node point loads
        # (MarkerSuperElementPosition) would add, in 3 updates per residual instead of one per
        # edge node. The modal forces enter through the force vector of an ObjectGenericODE2
        # on the frame and modal nodes (its matrices: Newton's, set_aero_matrices).
        self.load_frame_force = mbs.AddLoad(ii.LoadForceVector(markerNumber=m_frame, loadVector=[0.0, 0.0, 0.0]))
        self.load_frame_torque = mbs.AddLoad(ii.LoadTorqueVector(markerNumber=m_frame, loadVector=[0.0, 0.0, 0.0]))
        # The object spans the frame node too: its matrices carry the strip loads' derivatives
        # with respect to the floating frame's motion as well (set_aero_matrices), its force
        # vector the modal forces (zero on the frame's coordinates, whose loads are the two above).
        node_type = mbs.GetNode(self.node_rigid)["nodeType"]
        if node_type != "RigidBodyEP":
            raise RuntimeError(f"ffrf wing: frame node of type {node_type}, the aero Jacobian expects Euler parameters")
        self._nf = nf = 7                          # frame node: position + 4 Euler parameters
        self._mbs = mbs
        self._ep_ref = np.asarray(mbs.GetNode(self.node_rigid)["referenceCoordinates"], float)[3:7]
        # empty sparse matrices until set_aero_matrices fills them: dense zeros would enter every
        # mass matrix and Jacobian (the explicit coupling's run took 1.8 x longer with them)
        z = sparse_container(np.zeros((nf + nm, nf + nm)))
        self.modal_force_object = mbs.AddObject(ii.ObjectGenericODE2(
            nodeNumbers=[self.node_rigid, self.node_modal], massMatrix=z, stiffnessMatrix=z, dampingMatrix=z,
            forceVector=np.zeros(nf + nm)))
        self.items.update(node_rigid=self.node_rigid, node_modal=self.node_modal, body=self.body,
                          marker_frame=m_frame, load_frame_force=self.load_frame_force,
                          load_frame_torque=self.load_frame_torque, modal_force_object=self.modal_force_object)
        self._Psi_pts = self._Psi_s[:6 * n]      # (2n*3, nm): LE then TE point rows
        self._x_pts = self._x_s[:2 * n]
        self._M_aero = self._D_aero = None
        self._read = None
        self._frame_state = self._frame_rates = None   # strip_rows: frame origin, R, local omega, rows; coordinate rates
        # aero.kernel = "compiled": the residual path's arithmetic (strip rows, section states, loads)
        # as compiled loops (ffrf_kernels); None: numpy
        self._kernels = compiled_kernels(cfg)
        self._wing_kernels = self._ode2_at = None
        if self._kernels is not None:
            from . import ffrf_kernels

            self._wing_kernels = ffrf_kernels
        self._edge_rows_last = None      # (stations, rows) of the last edge_points(mbs, y_m) call
        # node masses m_i (column sums of M_w) summed for momentum_rate: m, sum m_i x_ref,i,
        # sum m_i Psi_i (3 x modes)
        m = self.M_w.sum(0)
        self._m_sums = (float(m.sum()), m @ self.x_ref, np.einsum("i,icm->cm", m, self.Psi.reshape(len(m), 3, -1)))

    def _edge_rows(self, y, tangents=False):
        """Rows over the edge nodes [LE nodes, TE nodes] that interpolate LE points, TE points
        (and, with ``tangents``, the span tangent: LE + TE segment differences) at stations y."""
        n, ne = len(y), self._ne
        k, w0, w1 = hat_weights(y, self._s_nodes)
        r = np.arange(n)
        W = np.zeros(((3 if tangents else 2) * n, 2 * ne))
        W[r, k], W[r, k + 1] = w0, w1
        W[n + r, ne + k], W[n + r, ne + k + 1] = w0, w1
        if tangents:
            W[2 * n + r, k], W[2 * n + r, k + 1] = -1.0, 1.0
            W[2 * n + r, ne + k], W[2 * n + r, ne + k + 1] = -1.0, 1.0
        return W

    # -- state reads ----------------------------------------------------------------------
    def _frame(self, mbs, acc=True):
        import exudyn as exu

        ot = exu.OutputVariableType
        n = self.node_rigid
        p0 = np.asarray(mbs.GetNodeOutput(n, ot.Position))
        R = np.asarray(mbs.GetNodeOutput(n, ot.RotationMatrix)).reshape(3, 3)
        v0 = np.asarray(mbs.GetNodeOutput(n, ot.Velocity))
        om_l = np.asarray(mbs.GetNodeOutput(n, ot.AngularVelocityLocal))
        q = np.asarray(mbs.GetNodeOutput(self.node_modal, ot.Coordinates))
        qt = np.asarray(mbs.GetNodeOutput(self.node_modal, ot.Coordinates_t))
        if not acc:
            return p0, R, v0, om_l, None, None, q, qt, None
        a0 = np.asarray(mbs.GetNodeOutput(n, ot.Acceleration))
        # the frame's EP node has no local angular acceleration output: the global one, turned.
        # (No try-and-see probe: a caught Exudyn output error stops a solve that runs with the
        # renderer open -- measured, Exudyn 1.13.6 -- so `exuflap run --view` would end early.)
        al_l = self._al_local(mbs, R)
        qtt = np.asarray(mbs.GetNodeOutput(self.node_modal, ot.Coordinates_tt))
        return p0, R, v0, om_l, a0, al_l, q, qt, qtt

    def _al_local(self, mbs, R):
        import exudyn as exu

        return R.T @ np.asarray(mbs.GetNodeOutput(self.node_rigid, exu.OutputVariableType.AngularAcceleration))

    def _edge_kin(self, mbs, acc=True):
        p0, R, v0, om, a0, al, q, qt, qtt = self._frame(mbs, acc)
        x = self._x_edge + self._Psi_edge @ q
        ut = self._Psi_edge @ qt
        wx = row_cross(om, x)
        P = p0 + x @ R.T
        V = v0 + (wx + ut) @ R.T
        A = None
        if acc:
            utt = self._Psi_edge @ qtt
            A = a0 + (row_cross(al, x) + row_cross(om, wx) + 2.0 * row_cross(om, ut) + utt) @ R.T
        return P, V, A

    def strip_rows(self, mbs, coordinates=None):
        """[P, V, A] (3n, 9) of the strip rows of W (LE points, TE points, span tangents), global.

        Same values as ``W @ [P, V, A]`` of the edge nodes (``_edge_kin``), by linearity: local
        x = x_s + Psi_s q, u_t = Psi_s q_t, u_tt = Psi_s q_tt, then with S(w) v = w x v
        P = p0 + R x,  V = v0 + R (S(om) x + u_t),
        A = a0 + R ((S(al) + S(om)^2) x + 2 S(om) u_t + u_tt)   (om, al: frame-local),
        written as one (3n, 9) @ (9, 9) product; p0, v0, a0 enter the point rows only
        (tangent rows have weights summing to 0). The read is kept for
        ``apply_strip_loads(..., same_iterate=True)``, ``mode_row_changes`` and ``modal_forces``.

        ``coordinates``: the system's (q, q_t, q_tt) of this iterate (:func:`system_coordinates`),
        read once for several wings; used by the compiled path (``aero.kernel = "compiled"``),
        which takes the frame's state from them instead of from eleven node outputs.
        """
        if self._wing_kernels is not None:
            return self._strip_rows_compiled(mbs, coordinates)
        import exudyn as exu

        ot = exu.OutputVariableType
        g, nr, nm = mbs.GetNodeOutput, self.node_rigid, self.node_modal
        # frame: origin p0, v0, a0; rotation R; angular velocity / acceleration (global), and
        # the modal coordinates with their rates -- 9 reads per wing and residual (11 once the
        # aero Jacobian is set: the frame's coordinate rates, below)
        p0, v0, a0 = g(nr, ot.Position), g(nr, ot.Velocity), g(nr, ot.Acceleration)
        R = np.reshape(g(nr, ot.RotationMatrix), (3, 3))
        # frame-local angular velocity; the angular acceleration is read global (EP nodes offer
        # no local one) and turned with R^T, as _frame does
        om_l = np.asarray(g(nr, ot.AngularVelocityLocal))
        Sw = skew(om_l)
        Sa = skew(R.T @ g(nr, ot.AngularAcceleration))
        Q = np.array([g(nm, ot.Coordinates), g(nm, ot.Coordinates_t), g(nm, ot.Coordinates_tt)]).T
        self._read = (R, Q)       # this iterate's frame rotation and modal coordinates (apply_strip_loads)
        U = self._Psi_s @ Q                                    # (9n, 3): [point*comp, which]
        X = U.reshape(-1, 3, 3).transpose(0, 2, 1).reshape(-1, 9)   # (3n, [x, u_t, u_tt])
        X[:, 0:3] += self._x_s
        RSw = R @ Sw
        B = np.zeros((9, 9))
        self._last_R, self._last_B = R, B          # for mode_row_changes / modal_forces
        B[0:3, 0:3] = B[3:6, 3:6] = B[6:9, 6:9] = R.T
        B[0:3, 3:6] = RSw.T
        B[0:3, 6:9] = (R @ (Sa + Sw @ Sw)).T
        B[3:6, 6:9] = 2.0 * RSw.T
        out = X @ B
        out += self._w_sum * np.concatenate([p0, v0, a0])[None, :]
        # the frame's origin, rotation and local angular velocity and these rows for the frame
        # modes of mode_row_changes / modal_forces; its coordinate rates for apply_strip_loads
        self._frame_state = (np.asarray(p0), R, om_l, out)
        if self._M_aero is not None:
            self._frame_rates = self._read_frame_rates(mbs)
        return out

    def _strip_rows_compiled(self, mbs, coordinates):
        # strip_rows' arithmetic in one compiled loop (ffrf_kernels.rows_from_coordinates), the
        # frame's state from the system's coordinates as Exudyn's node outputs compute it
        if self._ode2_at is None:           # the coordinates' places are known once assembled
            self._ode2_at = (mbs.GetNodeODE2Index(self.node_rigid), mbs.GetNodeODE2Index(self.node_modal),
                             np.asarray(mbs.GetNode(self.node_rigid)["referenceCoordinates"], float))
        i_f, i_m, ref = self._ode2_at
        q, qt, qtt = coordinates if coordinates is not None else system_coordinates(mbs)
        frame, R, Q = np.empty((5, 3)), np.empty((3, 3)), np.empty((self._Psi_s.shape[1], 3))
        out, B = np.empty((len(self._x_s), 9)), np.empty((9, 9))
        self._wing_kernels.rows_from_coordinates(q, qt, qtt, i_f, i_m, ref, self._Psi_s, self._x_s, self._w_sum,
                                                 frame, R, Q, out, B)
        self._read = (R, Q)
        self._last_R, self._last_B = R, B
        self._frame_state = (frame[0], R, frame[3], out)
        if self._M_aero is not None:
            self._frame_rates = (qt[i_f:i_f + 7], qtt[i_f:i_f + 7])
        return out

    def section_state(self, mbs) -> SectionState:
        return sections_from_rows([self.strip_rows(mbs)], [self.side], compiled=self._kernels)

    def _read_R_Q(self, mbs):
        import exudyn as exu

        ot = exu.OutputVariableType
        g = mbs.GetNodeOutput
        R = np.reshape(g(self.node_rigid, ot.RotationMatrix), (3, 3))
        Qr = np.array([g(self.node_modal, ot.Coordinates), g(self.node_modal, ot.Coordinates_t),
                       g(self.node_modal, ot.Coordinates_tt)]).T
        return R, Qr

    def apply_strip_loads(self, mbs, f_le, f_te, *, same_iterate=False):
        """``same_iterate=True``: the state was read by section_state / section_states for this
        same iterate (the coupling's residual): reuse that read instead of reading again."""
        f_le, f_te = self._check_loads(f_le, f_te)
        same = same_iterate and self._read is not None
        R, Qr = self._read if same else self._read_R_Q(mbs)
        # The aerodynamic load derivatives sit in the object's mass and damping matrices
        # (set_aero_matrices) only for Newton's iteration matrix: the same terms at the current
        # iterate go into the force vector, so the residual is unchanged.
        rates = None if self._M_aero is None else (self._frame_rates if same else self._read_frame_rates(mbs))
        if self._wing_kernels is not None:
            force, torque, Q = np.empty(3), np.empty(3), np.empty(self._nf + Qr.shape[0])
            qt_f, qtt_f = (None, None) if rates is None else (np.asarray(rates[0]), np.asarray(rates[1]))
            self._wing_kernels.strip_loads(f_le, f_te, R, Qr, self._x_pts, self._Psi_pts, self._nf, self._M_aero,
                                           self._D_aero, qt_f, qtt_f, force, torque, Q)
        else:
            # strip points in the frame (current deformation), the forces in frame axes
            x = self._x_pts + (self._Psi_pts @ Qr[:, 0]).reshape(-1, 3)
            f = np.concatenate([f_le, f_te])
            f_loc = f @ R                                   # R^T f_i, row-wise
            C = x.T @ f_loc                                 # sum_i x_i f_i^T: its skew part is sum x_i x f_i
            m_loc = np.array([C[1, 2] - C[2, 1], C[2, 0] - C[0, 2], C[0, 1] - C[1, 0]])
            force, torque = f.sum(0), R @ m_loc
            Q = np.zeros(self._nf + Qr.shape[0])
            Q[self._nf:] = f_loc.ravel() @ self._Psi_pts
            if rates is not None:
                qt_f, qtt_f = rates
                Q += self._M_aero @ np.concatenate([qtt_f, Qr[:, 2]]) + self._D_aero @ np.concatenate([qt_f, Qr[:, 1]])
        mbs.SetLoadParameter(self.load_frame_force, "loadVector", force)
        mbs.SetLoadParameter(self.load_frame_torque, "loadVector", torque)
        mbs.SetObjectParameter(self.modal_force_object, "forceVector", Q)

    def _read_frame_rates(self, mbs):
        import exudyn as exu

        ot = exu.OutputVariableType
        return (mbs.GetNodeOutput(self.node_rigid, ot.Coordinates_t), mbs.GetNodeOutput(self.node_rigid, ot.Coordinates_tt))

    # -- capability "modal_aero_jacobian" -------------------------------------------------
    @property
    def n_modes(self) -> int:
        """The aero Jacobian's modes: the nm modal coordinates q of the reduced (Craig-Bampton)
        wing, then the floating frame's six rigid-body motions (:mod:`.ffrf_frame`)."""
        return self._Psi_s.shape[1] + N_FRAME_MODES

    def mode_row_changes(self, dq):
        """Changes of the last :meth:`strip_rows` read when one mode's velocity or acceleration
        moves by ``dq``: ``(d_vel, d_acc)``, each (n_modes, 3n, 9). Modal copy j moves q_t,j
        (q_tt,j); by linearity of the rows in [q_t, q_tt] (see strip_rows):
        d[P, V, A] = (Psi_s,j dq) @ B[block], block = the u_t or u_tt rows of B. The frame copies
        move every point rigidly (:func:`.ffrf_frame.frame_row_changes`)."""
        B = self._last_B
        nm = self._Psi_s.shape[1]
        P = self._Psi_s.reshape(-1, 3, nm) * dq           # (3n, 3, nm)
        p0, R, om_l, rows = self._frame_state
        f_vel, f_acc = frame_row_changes(rows, p0, R @ om_l, self.n, dq)
        return (np.concatenate([np.einsum("rcm,ck->mrk", P, B[3:6]), f_vel]),
                np.concatenate([np.einsum("rcm,ck->mrk", P, B[6:9]), f_acc]))

    def modal_force(self, f_le, f_te):
        """Generalized forces of strip point forces on the modes of :meth:`mode_row_changes`
        (state of the last :meth:`strip_rows`): :meth:`modal_forces` of one copy."""
        return self.modal_forces(f_le, f_te)

    def modal_forces(self, f_le, f_te):
        """Generalized forces of stacked copies of strip point forces ``f_le, f_te`` (..., n, 3)
        on the modes of :meth:`mode_row_changes` (..., n_modes), at the state of the last
        strip_rows read: the modal forces sum Psi_s,i^T R^T f_i, then the resultant force and its
        moment about the frame's origin (global; the frame's equations carry them, and with them
        the load cell's multipliers)."""
        f = np.concatenate([f_le, f_te], axis=-2)                     # (..., 2n, 3)
        p0, _, _, rows = self._frame_state
        local = np.matmul(f, self._last_R)                             # R^T f_i, row-wise
        return np.concatenate([local.reshape(f.shape[:-2] + (-1,)) @ self._Psi_pts,
                               frame_forces(f, rows[:2 * self.n, 0:3] - p0)], axis=-1)

    def set_aero_matrices(self, M, D):
        """Put -dQ_aero/dmode_tt and -dQ_aero/dmode_t (n_modes^2, the modes of
        :meth:`mode_row_changes`) in Newton's iteration matrix.

        They become the mass and damping matrices of the ObjectGenericODE2 on the frame and modal
        nodes, in those nodes' coordinates [position, Euler parameters, q]: T^T M T with T of
        :func:`.ffrf_frame.coordinate_map`. apply_strip_loads adds M q_tt + D q_t of the current
        iterate to its force vector, so they cancel in every residual: the equations (and their
        solution) stay those of the structure loaded by the strips; only the Newton matrix gains
        the aerodynamic load derivatives that Exudyn does not compute for loads (apparent mass,
        lag, aerodynamic damping; through the frame, how the loads follow the motion the
        mechanism imposes).
        """
        from exudyn import rigidBodyUtilities as rbu

        import exudyn as exu

        ep = self._ep_ref + np.asarray(self._mbs.GetNodeOutput(self.node_rigid, exu.OutputVariableType.Coordinates))[3:7]
        T = coordinate_map(self._Psi_s.shape[1], np.asarray(rbu.EulerParameters2G(ep)))
        M = T.T @ np.asarray(M, float) @ T
        D = T.T @ np.asarray(D, float) @ T
        mbs = self._mbs
        mbs.SetObjectParameter(self.modal_force_object, "massMatrix", M)
        mbs.SetObjectParameter(self.modal_force_object, "dampingMatrix", D)
        self._M_aero, self._D_aero = M, D

    # -- readouts -------------------------------------------------------------------------
    def _tip_local(self, mbs):
        import exudyn as exu

        q = np.asarray(mbs.GetNodeOutput(self.node_modal, exu.OutputVariableType.Coordinates))
        u = self._Psi_edge @ q
        return u[self._ne - 1], u[-1]  # tip LE, tip TE (frame = root frame)

    def tip_deflection_m(self, mbs) -> float:
        le, te = self._tip_local(mbs)
        return float(0.5 * (le[2] + te[2]))

    def tip_twist_deg(self, mbs) -> float:
        le, te = self._tip_local(mbs)
        return math.degrees(math.atan2(-(te[2] - le[2]), self.chord + te[0] - le[0]))

    def twist_deg_at(self, mbs, y_m) -> np.ndarray:
        """Chord-line angle in the floating (= root) frame at stations ``y_m``, from the LE and
        TE node lines (the tip formula of :meth:`tip_twist_deg` at any station)."""
        import exudyn as exu

        y = np.asarray(y_m, float).reshape(-1)
        q = np.asarray(mbs.GetNodeOutput(self.node_modal, exu.OutputVariableType.Coordinates))
        x = self._edge_rows(y) @ (self._x_edge + self._Psi_edge @ q)
        d = x[len(y):] - x[:len(y)]
        return np.degrees(np.arctan2(-d[:, 2], d[:, 0]))

    def edge_points(self, mbs, y_m=None):
        import exudyn as exu

        ot = exu.OutputVariableType
        g = mbs.GetNodeOutput
        p0 = np.asarray(g(self.node_rigid, ot.Position))
        R = np.reshape(g(self.node_rigid, ot.RotationMatrix), (3, 3))
        q = np.asarray(g(self.node_modal, ot.Coordinates))
        if y_m is None:
            x = self._x_pts + (self._Psi_pts @ q).reshape(-1, 3)
            n = self.n
        else:
            y = np.asarray(y_m, float).reshape(-1)
            # the rows for the last stations asked are kept: the stored states ask for the same
            # stations (the strip edges) at every output step, and building them is half the call
            cached = self._edge_rows_last
            if cached is None or cached[0].shape != y.shape or not np.array_equal(cached[0], y):
                cached = self._edge_rows_last = (y.copy(), self._edge_rows(y))
            x = cached[1] @ (self._x_edge + self._Psi_edge @ q)
            n = len(y)
        P = p0 + x @ R.T
        return P[:n], P[n:]

    def elastic_energy(self, mbs) -> float:
        import exudyn as exu

        q = np.asarray(mbs.GetNodeOutput(self.node_modal, exu.OutputVariableType.Coordinates))
        return float(0.5 * q @ self.K_red @ q)

    def _all_kin(self, mbs, acc):
        p0, R, v0, om, a0, al, q, qt, qtt = self._frame(mbs, acc)
        x = self.x_ref + (self.Psi @ q).reshape(-1, 3)
        ut = (self.Psi @ qt).reshape(-1, 3)
        wx = row_cross(om, x)
        V = v0 + (wx + ut) @ R.T
        A = None
        if acc:
            utt = (self.Psi @ qtt).reshape(-1, 3)
            A = a0 + (row_cross(al, x) + row_cross(om, wx) + 2.0 * row_cross(om, ut) + utt) @ R.T
        return V, A

    def momentum_rate(self, mbs) -> np.ndarray:
        """Rate of the wing's linear momentum, sum_i m_i a_i over the mesh nodes (m_i = column
        sums of M_w). The node acceleration a_i = a0 + R (S(al) + S(om)^2) x_i + 2 R S(om) u_t,i
        + R u_tt,i is linear in x_i = x_ref,i + Psi_i q, u_t,i = Psi_i q_t, u_tt,i = Psi_i q_tt,
        so the sum needs only the mass-weighted sums m, sum m_i x_ref,i and sum m_i Psi_i
        (3 x modes, from build): O(modes) per call instead of every node's motion."""
        m_tot, m_x, m_Psi = self._m_sums
        p0, R, v0, om, a0, al, q, qt, qtt = self._frame(mbs, True)
        X1 = m_x + m_Psi @ q                       # sum m_i x_i (frame axes)
        U1 = m_Psi @ qt
        Sw = skew(om)
        local = (skew(al) + Sw @ Sw) @ X1 + 2.0 * (Sw @ U1) + m_Psi @ qtt
        return m_tot * a0 + R @ local

    def gravitational_energy(self, mbs) -> float:
        """g sum_i m_i z_i = g (m p0 + R sum_i m_i x_i)_z with the modal mass sums."""
        m_tot, m_x, m_Psi = self._m_sums
        p0, R, v0, om, a0, al, q, qt, qtt = self._frame(mbs, False)
        return float(self.g * (m_tot * p0[2] + (R @ (m_x + m_Psi @ q))[2]))

    def kinetic_energy(self, mbs) -> float:
        V, _ = self._all_kin(mbs, False)
        return 0.5 * float(np.sum(V * (self.M_w @ V)))
