"""``structure.model = "beam"``: a chain of geometrically exact beams along the mid-chord line."""
from __future__ import annotations


import numpy as np

from ...aero.sections import SectionState, row_cross
from .base import PLATE_COLOR, PROCESS_BYTES, WingModel, chord_twist_deg, hat_matrix, stiffness_damping_beta, unit
from .le_beam import corotating_dampers, node_axes_in_root, root_clamp
from .modes import clamped_ode2_modes, mode_list
from .section import euler_bernoulli_frequencies

NODE_TYPES = ("RotVecLG", "EP")


class BeamWing(WingModel):
    """Chain of ObjectBeamGeometricallyExact on NodeRigidBodyRotVecLG nodes along the mid-chord line.

    Beam axis at mid-chord (= COM and shear centre of the uniform plate); the chord is rigid per
    section. With a LE spar the section's mass centre moves forward of the beam axis: that
    offset cannot be represented in the GE beam section (only its inertia about the axis is
    included), so the spar's inertial bending-torsion coupling is missing in this model.
    Node local axes: x = span outward, y = -side * chord (LE<-TE for the right wing), z = normal.
    Strip loads: force and moment about the mid-chord point, shared between the two nodes of the
    element with the same hat weights that interpolate the section state (virtual work).
    Graphics: Exudyn's own beam drawing with the plate's cross-section (chord x thickness).

    Model option ``beam_node``: 'RotVecLG' (default, fastest in SolveDynamic) or 'EP'.
    Measured in Exudyn 1.13.6: SolveStatic does not converge for GE beams on RotVecLG nodes
    whose reference rotation is not the identity (even unloaded); EP nodes work.
    """

    name = "beam"
    size_keys = ("structure.beam_elements",)

    @classmethod
    def check_config(cls, cfg) -> None:
        cls._require_rectangle(cfg, "its geometrically exact beam has one uniform section on the mid-chord "
                                    "line; a varying chord moves the section's centre off that line")

    @classmethod
    def memory_estimate_bytes(cls, cfg) -> int:
        """Nodes and elements of a few kB each, and the clamped eigen-analysis (``exuflap info``):
        Exudyn's dense ODE2 eigen-solve of one wing, about 10 dense (6 (n+1))^2 arrays. Measured
        peak RSS of ``exuflap info --set structure.model=beam`` (elements -> measured / estimated):
        10 -> 81 / 69 MB; 50 -> 88 / 80 MB; 100 -> 108 / 107 MB; 200 -> 187 / 204 MB (the
        process's own start-up, PROCESS_BYTES, differs by a few MB between machines)."""
        nodes = cfg.structure.beam_elements + 1
        return int(PROCESS_BYTES + 2 * 50_000 * nodes + 10 * (6 * nodes) ** 2 * 8)

    @classmethod
    def clamped_frequencies(cls, cfg, n: int = 6) -> list:
        """Exudyn ComputeODE2Eigenvalues of the GE-beam wing with the root node's coordinates
        constrained (dense solve); labels from the tip node's motion."""
        import exudyn as exu
        import exudyn.itemInterface as ii

        from .base import mount_root

        SC = exu.SystemContainer()
        mbs = SC.AddSystem()
        g = mbs.AddObject(ii.ObjectGround())
        w = cls(mbs, cfg, 1, mount_root(mbs, g, np.eye(4)), [0.0], gravity=False)
        mbs.Assemble()
        root = [mbs.GetNodeODE2Index(w.nodes[0]) + k for k in range(6)]
        hz, vec = clamped_ode2_modes(mbs, root, n)
        i0 = mbs.GetNodeODE2Index(w.nodes[-1])
        Rn = w.R_nr  # node axes in the root frame = global here
        meas = []
        for k in range(n):
            d = Rn.T @ vec[i0:i0 + 3, k]
            phi = vec[i0 + 3:i0 + 6, k]  # LG rotation vector increment, node-local axes
            meas.append({"axial": abs(d[0]), "chordwise": abs(d[1]), "bending": abs(d[2]),
                         "torsion": abs(phi[0]) * w.chord / 2.0})
        return mode_list(hz, meas)

    def __init__(self, mbs, cfg, side, mount, strip_y, *, gravity=True, beam_node="RotVecLG"):
        super().__init__(mbs, cfg, side, mount, strip_y, gravity=gravity)
        if beam_node not in NODE_TYPES:
            raise ValueError(f"beam_node must be 'RotVecLG' or 'EP', got {beam_node!r}")
        self.beam_node = beam_node
        import exudyn as exu
        import exudyn.itemInterface as ii
        from exudyn import rigidBodyUtilities as rbu

        s = self.section
        ne = cfg.structure.beam_elements
        L, c = self.half_span, self.chord
        self.s_nodes = np.linspace(0.0, L, ne + 1)
        h = L / ne
        self.R_nr = R_nr = node_axes_in_root(self.side)
        p_r, R_r = mount.position0, mount.rotation0
        om0 = mount.angular_velocity0
        Rn = R_r @ R_nr
        rv = list(rbu.RotationMatrix2RotationVector(Rn))
        om_l = list(Rn.T @ om0)
        self.nodes = []
        for si in self.s_nodes:
            p = p_r + R_r @ np.array([c / 2.0, self.side * si, 0.0])
            v = mount.point_velocity0(p)
            if self.beam_node == "EP":
                ep = rbu.RotationMatrix2EulerParameters(Rn)
                ep_t = rbu.AngularVelocity2EulerParameters_t(om0, ep)
                self.nodes.append(mbs.AddNode(ii.NodeRigidBodyEP(referenceCoordinates=list(p) + list(ep),
                                                                 initialVelocities=list(v) + list(ep_t))))
            else:
                self.nodes.append(mbs.AddNode(ii.NodeRigidBodyRotVecLG(referenceCoordinates=list(p) + rv,
                                                                       initialVelocities=list(v) + om_l)))
        sec = exu.BeamSection()
        K6 = np.diag([s.ea, s.ga, s.ga, s.gj, s.ei_flap, s.ei_edge])
        sec.stiffnessMatrix = K6
        f1 = euler_bernoulli_frequencies(cfg)["bending 1"]
        self.beta = stiffness_damping_beta(cfg, f1)
        sec.dampingMatrix = self.beta * K6  # ignored by Exudyn 1.13.6, see the dampers below
        sec.inertia = np.diag([s.j_polar, s.j_flap, s.j_edge])
        sec.massPerLength = s.mass_per_length
        self.K6, self.h = K6, h
        # the plate's cross-section, drawn by Exudyn along the beam (node y = chord, z = normal)
        geo = exu.BeamSectionGeometry()
        hc, ht = 0.5 * c, 0.5 * s.thickness
        geo.polygonalPoints = exu.Vector2DList([[hc, ht], [-hc, ht], [-hc, -ht], [hc, -ht]])
        vis = ii.VObjectBeamGeometricallyExact(sectionGeometry=geo, color=PLATE_COLOR)
        self.elements = [mbs.AddObject(ii.ObjectBeamGeometricallyExact(
            nodeNumbers=[self.nodes[k], self.nodes[k + 1]], length=h, sectionData=sec, visualization=vis))
            for k in range(ne)]
        self.markers = [mbs.AddMarker(ii.MarkerNodeRigid(nodeNumber=n)) for n in self.nodes]
        # Measured in Exudyn 1.13.6: BeamSection.dampingMatrix is NOT transferred to
        # ObjectBeamGeometricallyExact (GetObject shows zeros): co-rotating dampers instead
        self.dampers = corotating_dampers(mbs, self.markers, [np.diag(K6)] * ne, np.full(ne, h), self.beta)
        self.loads_f = [mbs.AddLoad(ii.LoadForceVector(markerNumber=m, loadVector=[0.0, 0.0, 0.0])) for m in self.markers]
        self.loads_t = [mbs.AddLoad(ii.LoadTorqueVector(markerNumber=m, loadVector=[0.0, 0.0, 0.0])) for m in self.markers]
        # lumped nodal masses / rotary inertias (momentum and energy diagnostics, gravity)
        self.m_node = np.full(ne + 1, s.mass_per_length * h)
        self.m_node[[0, -1]] *= 0.5
        self.J_node = self.m_node[:, None] / s.mass_per_length * np.array([s.j_polar, s.j_flap, s.j_edge])[None, :]
        if gravity:
            g = cfg.structure.gravity_m_s2
            for m, mi in zip(self.markers, self.m_node):
                self.gravity_loads.append(mbs.AddLoad(ii.LoadForceVector(markerNumber=m, loadVector=[0.0, 0.0, -mi * g])))
        joint, joint_in_root, m0 = root_clamp(mbs, mount, R_nr, self.markers[0], offset=[c / 2.0, 0.0, 0.0])
        self._set_clamp(joint, joint_in_root)
        self.items.update(nodes=list(self.nodes), elements=list(self.elements), markers=list(self.markers),
                          dampers=list(self.dampers), loads_force=list(self.loads_f),
                          loads_torque=list(self.loads_t), marker_clamp=m0)
        self._Wb = hat_matrix(self.strip_y, self.s_nodes)
        self._Wb_T = self._Wb.T.copy()
        self._rot_idx = None

    # -- state reads ----------------------------------------------------------------------
    def _read_nodes(self, mbs, acc=True):
        import exudyn as exu

        ot = exu.OutputVariableType
        nodes = self.nodes
        P = np.array([mbs.GetNodeOutput(n, ot.Position) for n in nodes])
        V = np.array([mbs.GetNodeOutput(n, ot.Velocity) for n in nodes])
        W = np.array([mbs.GetNodeOutput(n, ot.AngularVelocity) for n in nodes])
        R = np.array([mbs.GetNodeOutput(n, ot.RotationMatrix) for n in nodes]).reshape(-1, 3, 3)
        if not acc:
            return P, V, W, R, None, None
        A = np.array([mbs.GetNodeOutput(n, ot.Acceleration) for n in nodes])
        # LG nodes: velocity coordinates are the body-fixed angular velocity, so the angular
        # acceleration is R @ (d/dt omega_local) taken from the system's ODE2 accelerations.
        if self.beam_node == "EP":
            AL = np.array([mbs.GetNodeOutput(n, ot.AngularAcceleration) for n in nodes])
            return P, V, W, R, A, AL
        qtt = np.asarray(mbs.systemData.GetODE2Coordinates_tt())
        if self._rot_idx is None:   # ODE2 indices exist after Assemble: looked up on first use
            self._rot_idx = np.array([mbs.GetNodeODE2Index(n) + 3 for n in nodes])[:, None] + np.arange(3)[None, :]
        AL = np.einsum("nij,nj->ni", R, qtt[self._rot_idx])
        return P, V, W, R, A, AL

    def _rotations(self, mbs):
        import exudyn as exu

        ot = exu.OutputVariableType
        return np.array([mbs.GetNodeOutput(n, ot.RotationMatrix) for n in self.nodes]).reshape(-1, 3, 3)

    def section_state(self, mbs) -> SectionState:
        P, V, W, R, A, AL = self._read_nodes(mbs)
        X = self._Wb @ np.hstack([P, V, A, W, AL, R[:, :, 1], R[:, :, 2]])  # hat interpolation
        pm, vm, am, om, al = X[:, 0:3], X[:, 3:6], X[:, 6:9], X[:, 9:12], X[:, 12:15]
        e_c = unit(-self.side * X[:, 15:18])
        en = X[:, 18:21]
        e_n = unit(en - np.sum(en * e_c, 1)[:, None] * e_c)
        hc = 0.5 * self.chord * e_c
        wr = row_cross(om, hc)
        ar = row_cross(al, hc) + row_cross(om, wr)
        e_p = row_cross(e_n, e_c)
        return SectionState(p_le=pm - hc, v_le=vm - wr, a_le=am - ar, e_c=e_c, e_n=e_n,
                            theta_dot=np.sum(om * e_p, 1), theta_ddot=np.sum(al * e_p, 1),
                            p_te=pm + hc, v_te=vm + wr, a_te=am + ar)

    def apply_strip_loads(self, mbs, f_le, f_te, *, same_iterate=False):
        f_le, f_te = self._check_loads(f_le, f_te)
        # section chord direction at the current iterate (same interpolation as section_state)
        R = self._rotations(mbs)
        e_c = unit(-self.side * (self._Wb @ R[:, :, 1]))
        hc = 0.5 * self.chord * e_c
        F = f_le + f_te
        M = row_cross(hc, f_te - f_le)
        NF = self._Wb_T @ F  # transposed hat interpolation (virtual work)
        NM = self._Wb_T @ M
        for lf, lt, f, m in zip(self.loads_f, self.loads_t, NF, NM):
            mbs.SetLoadParameter(lf, "loadVector", f)
            mbs.SetLoadParameter(lt, "loadVector", m)

    def edge_points(self, mbs, y_m=None):
        import exudyn as exu

        ot = exu.OutputVariableType
        W = self._Wb if y_m is None else hat_matrix(np.asarray(y_m, float).reshape(-1), self.s_nodes)
        P = np.array([mbs.GetNodeOutput(n, ot.Position) for n in self.nodes])
        R = self._rotations(mbs)
        pm = W @ P
        hc = 0.5 * self.chord * unit(-self.side * (W @ R[:, :, 1]))
        return pm - hc, pm + hc

    def _tip_in_root(self, mbs):
        import exudyn as exu

        ot = exu.OutputVariableType
        p_r, R_r = self.root_frame(mbs)
        p = np.asarray(mbs.GetNodeOutput(self.nodes[-1], ot.Position))
        R = np.asarray(mbs.GetNodeOutput(self.nodes[-1], ot.RotationMatrix)).reshape(3, 3)
        return R_r.T @ (p - p_r), R_r.T @ (-self.side * R[:, 1])

    def tip_deflection_m(self, mbs) -> float:
        return float(self._tip_in_root(mbs)[0][2])

    def tip_twist_deg(self, mbs) -> float:
        return chord_twist_deg(self._tip_in_root(mbs)[1])

    def momentum_rate(self, mbs) -> np.ndarray:
        import exudyn as exu

        A = np.array([mbs.GetNodeOutput(n, exu.OutputVariableType.Acceleration) for n in self.nodes])
        return self.m_node @ A

    def kinetic_energy(self, mbs) -> float:
        P, V, W, R, _, _ = self._read_nodes(mbs, acc=False)
        Wl = np.einsum("nji,nj->ni", R, W)
        return 0.5 * float(self.m_node @ np.sum(V * V, 1) + np.sum(self.J_node * Wl * Wl))

    def gravitational_energy(self, mbs) -> float:
        """sum m_i g z_i of the lumped nodal masses (the masses that carry the weight loads)."""
        import exudyn as exu

        z = np.array([mbs.GetNodeOutput(n, exu.OutputVariableType.Position)[2] for n in self.nodes])
        return float(self.g * (self.m_node @ z))

    def elastic_energy(self, mbs) -> float:
        """Sum over elements of h/2 e^T K6 e with the (element-constant) strains and curvatures."""
        import exudyn as exu

        ot = exu.OutputVariableType
        U = 0.0
        for e in self.elements:
            # StrainLocal comes as a Voigt vector (xx, yy, zz, yz, xz, xy) holding the beam's
            # axial strain and the engineering shear strains gamma_y (xy), gamma_z (xz)
            # (checked against N/EA and Q/kGA in a static test).
            sv = np.asarray(mbs.GetObjectOutputBody(e, ot.StrainLocal, localPosition=[0.5 * self.h, 0, 0]))
            k = np.asarray(mbs.GetObjectOutputBody(e, ot.CurvatureLocal, localPosition=[0.5 * self.h, 0, 0]))
            eps = np.array([sv[0], sv[5], sv[4], k[0], k[1], k[2]])
            U += 0.5 * self.h * eps @ self.K6 @ eps
        return float(U)

