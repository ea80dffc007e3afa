"""Flexible (and rigid) wing models in Exudyn: build, read section states, apply strip loads.

One entry point, :func:`add_wing`, builds one wing of the rig (``'rigid'`` ObjectRigidBody,
``'beam'`` chain of ObjectBeamGeometricallyExact, ``'ffrf'`` ObjectFFRFreducedOrder from the
plate FE model of :mod:`exuflap.rig.plate_fe`) clamped to a rigid body of the rig, and returns a
:class:`WingModel` whose methods the coupling adapter calls inside Exudyn user functions:

* ``section_state(mbs) -> SectionState`` -- LE/TE points, section frame and pitch rate of every
  strip (docs/DESIGN.md "Frames and signs", mst-spec 2.1), global wind-tunnel frame;
* ``apply_strip_loads(mbs, f_le, f_te)`` -- global point forces at the LE and TE of every strip,
  distributed with the same interpolation weights that ``section_state`` uses (virtual work).

Wing root frame (``root_local_HT`` in the root body's frame): origin at the leading edge of the
root section, x along the chord LE -> TE, z the plate normal (up), y = z x x. The right wing
(``side=+1``) extends along +y of that frame, the left wing (``side=-1``) along -y: it is the
mirror image of the right wing in the root frame's x-z plane, built from its own mirrored nodes
(not a rotated copy), in the *same* root-frame convention (x chord, z up). Strip station ``s``
(``strip_y``, 0..half_span) is the point ``(0, side*s, 0)`` (LE) / ``(c, side*s, 0)`` (TE).

SI units, radians inside.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config import RunConfig
from ..errors import UserError

WING_MODELS = ("rigid", "beam", "ffrf")


# --------------------------------------------------------------------------------------------
# Section state (what the aero kernel needs per strip)


@dataclass(frozen=True)
class SectionState:
    """Kinematic state of every strip section, global wind-tunnel frame (DESIGN.md, mst-spec 2.1).

    Arrays are (n, 3) or (n,): ``p_le, v_le, a_le`` leading-edge point, ``p_te, v_te, a_te``
    trailing-edge point, ``e_c`` chord unit vector LE -> TE, ``e_n`` section normal (up when flat),
    ``theta_dot, theta_ddot`` pitch rate / acceleration about ``e_p = e_n x e_c`` (nose-up positive).
    """

    p_le: np.ndarray
    v_le: np.ndarray
    a_le: np.ndarray
    e_c: np.ndarray
    e_n: np.ndarray
    theta_dot: np.ndarray
    theta_ddot: np.ndarray
    p_te: np.ndarray
    v_te: np.ndarray
    a_te: np.ndarray

    @property
    def e_p(self) -> np.ndarray:
        """Pitch axis e_n x e_c (= +y for a flat, unpitched wing, both wings)."""
        return np.cross(self.e_n, self.e_c)


# --------------------------------------------------------------------------------------------
# Section properties of the uniform plate + optional LE spar


@dataclass(frozen=True)
class WingSection:
    """Spanwise-uniform section properties of one wing (per unit span unless stated).

    Section axes: span s, chord x (from the LE), normal z. The plate is centred at x = c/2,
    the spar's axis lies on the leading edge (x = 0, z = 0).
    """

    chord: float
    half_span: float
    thickness: float
    mass_plate: float      # kg/m
    mass_spar: float       # kg/m
    x_cm: float            # chordwise centre of mass from the LE, m
    ea: float              # N, axial
    ga: float              # N, shear (x Timoshenko factor)
    ei_flap: float         # N m^2, about the chord axis (out-of-plane bending)
    ei_edge: float         # N m^2, about the normal (in-plane / chordwise bending)
    gj: float              # N m^2, St-Venant torsion
    j_flap: float          # kg m, rotary inertia per length about the chord axis through mid-chord
    j_edge: float          # kg m, about the normal through mid-chord
    plate_d: float         # plate bending stiffness D = E t^3 / (12 (1 - nu^2)), N m

    @property
    def mass_per_length(self) -> float:
        return self.mass_plate + self.mass_spar

    @property
    def mass(self) -> float:
        return self.mass_per_length * self.half_span

    @property
    def j_polar(self) -> float:
        """Polar mass moment per length about the span axis through mid-chord, kg m."""
        return self.j_flap + self.j_edge


def wing_section(cfg: RunConfig) -> WingSection:
    """Section properties (exudyn-notes 1; St-Venant GJ of a thin strip, Roark Table 10.7)."""
    w = cfg.wing
    p = w.structure.plate
    sp = w.structure.spar
    c, t = w.chord_m, p.thickness_m
    e, nu, rho = p.youngs_modulus_pa, p.poisson_ratio, p.density_kg_m3
    g = e / (2.0 * (1.0 + nu))
    m_p = rho * c * t
    # Thin rectangle: J = c t^3/3 (1 - 0.63 t/c); flapwise I = c t^3/12; edgewise I = t c^3/12.
    ea, ga = e * c * t, (5.0 / 6.0) * g * c * t
    ei_f, ei_e = e * c * t ** 3 / 12.0, e * t * c ** 3 / 12.0
    gj = g * c * t ** 3 / 3.0 * (1.0 - 0.63 * t / c)
    j_f, j_e = rho * c * t ** 3 / 12.0, rho * t * c ** 3 / 12.0
    m_s = 0.0
    if sp.outer_diameter_m > 0.0:
        do, di = sp.outer_diameter_m, sp.outer_diameter_m - 2.0 * sp.wall_thickness_m
        a_s = math.pi / 4.0 * (do ** 2 - di ** 2)
        i_s = math.pi / 64.0 * (do ** 4 - di ** 4)
        m_s = sp.density_kg_m3 * a_s
        ea += sp.youngs_modulus_pa * a_s
        ga += 0.5 * sp.shear_modulus_pa * a_s
        # The spar bends about its own axis (on the LE line, in the plate's mid plane): flapwise
        # EI adds directly; edgewise it sits c/2 from the mid-chord axis (parallel axis).
        ei_f += sp.youngs_modulus_pa * i_s
        ei_e += sp.youngs_modulus_pa * (i_s + a_s * (c / 2.0) ** 2)
        gj += sp.shear_modulus_pa * 2.0 * i_s
        rho_i = sp.density_kg_m3 * i_s
        j_f += rho_i
        j_e += rho_i + m_s * (c / 2.0) ** 2
    x_cm = (m_p * c / 2.0) / (m_p + m_s)
    return WingSection(chord=c, half_span=w.half_span_m, thickness=t, mass_plate=m_p, mass_spar=m_s,
                       x_cm=x_cm, ea=ea, ga=ga, ei_flap=ei_f, ei_edge=ei_e, gj=gj, j_flap=j_f,
                       j_edge=j_e, plate_d=e * t ** 3 / (12.0 * (1.0 - nu ** 2)))


def wing_mass_kg(cfg: RunConfig) -> float:
    """Mass of one wing (plate + spar), kg."""
    return wing_section(cfg).mass


# --------------------------------------------------------------------------------------------
# Small Exudyn helpers


def _exu():
    import exudyn as exu  # imported lazily: the aero kernel and config never need exudyn
    return exu


def _skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def body_initial_frame(mbs, body: int):
    """Initial global pose and velocity ``(p, R, v, omega)`` of a rigid body's (or ground's) frame.

    Read from the item dictionaries (works before ``mbs.Assemble()``): reference + initial
    coordinates of the body's node. Supported: ObjectGround, ObjectRigidBody on
    NodeRigidBodyRotVecLG / RotVec / EP / Rxyz nodes.
    """
    from exudyn import rigidBodyUtilities as rbu

    obj = mbs.GetObject(body)
    kind = obj["objectType"]
    if kind == "Ground":
        p = np.zeros(3) if obj.get("referencePosition") is None else np.asarray(obj["referencePosition"], float)
        r = obj.get("referenceRotation")
        R = np.eye(3) if r is None else np.asarray(r, float).reshape(3, 3)
        return p, R, np.zeros(3), np.zeros(3)
    if "nodeNumber" not in obj:
        raise ValueError(f"root body {body} ({kind}) is not a rigid body with one node")
    node = mbs.GetNode(obj["nodeNumber"])
    q = np.asarray(node["referenceCoordinates"], float) + np.asarray(node["initialCoordinates"], float)
    qt = np.asarray(node["initialVelocities"], float)
    ntype = node["nodeType"]
    if ntype in ("RigidBodyRotVecLG", "RigidBodyRotVec"):
        R = np.asarray(rbu.RotationVector2RotationMatrix(q[3:6]))
        # LG nodes store the body-fixed angular velocity as velocity coordinates.
        om = R @ qt[3:6] if ntype == "RigidBodyRotVecLG" else np.asarray(rbu.RotationVector2G(q[3:6])) @ qt[3:6]
    elif ntype == "RigidBodyEP":
        R = np.asarray(rbu.EulerParameters2RotationMatrix(q[3:7]))
        om = np.asarray(rbu.EulerParameters2G(q[3:7])) @ qt[3:7]
    elif ntype == "RigidBodyRxyz":
        R = np.asarray(rbu.RotXYZ2RotationMatrix(q[3:6]))
        om = np.asarray(rbu.RotXYZ2G(q[3:6])) @ qt[3:6]
    else:
        raise ValueError(f"unsupported root node type {ntype}")
    return q[:3].copy(), R, qt[:3].copy(), om


_TORQUE_LOCAL_SIGN = np.array([1.0, -1.0, -1.0])


def _frame_point_velocity(v0, om, p0, p):
    return v0 + np.cross(om, p - p0)


# --------------------------------------------------------------------------------------------
# Wing models


class WingModel:
    """Common interface of one wing in an Exudyn system (see module docstring for frames).

    Attributes set by :func:`add_wing`: ``model``, ``side``, ``strip_y`` (n,), ``section``
    (:class:`WingSection`), ``mass_kg``, ``root_body``, ``root_marker`` (MarkerBodyRigid on the
    root body), ``clamp_joint`` (the ObjectJointGeneric), ``root_HT0`` (initial global pose of
    the root frame), ``gravity_loads`` (load numbers of the wing's weight, may be empty).
    """

    model = "base"

    def __init__(self, cfg: RunConfig, side: int, strip_y: np.ndarray):
        self.cfg = cfg
        self.side = int(side)
        self.strip_y = np.asarray(strip_y, float).reshape(-1)
        self.section = wing_section(cfg)
        self.chord = self.section.chord
        self.half_span = self.section.half_span
        self.mass_kg = self.section.mass
        self.n = self.strip_y.size
        self.gravity_loads = []
        # Strip LE / TE points in the root frame (the undeformed wing).
        sy = self.side * self.strip_y
        self.le_root = np.column_stack([np.zeros(self.n), sy, np.zeros(self.n)])
        self.te_root = np.column_stack([np.full(self.n, self.chord), sy, np.zeros(self.n)])

    # -- to be provided by the models
    def section_state(self, mbs) -> SectionState:  # pragma: no cover - abstract
        raise NotImplementedError

    def apply_strip_loads(self, mbs, f_le, f_te):  # pragma: no cover - abstract
        raise NotImplementedError

    def tip_deflection_m(self, mbs) -> float:
        return 0.0

    def tip_twist_deg(self, mbs) -> float:
        return 0.0

    def elastic_energy(self, mbs) -> float:
        return 0.0

    def momentum_rate(self, mbs) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def kinetic_energy(self, mbs) -> float:  # pragma: no cover - abstract
        raise NotImplementedError

    # -- common
    def root_frame(self, mbs):
        """Current global pose (p, R) of the root frame (read from the root body's marker)."""
        exu = _exu()
        ot = exu.OutputVariableType
        if self.root_body_is_ground:
            return self.root_HT0[:3, 3].copy(), self.root_HT0[:3, :3].copy()
        b = self.root_body
        p = np.asarray(mbs.GetObjectOutputBody(b, ot.Position, localPosition=self.root_local_HT[:3, 3]))
        Rb = np.asarray(mbs.GetObjectOutputBody(b, ot.RotationMatrix, localPosition=[0.0, 0.0, 0.0])).reshape(3, 3)
        return p, Rb @ self.root_local_HT[:3, :3]

    def root_load(self, mbs):
        """Force and moment (about the root-frame origin) that the wing exerts on the root body.

        Global frame, from the clamp joint's reaction (valid after a solve / in a sensor-free
        post-step): ``(force (3,), moment (3,))``.
        """
        exu = _exu()
        ot = exu.OutputVariableType
        fl = np.asarray(mbs.GetObjectOutput(self.clamp_joint, ot.ForceLocal))
        tl = np.asarray(mbs.GetObjectOutput(self.clamp_joint, ot.TorqueLocal))
        p_r, R_r = self.root_frame(mbs)
        # Joint frame = marker-0 frame (on the root body); ForceLocal acts on the marker-1 body
        # (the wing), so the wing acts on the root body with the opposite sign.
        # Measured (Exudyn 1.13.6, static clamp tests): TorqueLocal is the Lagrange multiplier of
        # the rotation constraints, equal to diag(1, -1, -1) times the torque on the marker-1 body
        # in the joint frame (ForceLocal has no such flip).
        Rj = R_r @ self._joint_in_root[:3, :3]
        f, m = -Rj @ fl, -Rj @ (_TORQUE_LOCAL_SIGN * tl)
        # Shift the moment from the joint point to the root-frame origin.
        pj = p_r + R_r @ self._joint_in_root[:3, 3]
        m = m + np.cross(pj - p_r, f)
        return f, m

    def _check_loads(self, f_le, f_te):
        f_le = np.asarray(f_le, float).reshape(self.n, 3)
        f_te = np.asarray(f_te, float).reshape(self.n, 3)
        return f_le, f_te


class RigidWing(WingModel):
    """ObjectRigidBody with the plate (+ spar) mass and inertia about its COM (Exudyn 1.13 names).

    The body frame is parallel to the root frame; its node sits at the COM. Strip loads are
    reduced to one force and one torque about the COM (LoadForceVector + LoadTorqueVector).
    """

    model = "rigid"

    def build(self, mbs, root_body, root_local_HT, gravity):
        exu = _exu()
        import exudyn.itemInterface as ii
        from exudyn import rigidBodyUtilities as rbu

        s = self.section
        L, c = self.half_span, self.chord
        m = s.mass
        r_cm = np.array([s.x_cm, self.side * L / 2.0, 0.0])  # in the root frame
        # Inertia about the COM, root-frame axes: thin plate (c x L) + line mass on the LE.
        mp, ms = s.mass_plate * L, s.mass_spar * L
        t = s.thickness
        J = np.diag([mp * (L ** 2 + t ** 2) / 12.0, mp * (c ** 2 + t ** 2) / 12.0, mp * (c ** 2 + L ** 2) / 12.0])
        J += mp * (np.eye(3) * (c / 2 - s.x_cm) ** 2 - np.diag([(c / 2 - s.x_cm) ** 2, 0.0, 0.0]))
        if ms > 0.0:
            sp = self.cfg.wing.structure.spar
            do, di = sp.outer_diameter_m, sp.outer_diameter_m - 2.0 * sp.wall_thickness_m
            rr = (do ** 2 + di ** 2) / 16.0  # (R^2 + r^2)/4 of a tube
            Js = ms * np.diag([L ** 2 / 12.0 + rr, 2.0 * rr, L ** 2 / 12.0 + rr])
            d = np.array([-s.x_cm, 0.0, 0.0])
            J += Js + ms * (np.dot(d, d) * np.eye(3) - np.outer(d, d))
        self.J_body = J
        self.r_cm_root = r_cm
        p_r, R_r = self.root_HT0[:3, 3], self.root_HT0[:3, :3]
        p0 = p_r + R_r @ r_cm
        v0 = _frame_point_velocity(self._v_root0, self._om_root0, p_r, p0)
        self.node = mbs.AddNode(ii.NodeRigidBodyRotVecLG(
            referenceCoordinates=list(p0) + list(rbu.RotationMatrix2RotationVector(R_r)),
            initialVelocities=list(v0) + list(R_r.T @ self._om_root0)))  # LG: body-fixed omega
        self.body = mbs.AddObject(ii.ObjectRigidBody(
            nodeNumber=self.node, mass=m,
            inertia=[J[0, 0], J[1, 1], J[2, 2], J[1, 2], J[0, 2], J[0, 1]]))
        self.marker_cm = mbs.AddMarker(ii.MarkerNodeRigid(nodeNumber=self.node))
        self.load_force = mbs.AddLoad(ii.LoadForceVector(markerNumber=self.marker_cm, loadVector=[0.0, 0.0, 0.0]))
        self.load_torque = mbs.AddLoad(ii.LoadTorqueVector(markerNumber=self.marker_cm, loadVector=[0.0, 0.0, 0.0]))
        if gravity:
            self.gravity_loads.append(mbs.AddLoad(ii.LoadForceVector(
                markerNumber=self.marker_cm, loadVector=[0.0, 0.0, -m * self.cfg.structure.gravity_m_s2])))
        # Clamp: joint frame = root frame (marker 0 on the root body, marker 1 on the wing).
        self._joint_in_root = np.eye(4)
        m_wing = mbs.AddMarker(ii.MarkerBodyRigid(bodyNumber=self.body, localPosition=list(-r_cm)))
        self.clamp_joint = mbs.AddObject(ii.ObjectJointGeneric(
            markerNumbers=[self.root_marker, m_wing], constrainedAxes=[1] * 6))
        # Strip points relative to the COM, body (= root-frame) axes.
        self._r_le = self.le_root - r_cm
        self._r_te = self.te_root - r_cm

    def _read(self, mbs):
        exu = _exu()
        ot = exu.OutputVariableType
        n = self.node
        p = np.asarray(mbs.GetNodeOutput(n, ot.Position))
        v = np.asarray(mbs.GetNodeOutput(n, ot.Velocity))
        a = np.asarray(mbs.GetNodeOutput(n, ot.Acceleration))
        om = np.asarray(mbs.GetNodeOutput(n, ot.AngularVelocity))
        R = np.asarray(mbs.GetNodeOutput(n, ot.RotationMatrix)).reshape(3, 3)
        al = np.asarray(mbs.GetObjectOutputBody(self.body, ot.AngularAcceleration, localPosition=[0.0, 0.0, 0.0]))
        return p, v, a, om, al, R

    def section_state(self, mbs) -> SectionState:
        p, v, a, om, al, R = self._read(mbs)
        rl, rt = self._r_le @ R.T, self._r_te @ R.T  # global arms from the COM
        def kin(r):
            wr = np.cross(om, r)
            return p + r, v + wr, a + np.cross(al, r) + np.cross(om, wr)
        p_le, v_le, a_le = kin(rl)
        p_te, v_te, a_te = kin(rt)
        e_c = np.broadcast_to(R[:, 0], (self.n, 3)).copy()
        e_n = np.broadcast_to(R[:, 2], (self.n, 3)).copy()
        e_p = R[:, 1]  # = e_n x e_c
        return SectionState(p_le=p_le, v_le=v_le, a_le=a_le, e_c=e_c, e_n=e_n,
                            theta_dot=np.full(self.n, om @ e_p), theta_ddot=np.full(self.n, al @ e_p),
                            p_te=p_te, v_te=v_te, a_te=a_te)

    def apply_strip_loads(self, mbs, f_le, f_te):
        f_le, f_te = self._check_loads(f_le, f_te)
        exu = _exu()
        R = np.asarray(mbs.GetNodeOutput(self.node, exu.OutputVariableType.RotationMatrix)).reshape(3, 3)
        rl, rt = self._r_le @ R.T, self._r_te @ R.T
        F = f_le.sum(0) + f_te.sum(0)
        T = np.cross(rl, f_le).sum(0) + np.cross(rt, f_te).sum(0)
        mbs.SetLoadParameter(self.load_force, "loadVector", F)
        mbs.SetLoadParameter(self.load_torque, "loadVector", T)

    def momentum_rate(self, mbs) -> np.ndarray:
        exu = _exu()
        return self.mass_kg * np.asarray(mbs.GetNodeOutput(self.node, exu.OutputVariableType.Acceleration))

    def kinetic_energy(self, mbs) -> float:
        p, v, a, om, al, R = self._read(mbs)
        om_b = R.T @ om
        return 0.5 * self.mass_kg * v @ v + 0.5 * om_b @ self.J_body @ om_b


_MODEL_CLASSES = {"rigid": RigidWing}


def add_wing(mbs, cfg: RunConfig, side: int, root_body: int, root_local_HT, strip_y, *,
             model=None, gravity=True) -> WingModel:
    """Add one wing clamped to ``root_body`` and return its :class:`WingModel`.

    Args:
        mbs: Exudyn MainSystem (before ``Assemble``).
        cfg: the run configuration (wing geometry and structure, ``cfg.structure``).
        side: +1 right wing (span along +y of the root frame), -1 left wing (span along -y of the
            same root-frame convention: the mirror image in the root frame's x-z plane).
        root_body: object number of the rigid body (or ground) the wing root is clamped to.
        root_local_HT: 4x4 pose of the wing root frame (origin at the root LE, x chord LE->TE,
            z plate normal up) in ``root_body``'s local frame.
        strip_y: (n,) spanwise stations 0..half_span (distance from the root-frame origin along
            the span) where sections are read and strip loads applied.
        model: 'rigid' | 'beam' | 'ffrf' (default ``cfg.structure.model``).
        gravity: add the wing's weight (``cfg.structure.gravity_m_s2`` along global -z).

    The wing starts in its undeformed shape with the rigid-body velocity of the root body's
    initial state (so a root body spinning at t=0 carries the wing with it).
    """
    import exudyn.itemInterface as ii

    model = cfg.structure.model if model is None else model
    if model not in _MODEL_CLASSES:
        allowed = ", ".join(f"'{m}'" for m in WING_MODELS)
        raise UserError(f"'{model}' is not a wing model that add_wing can build; allowed values: {allowed}",
                        key="structure.model")
    if side not in (1, -1):
        raise ValueError(f"side must be +1 (right) or -1 (left), got {side!r}")
    strip_y = np.asarray(strip_y, float).reshape(-1)
    L = cfg.wing.half_span_m
    if strip_y.size == 0 or np.any(strip_y < -1e-12) or np.any(strip_y > L * (1 + 1e-12)):
        raise ValueError(f"strip_y must be non-empty and within 0..half_span ({L} m)")
    HT = np.asarray(root_local_HT, float).reshape(4, 4)
    w = _MODEL_CLASSES[model](cfg, side, strip_y)
    p_b, R_b, v_b, om_b = body_initial_frame(mbs, root_body)
    w.root_body = root_body
    w.root_local_HT = HT
    w.root_body_is_ground = mbs.GetObject(root_body)["objectType"] == "Ground"
    w.root_HT0 = np.eye(4)
    w.root_HT0[:3, :3] = R_b @ HT[:3, :3]
    w.root_HT0[:3, 3] = p_b + R_b @ HT[:3, 3]
    w._v_root0 = _frame_point_velocity(v_b, om_b, p_b, w.root_HT0[:3, 3])
    w._om_root0 = om_b
    w._p_root0 = w.root_HT0[:3, 3].copy()
    w.root_marker = mbs.AddMarker(ii.MarkerBodyRigid(bodyNumber=root_body, localHT=HT))
    w.build(mbs, root_body, HT, gravity)
    return w
