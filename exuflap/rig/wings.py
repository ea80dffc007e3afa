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

import functools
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
        return _cross(self.e_n, self.e_c)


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


def plate_shear_modulus(plate) -> float:
    """The plate's shear modulus: ``shear_modulus_pa`` if given (balsa: far below E/(2(1+nu))),
    else the isotropic E/(2(1+nu))."""
    if plate.shear_modulus_pa is not None:
        return plate.shear_modulus_pa
    return plate.youngs_modulus_pa / (2.0 * (1.0 + plate.poisson_ratio))


def wing_section(cfg: RunConfig) -> WingSection:
    """Section properties (exudyn-notes 1; St-Venant GJ of a thin strip, Roark Table 10.7)."""
    w = cfg.wing
    p = w.structure.plate
    sp = w.structure.spar
    c, t = w.chord_m, p.thickness_m
    e, nu, rho = p.youngs_modulus_pa, p.poisson_ratio, p.density_kg_m3
    g = plate_shear_modulus(p)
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


def _cross(a, b):
    """Row-wise cross product (broadcasting); 2-3x faster than np.cross on small arrays, which
    matters in the user-function hot path."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], -1)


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
    return v0 + _cross(om, p - p0)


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

    def root_load(self, mbs, solver: str = "dynamic"):
        """Force and moment (about the root-frame origin) that the wing exerts on the root body.

        Global frame, from the clamp joint's reaction: ``(force (3,), moment (3,))``. ``solver``
        is the solver that produced the state: 'dynamic' (SolveDynamic, any implicit scheme) or
        'static' (SolveStatic). Measured in Exudyn 1.13.6: the joint's Lagrange multipliers
        (ForceLocal / TorqueLocal) come out with opposite signs from the two solvers for the
        same physical state (a wing hanging from ground: static ForceLocal = +(force on the
        marker-1 body), dynamic = -(force on the marker-1 body)).
        """
        if solver not in ("dynamic", "static"):
            raise ValueError(f"solver must be 'dynamic' or 'static', got {solver!r}")
        exu = _exu()
        ot = exu.OutputVariableType
        fl = np.asarray(mbs.GetObjectOutput(self.clamp_joint, ot.ForceLocal))
        tl = np.asarray(mbs.GetObjectOutput(self.clamp_joint, ot.TorqueLocal))
        p_r, R_r = self.root_frame(mbs)
        # Joint frame = marker-0 frame (on the root body). SolveStatic: ForceLocal is the force on
        # the marker-1 body (the wing), so the wing acts on the root body with the opposite sign.
        # Measured (Exudyn 1.13.6, static clamp tests): TorqueLocal is the Lagrange multiplier of
        # the rotation constraints, equal to diag(1, -1, -1) times the torque on the marker-1 body
        # in the joint frame (ForceLocal has no such flip).
        Rj = R_r @ self._joint_in_root[:3, :3]
        sgn = -1.0 if solver == "static" else 1.0
        f, m = sgn * (Rj @ fl), sgn * (Rj @ (_TORQUE_LOCAL_SIGN * tl))
        # Shift the moment from the joint point to the root-frame origin.
        pj = p_r + R_r @ self._joint_in_root[:3, 3]
        m = m + _cross(pj - p_r, f)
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
            wr = _cross(om, r)
            return p + r, v + wr, a + _cross(al, r) + _cross(om, wr)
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
        T = _cross(rl, f_le).sum(0) + _cross(rt, f_te).sum(0)
        mbs.SetLoadParameter(self.load_force, "loadVector", F)
        mbs.SetLoadParameter(self.load_torque, "loadVector", T)

    def momentum_rate(self, mbs) -> np.ndarray:
        exu = _exu()
        return self.mass_kg * np.asarray(mbs.GetNodeOutput(self.node, exu.OutputVariableType.Acceleration))

    def kinetic_energy(self, mbs) -> float:
        p, v, a, om, al, R = self._read(mbs)
        om_b = R.T @ om
        return 0.5 * self.mass_kg * v @ v + 0.5 * om_b @ self.J_body @ om_b


def _lin_weights(stations, grid):
    """Element index k and weights (1 - xi, xi) of ``stations`` on the sorted ``grid`` (hat functions)."""
    h = np.diff(grid)
    k = np.clip(np.searchsorted(grid, stations, side="right") - 1, 0, len(grid) - 2)
    xi = np.clip((stations - grid[k]) / h[k], 0.0, 1.0)
    return k, 1.0 - xi, xi


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _stiffness_damping_beta(cfg, f1_hz):
    """Stiffness-proportional damping C = beta K with zeta = beta omega_1 / 2 at mode 1."""
    return 2.0 * cfg.structure.damping_ratio / (2.0 * math.pi * f1_hz)


def euler_bernoulli_frequencies(cfg: RunConfig):
    """Analytic clamped-free frequencies of the beam section (Hz): bending 1, 2 and St-Venant torsion 1.

    f_b,k = (beta_k L)^2 / (2 pi L^2) sqrt(EI / m'), beta_1 L = 1.8751, beta_2 L = 4.6941;
    f_t,1 = (pi / 2) / (2 pi L) sqrt(GJ / I_p'), I_p' the polar mass moment per length.
    """
    s = wing_section(cfg)
    L = s.half_span
    fb = [(bl ** 2) / (2 * math.pi * L ** 2) * math.sqrt(s.ei_flap / s.mass_per_length) for bl in (1.875104069, 4.694091133)]
    ft = 1.0 / (4.0 * L) * math.sqrt(s.gj / s.j_polar)
    fe = 1.875104069 ** 2 / (2 * math.pi * L ** 2) * math.sqrt(s.ei_edge / s.mass_per_length)
    return {"bending 1": fb[0], "bending 2": fb[1], "torsion 1": ft, "chordwise 1": fe}


class BeamWing(WingModel):
    """Chain of ObjectBeamGeometricallyExact on NodeRigidBodyRotVecLG nodes along the mid-chord line.

    Beam axis at mid-chord (= COM and shear centre of the uniform plate); the chord is rigid per
    section. With a LE spar the section's mass centre moves forward of the beam axis: that
    offset cannot be represented in the GE beam section (only its inertia about the axis is
    included), so the spar's inertial bending-torsion coupling is missing in this model.
    Node local axes: x = span outward, y = -side * chord (LE<-TE for the right wing), z = normal.
    Strip loads: force and moment about the mid-chord point, shared between the two nodes of the
    element with the same hat weights that interpolate the section state (virtual work).
    """

    model = "beam"
    beam_node = "RotVecLG"

    def build(self, mbs, root_body, root_local_HT, gravity):
        exu = _exu()
        import exudyn.itemInterface as ii
        from exudyn import rigidBodyUtilities as rbu

        s, cfg = self.section, self.cfg
        ne = cfg.structure.beam_elements
        L, c = self.half_span, self.chord
        self.s_nodes = np.linspace(0.0, L, ne + 1)
        h = L / ne
        R_nr = np.column_stack([[0.0, self.side, 0.0], [-self.side, 0.0, 0.0], [0.0, 0.0, 1.0]])
        self.R_nr = R_nr
        p_r, R_r = self.root_HT0[:3, 3], self.root_HT0[:3, :3]
        Rn = R_r @ R_nr
        rv = list(rbu.RotationMatrix2RotationVector(Rn))
        om_l = list(Rn.T @ self._om_root0)
        self.nodes = []
        for si in self.s_nodes:
            p = p_r + R_r @ np.array([c / 2.0, self.side * si, 0.0])
            v = _frame_point_velocity(self._v_root0, self._om_root0, p_r, p)
            if self.beam_node == "EP":
                ep = rbu.RotationMatrix2EulerParameters(Rn)
                ep_t = rbu.AngularVelocity2EulerParameters_t(self._om_root0, ep)
                self.nodes.append(mbs.AddNode(ii.NodeRigidBodyEP(referenceCoordinates=list(p) + list(ep),
                                                                 initialVelocities=list(v) + list(ep_t))))
            else:
                self.nodes.append(mbs.AddNode(ii.NodeRigidBodyRotVecLG(referenceCoordinates=list(p) + rv,
                                                                       initialVelocities=list(v) + om_l)))
        sec = exu.BeamSection()
        K6 = np.diag([s.ea, s.ga, s.ga, s.gj, s.ei_flap, s.ei_edge])
        sec.stiffnessMatrix = K6
        f1 = euler_bernoulli_frequencies(cfg)["bending 1"]
        self.beta = _stiffness_damping_beta(cfg, f1)
        sec.dampingMatrix = self.beta * K6  # ignored by Exudyn 1.13.6, see the dampers below
        sec.inertia = np.diag([s.j_polar, s.j_flap, s.j_edge])
        sec.massPerLength = s.mass_per_length
        self.K6, self.h = K6, h
        self.elements = [mbs.AddObject(ii.ObjectBeamGeometricallyExact(
            nodeNumbers=[self.nodes[k], self.nodes[k + 1]], length=h, sectionData=sec)) for k in range(ne)]
        self.markers = [mbs.AddMarker(ii.MarkerNodeRigid(nodeNumber=n)) for n in self.nodes]
        # Measured in Exudyn 1.13.6: BeamSection.dampingMatrix is NOT transferred to
        # ObjectBeamGeometricallyExact (GetObject shows zeros, a free decay does not decay).
        # Stiffness-proportional damping is therefore added per element as a co-rotating
        # rigid-body damper between its two nodes (frame of the first node: x = span), acting on
        # the stretching rate and the relative angular velocity with beta * (EA, GJ, EI_f, EI_e)/h;
        # for bending and torsion this is beta times the element's strain-energy rate.
        self.dampers = []
        if self.beta > 0.0:
            Dd = self.beta * np.diag([s.ea, 0.0, 0.0, s.gj, s.ei_flap, s.ei_edge]) / h
            for k in range(ne):
                self.dampers.append(mbs.AddObject(ii.ObjectConnectorRigidBodySpringDamper(
                    markerNumbers=[self.markers[k], self.markers[k + 1]], stiffness=np.zeros((6, 6)),
                    damping=Dd)))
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
        self._joint_in_root = np.eye(4)
        self._joint_in_root[:3, :3] = R_nr
        self._joint_in_root[:3, 3] = [c / 2.0, 0.0, 0.0]
        m0 = mbs.AddMarker(ii.MarkerBodyRigid(bodyNumber=root_body, localHT=root_local_HT @ self._joint_in_root))
        self.clamp_joint = mbs.AddObject(ii.ObjectJointGeneric(markerNumbers=[m0, self.markers[0]], constrainedAxes=[1] * 6))
        self._k, self._w0, self._w1 = _lin_weights(self.strip_y, self.s_nodes)
        Wb = np.zeros((self.n, ne + 1))
        r = np.arange(self.n)
        Wb[r, self._k], Wb[r, self._k + 1] = self._w0, self._w1
        self._Wb, self._Wb_T = Wb, Wb.T.copy()

    def _read_nodes(self, mbs, acc=True):
        exu = _exu()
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
        if not hasattr(self, "_rot_idx"):
            self._rot_idx = np.array([mbs.GetNodeODE2Index(n) + 3 for n in nodes])[:, None] + np.arange(3)[None, :]
        AL = np.einsum("nij,nj->ni", R, qtt[self._rot_idx])
        return P, V, W, R, A, AL

    def section_state(self, mbs) -> SectionState:
        P, V, W, R, A, AL = self._read_nodes(mbs)
        X = self._Wb @ np.hstack([P, V, A, W, AL, R[:, :, 1], R[:, :, 2]])  # hat interpolation
        pm, vm, am, om, al = X[:, 0:3], X[:, 3:6], X[:, 6:9], X[:, 9:12], X[:, 12:15]
        e_c = _unit(-self.side * X[:, 15:18])
        en = X[:, 18:21]
        e_n = _unit(en - np.sum(en * e_c, 1)[:, None] * e_c)
        hc = 0.5 * self.chord * e_c
        wr = _cross(om, hc)
        ar = _cross(al, hc) + _cross(om, wr)
        e_p = _cross(e_n, e_c)
        return SectionState(p_le=pm - hc, v_le=vm - wr, a_le=am - ar, e_c=e_c, e_n=e_n,
                            theta_dot=np.sum(om * e_p, 1), theta_ddot=np.sum(al * e_p, 1),
                            p_te=pm + hc, v_te=vm + wr, a_te=am + ar)

    def apply_strip_loads(self, mbs, f_le, f_te):
        f_le, f_te = self._check_loads(f_le, f_te)
        exu = _exu()
        ot = exu.OutputVariableType
        # section chord direction at the current iterate (same interpolation as section_state)
        R = np.array([mbs.GetNodeOutput(n, ot.RotationMatrix) for n in self.nodes]).reshape(-1, 3, 3)
        e_c = _unit(-self.side * (self._Wb @ R[:, :, 1]))
        hc = 0.5 * self.chord * e_c
        F = f_le + f_te
        M = _cross(hc, f_te - f_le)
        NF = self._Wb_T @ F  # transposed hat interpolation (virtual work)
        NM = self._Wb_T @ M
        for lf, lt, f, m in zip(self.loads_f, self.loads_t, NF, NM):
            mbs.SetLoadParameter(lf, "loadVector", f)
            mbs.SetLoadParameter(lt, "loadVector", m)

    def _tip_in_root(self, mbs):
        exu = _exu()
        ot = exu.OutputVariableType
        p_r, R_r = self.root_frame(mbs)
        p = np.asarray(mbs.GetNodeOutput(self.nodes[-1], ot.Position))
        R = np.asarray(mbs.GetNodeOutput(self.nodes[-1], ot.RotationMatrix)).reshape(3, 3)
        return R_r.T @ (p - p_r), R_r.T @ (-self.side * R[:, 1])

    def tip_deflection_m(self, mbs) -> float:
        return float(self._tip_in_root(mbs)[0][2])

    def tip_twist_deg(self, mbs) -> float:
        ec = self._tip_in_root(mbs)[1]
        return math.degrees(math.atan2(-ec[2], ec[0]))

    def momentum_rate(self, mbs) -> np.ndarray:
        exu = _exu()
        A = np.array([mbs.GetNodeOutput(n, exu.OutputVariableType.Acceleration) for n in self.nodes])
        return self.m_node @ A

    def kinetic_energy(self, mbs) -> float:
        P, V, W, R, _, _ = self._read_nodes(mbs, acc=False)
        Wl = np.einsum("nji,nj->ni", R, W)
        return 0.5 * float(self.m_node @ np.sum(V * V, 1) + np.sum(self.J_node * Wl * Wl))

    def elastic_energy(self, mbs) -> float:
        """Sum over elements of h/2 e^T K6 e with the (element-constant) strains and curvatures."""
        exu = _exu()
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
    those nodes with the same weights.
    """

    model = "ffrf"

    def build(self, mbs, root_body, root_local_HT, gravity):
        import exudyn.itemInterface as ii
        from exudyn.FEM import FEMinterface, HCBstaticModeSelection

        cfg = self.cfg
        fe = _plate_model_cached(cfg.wing, cfg.structure)
        mesh, cp = fe["mesh"], fe["condensed"]
        P = np.tile([1.0, float(self.side), 1.0], mesh.n_nodes)
        Kmir = sp_diag(P) @ cp.K @ sp_diag(P)
        pos = mesh.nodes * np.array([1.0, self.side, 1.0])
        fem = FEMinterface()
        fem.nodes = {"Position": pos}
        fem.massMatrix = cp.M
        fem.stiffnessMatrix = Kmir.tocsr()
        els = mesh.elements
        fem.elements = [{"Name": "plate", "Quad4": els}]
        fem.surface = [{"Name": "plate", "Trigs": np.vstack([els[:, [0, 1, 2]], els[:, [0, 2, 3]]])}]
        nm = cfg.structure.modes
        fem.ComputeHurtyCraigBamptonModes(boundaryNodesList=[mesh.root_nodes], nEigenModes=nm,
                                          useSparseSolver=False, computationMode=HCBstaticModeSelection.RBE2)
        self.fem = fem
        self.freqs_hz = np.asarray(fem.GetEigenFrequenciesHz())
        self.beta = _stiffness_damping_beta(cfg, self.freqs_hz[0])
        p_r, R_r = self.root_HT0[:3, 3], self.root_HT0[:3, :3]
        g = [0.0, 0.0, -cfg.structure.gravity_m_s2] if gravity else [0.0, 0.0, 0.0]
        d = mbs.CreateFFRFReducedOrderObject(
            name=f"wing{self.side:+d}", femInterface=fem, referencePosition=list(p_r),
            referenceRotationMatrix=R_r, initialVelocity=list(self._v_root0),
            initialAngularVelocity=list(self._om_root0), stiffnessProportionalDamping=self.beta,
            gravity=g, showMarkers=False)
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
        self._joint_in_root = np.eye(4)
        self.clamp_joint = mbs.AddObject(ii.ObjectJointGeneric(markerNumbers=[self.root_marker, m_frame],
                                                               constrainedAxes=[1] * 6))
        # LE / TE node lines and strip weights along the span
        self.le_nodes, self.te_nodes = mesh.le_nodes, mesh.te_nodes
        s_nodes = np.linspace(0.0, mesh.span, mesh.n_span + 1)
        self._k, self._w0, self._w1 = _lin_weights(self.strip_y, s_nodes)
        self._edge = np.concatenate([self.le_nodes, self.te_nodes])
        self._rows = (self._edge[:, None] * 3 + np.arange(3)[None, :])  # (2(ns+1), 3)
        self._Psi_edge = self.Psi[self._rows.ravel()].reshape(len(self._edge), 3, -1)
        self._x_edge = pos[self._edge]
        ne = len(self.le_nodes)
        self._ne = ne
        # Interpolation matrices over the edge nodes [LE nodes, TE nodes]: rows = strips.
        # W_le / W_te give the LE / TE points, D the span tangent (LE + TE segment differences).
        # apply_strip_loads uses the same rows (Psi_s): the same weights (virtual work).
        n, k, w0, w1 = self.n, self._k, self._w0, self._w1
        r = np.arange(n)
        W = np.zeros((3 * n, 2 * ne))
        W[r, k], W[r, k + 1] = w0, w1
        W[n + r, ne + k], W[n + r, ne + k + 1] = w0, w1
        W[2 * n + r, k], W[2 * n + r, k + 1] = -1.0, 1.0
        W[2 * n + r, ne + k], W[2 * n + r, ne + k + 1] = -1.0, 1.0
        self._W = W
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
        # without matrices on the modal node.
        self.load_frame_force = mbs.AddLoad(ii.LoadForceVector(markerNumber=m_frame, loadVector=[0.0, 0.0, 0.0]))
        self.load_frame_torque = mbs.AddLoad(ii.LoadTorqueVector(markerNumber=m_frame, loadVector=[0.0, 0.0, 0.0]))
        z = np.zeros((nm, nm))
        self._mbs = mbs
        self.modal_force_object = mbs.AddObject(ii.ObjectGenericODE2(
            nodeNumbers=[self.node_modal], massMatrix=z, stiffnessMatrix=z, dampingMatrix=z,
            forceVector=np.zeros(nm)))
        self._Psi_pts = self._Psi_s[:6 * n]      # (2n*3, nm): LE then TE point rows
        self._x_pts = self._x_s[:2 * n]
        self._M_aero = self._D_aero = None
        # node masses m_i (column sums of M_w) summed for momentum_rate: m, sum m_i x_ref,i,
        # sum m_i Psi_i (3 x modes)
        m = self.M_w.sum(0)
        self._m_sums = (float(m.sum()), m @ self.x_ref, np.einsum("i,icm->cm", m, self.Psi.reshape(len(m), 3, -1)))

    def _frame(self, mbs, acc=True):
        exu = _exu()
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
        al_l = np.asarray(mbs.GetNodeOutput(n, ot.AngularAccelerationLocal)) if self._has_al(mbs) else self._al_local(mbs, R)
        qtt = np.asarray(mbs.GetNodeOutput(self.node_modal, ot.Coordinates_tt))
        return p0, R, v0, om_l, a0, al_l, q, qt, qtt

    def _has_al(self, mbs):
        if not hasattr(self, "_al_ok"):
            exu = _exu()
            try:
                mbs.GetNodeOutput(self.node_rigid, exu.OutputVariableType.AngularAccelerationLocal)
                self._al_ok = True
            except Exception:  # noqa: BLE001 - capability probe
                self._al_ok = False
        return self._al_ok

    def _al_local(self, mbs, R):
        exu = _exu()
        return R.T @ np.asarray(mbs.GetNodeOutput(self.node_rigid, exu.OutputVariableType.AngularAcceleration))

    def _edge_kin(self, mbs, acc=True):
        p0, R, v0, om, a0, al, q, qt, qtt = self._frame(mbs, acc)
        x = self._x_edge + self._Psi_edge @ q
        ut = self._Psi_edge @ qt
        wx = _cross(om, x)
        P = p0 + x @ R.T
        V = v0 + (wx + ut) @ R.T
        A = None
        if acc:
            utt = self._Psi_edge @ qtt
            A = a0 + (_cross(al, x) + _cross(om, wx) + 2.0 * _cross(om, ut) + utt) @ R.T
        return P, V, A

    def strip_rows(self, mbs):
        """[P, V, A] (3n, 9) of the strip rows of W (LE points, TE points, span tangents), global.

        Same values as ``W @ [P, V, A]`` of the edge nodes (``_edge_kin``), by linearity: local
        x = x_s + Psi_s q, u_t = Psi_s q_t, u_tt = Psi_s q_tt, then with S(w) v = w x v
        P = p0 + R x,  V = v0 + R (S(om) x + u_t),
        A = a0 + R ((S(al) + S(om)^2) x + 2 S(om) u_t + u_tt)   (om, al: frame-local),
        written as one (3n, 9) @ (9, 9) product; p0, v0, a0 enter the point rows only
        (tangent rows have weights summing to 0).
        """
        ot = _exu().OutputVariableType
        g, nr, nm = mbs.GetNodeOutput, self.node_rigid, self.node_modal
        # frame: origin p0, v0, a0; rotation R; angular velocity / acceleration (global), and
        # the modal coordinates with their rates -- 9 reads per wing and residual
        p0, v0, a0 = g(nr, ot.Position), g(nr, ot.Velocity), g(nr, ot.Acceleration)
        R = np.reshape(g(nr, ot.RotationMatrix), (3, 3))
        # frame-local angular velocity; the angular acceleration is read global (EP nodes offer
        # no local one) and turned with R^T, as _frame does
        Sw = _skew(g(nr, ot.AngularVelocityLocal))
        Sa = _skew(R.T @ g(nr, ot.AngularAcceleration))
        Q = np.array([g(nm, ot.Coordinates), g(nm, ot.Coordinates_t), g(nm, ot.Coordinates_tt)]).T
        self._read = (R, Q)       # this iterate's frame rotation and modal coordinates (apply_strip_loads)
        U = self._Psi_s @ Q                                    # (9n, 3): [point*comp, which]
        X = U.reshape(-1, 3, 3).transpose(0, 2, 1).reshape(-1, 9)   # (3n, [x, u_t, u_tt])
        X[:, 0:3] += self._x_s
        RSw = R @ Sw
        B = np.zeros((9, 9))
        self._last_R, self._last_B = R, B          # for mode_row_changes / modal_force
        B[0:3, 0:3] = B[3:6, 3:6] = B[6:9, 6:9] = R.T
        B[0:3, 3:6] = RSw.T
        B[0:3, 6:9] = (R @ (Sa + Sw @ Sw)).T
        B[3:6, 6:9] = 2.0 * RSw.T
        out = X @ B
        out += self._w_sum * np.concatenate([p0, v0, a0])[None, :]
        return out

    def section_state(self, mbs) -> SectionState:
        return _sections_from_rows([self.strip_rows(mbs)], [self.side])

    def apply_strip_loads(self, mbs, f_le, f_te, same_iterate=False):
        """``same_iterate=True``: the state was read by section_state / section_states for this
        same iterate (the coupling's residual): reuse that read instead of reading again."""
        f_le, f_te = self._check_loads(f_le, f_te)
        if same_iterate:
            R, Qr = self._read
        else:
            ot = _exu().OutputVariableType
            g = mbs.GetNodeOutput
            R = np.reshape(g(self.node_rigid, ot.RotationMatrix), (3, 3))
            Qr = np.array([g(self.node_modal, ot.Coordinates), g(self.node_modal, ot.Coordinates_t),
                           g(self.node_modal, ot.Coordinates_tt)]).T
        q = Qr[:, 0]
        # strip points in the frame (current deformation), the forces in frame axes
        x = self._x_pts + (self._Psi_pts @ q).reshape(-1, 3)
        f = np.concatenate([f_le, f_te])
        f_loc = f @ R                                   # R^T f_i, row-wise
        C = x.T @ f_loc                                 # sum_i x_i f_i^T: its skew part is sum x_i x f_i
        m_loc = np.array([C[1, 2] - C[2, 1], C[2, 0] - C[0, 2], C[0, 1] - C[1, 0]])
        mbs.SetLoadParameter(self.load_frame_force, "loadVector", f.sum(0))
        mbs.SetLoadParameter(self.load_frame_torque, "loadVector", R @ m_loc)
        Q = f_loc.ravel() @ self._Psi_pts
        if self._M_aero is not None:
            # The aerodynamic load derivatives sit in the object's mass and damping matrices
            # (set_aero_matrices) only for Newton's iteration matrix: the same terms at the
            # current iterate go into the force vector, so the residual is unchanged.
            Q = Q + self._M_aero @ Qr[:, 2] + self._D_aero @ Qr[:, 1]
        mbs.SetObjectParameter(self.modal_force_object, "forceVector", Q)

    @property
    def n_modes(self) -> int:
        """Number of modal coordinates q of the reduced (Craig-Bampton) wing."""
        return self._Psi_s.shape[1]

    def mode_row_changes(self, dq):
        """Changes of the last :meth:`strip_rows` read when one modal velocity or acceleration
        moves by ``dq``: ``(d_vel, d_acc)``, each (n_modes, 3n, 9); copy j moves q_t,j
        (q_tt,j). By linearity of the rows in [q_t, q_tt] (see strip_rows):
        d[P, V, A] = (Psi_s,j dq) @ B[block], block = the u_t or u_tt rows of B."""
        B = self._last_B
        P = self._Psi_s.reshape(-1, 3, self.n_modes) * dq           # (3n, 3, nm)
        return (np.einsum("rcm,ck->mrk", P, B[3:6]), np.einsum("rcm,ck->mrk", P, B[6:9]))

    def modal_force(self, f_le, f_te, R=None):
        """Modal generalized forces sum Psi_s,i^T R^T f_i of strip point forces (frame rotation
        R; default: that of the last strip_rows read)."""
        R = self._last_R if R is None else R
        return (np.concatenate([f_le, f_te]) @ R).ravel() @ self._Psi_pts

    def set_aero_matrices(self, M, D):
        """Put -dQ_aero/dq_tt and -dQ_aero/dq_t (modal, nm x nm) in Newton's iteration matrix.

        They are the mass and damping matrices of the modal ObjectGenericODE2; apply_strip_loads
        adds M q_tt + D q_t of the current iterate to its force vector, so they cancel in every
        residual: the equations (and their solution) stay those of the structure loaded by the
        strips; only the Newton matrix gains the aerodynamic load derivatives that Exudyn does
        not compute for loads (apparent mass, lag, aerodynamic damping).
        """
        M = np.asarray(M, float)
        D = np.asarray(D, float)
        mbs = self._mbs
        mbs.SetObjectParameter(self.modal_force_object, "massMatrix", M)
        mbs.SetObjectParameter(self.modal_force_object, "dampingMatrix", D)
        self._M_aero, self._D_aero = M, D

    def _tip_local(self, mbs):
        exu = _exu()
        q = np.asarray(mbs.GetNodeOutput(self.node_modal, exu.OutputVariableType.Coordinates))
        u = self._Psi_edge @ q
        return u[self._ne - 1], u[-1]  # tip LE, tip TE (frame = root frame)

    def tip_deflection_m(self, mbs) -> float:
        le, te = self._tip_local(mbs)
        return float(0.5 * (le[2] + te[2]))

    def tip_twist_deg(self, mbs) -> float:
        le, te = self._tip_local(mbs)
        return math.degrees(math.atan2(-(te[2] - le[2]), self.chord + te[0] - le[0]))

    def elastic_energy(self, mbs) -> float:
        exu = _exu()
        q = np.asarray(mbs.GetNodeOutput(self.node_modal, exu.OutputVariableType.Coordinates))
        return float(0.5 * q @ self.K_red @ q)

    def _all_kin(self, mbs, acc):
        p0, R, v0, om, a0, al, q, qt, qtt = self._frame(mbs, acc)
        x = self.x_ref + (self.Psi @ q).reshape(-1, 3)
        ut = (self.Psi @ qt).reshape(-1, 3)
        wx = _cross(om, x)
        V = v0 + (wx + ut) @ R.T
        A = None
        if acc:
            utt = (self.Psi @ qtt).reshape(-1, 3)
            A = a0 + (_cross(al, x) + _cross(om, wx) + 2.0 * _cross(om, ut) + utt) @ R.T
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
        Sw = _skew(om)
        local = (_skew(al) + Sw @ Sw) @ X1 + 2.0 * (Sw @ U1) + m_Psi @ qtt
        return m_tot * a0 + R @ local

    def kinetic_energy(self, mbs) -> float:
        V, _ = self._all_kin(mbs, False)
        return 0.5 * float(np.sum(V * (self.M_w @ V)))


def _rowdot(a, b):
    return np.einsum("ij,ij->i", a, b)


def _sections_from_rows(rows, sides) -> SectionState:
    """Section states of one or more plate wings from their strip rows (``FFRFWing.strip_rows``).

    ``rows``: list of (3n_i, 9) arrays [P, V, A] of the LE points, TE points and span tangents
    (LE + TE line differences) of wing i; ``sides``: the wings' sides. Strips come out in wing
    order. Section frame (DESIGN.md): e_c along TE - LE; e_n = side * (e_c x tangent),
    normalised (up for both wings); pitch rate theta_dot = -(v_TE - v_LE) . e_n / c and its
    rate with the chord-length rate neglected (the chord is nearly inextensible). Several
    wings in one call: the same vectorized work for all strips at once.
    """
    ns = [len(X) // 3 for X in rows]
    if len(rows) == 1:
        X, n = rows[0], ns[0]
        le, te, tn = X[:n], X[n:2 * n], X[2 * n:]
        side = float(sides[0])
    else:
        le = np.concatenate([X[:n] for X, n in zip(rows, ns)])
        te = np.concatenate([X[n:2 * n] for X, n in zip(rows, ns)])
        tn = np.concatenate([X[2 * n:] for X, n in zip(rows, ns)])
        side = np.repeat(np.asarray(sides, float), ns)[:, None]
    p_le, v_le, a_le = le[:, 0:3], le[:, 3:6], le[:, 6:9]
    p_te, v_te, a_te = te[:, 0:3], te[:, 3:6], te[:, 6:9]
    tan, tan_t = tn[:, 0:3], tn[:, 3:6]
    d = p_te - p_le
    inv_c = 1.0 / np.sqrt(_rowdot(d, d))
    e_c = d * inv_c[:, None]
    dv = v_te - v_le
    ec_t = (dv - e_c * _rowdot(e_c, dv)[:, None]) * inv_c[:, None]
    m = len(d)
    # e_c x tan, ec_t x tan and e_c x tan_t in one row-wise cross product
    cr = _cross(np.concatenate([e_c, ec_t, e_c]), np.concatenate([tan, tan, tan_t]))
    nr = side * cr[:m]
    nr_t = side * (cr[m:2 * m] + cr[2 * m:])
    inv_n = 1.0 / np.sqrt(_rowdot(nr, nr))
    e_n = nr * inv_n[:, None]
    en_t = (nr_t - e_n * _rowdot(e_n, nr_t)[:, None]) * inv_n[:, None]
    theta_dot = -_rowdot(dv, e_n) * inv_c
    theta_ddot = -(_rowdot(a_te - a_le, e_n) + _rowdot(dv, en_t)) * inv_c
    return SectionState(p_le=p_le, v_le=v_le, a_le=a_le, e_c=e_c, e_n=e_n, theta_dot=theta_dot,
                        theta_ddot=theta_ddot, p_te=p_te, v_te=v_te, a_te=a_te)


def section_states(wings, mbs) -> SectionState:
    """One SectionState for all strips of ``wings`` (in order), as the coupling needs them.

    Plate (ffrf) wings are read together (:func:`_sections_from_rows`); other models per wing,
    concatenated.
    """
    if wings and all(isinstance(w, FFRFWing) for w in wings):
        return _sections_from_rows([w.strip_rows(mbs) for w in wings], [w.side for w in wings])
    sts = [w.section_state(mbs) for w in wings]
    if len(sts) == 1:
        return sts[0]
    return SectionState(**{k: np.concatenate([getattr(s, k) for s in sts])
                           for k in SectionState.__dataclass_fields__})


def sp_diag(v):
    import scipy.sparse as sps
    return sps.diags(v)


@functools.lru_cache(maxsize=4)
def _plate_model_cached(wing, structure):
    """build_plate_model for the (hashable, frozen) wing and structure sections: both wings of
    a rig, and the cases of a sweep that vary only the motion or flow, share one plate model
    (the condensation is most of a run's start-up). Callers must not modify the arrays."""
    return build_plate_model(RunConfig(wing=wing, structure=structure))


def build_plate_model(cfg: RunConfig, *, n_span=None, n_chord=None):
    """Plate FE model of the right wing (root-frame coordinates): mesh, full (K, M), condensed model."""
    from . import plate_fe

    w, st = cfg.wing, cfg.structure
    p = w.structure.plate
    mesh = plate_fe.PlateMesh(w.chord_m, w.half_span_m, n_chord or st.chord_elements, n_span or st.span_elements)
    spar = None
    s = w.structure.spar
    if s.outer_diameter_m > 0.0:
        do, di = s.outer_diameter_m, s.outer_diameter_m - 2.0 * s.wall_thickness_m
        a_s, i_s = math.pi / 4 * (do ** 2 - di ** 2), math.pi / 64 * (do ** 4 - di ** 4)
        spar = {"ei": s.youngs_modulus_pa * i_s, "gj": s.shear_modulus_pa * 2 * i_s, "ea": s.youngs_modulus_pa * a_s,
                "mass_per_length": s.density_kg_m3 * a_s}
    K, M = plate_fe.assemble(mesh, e=p.youngs_modulus_pa, nu=p.poisson_ratio, t=p.thickness_m,
                             rho=p.density_kg_m3, spar=spar, g=p.shear_modulus_pa)
    return {"mesh": mesh, "K": K, "M": M, "condensed": plate_fe.condense(mesh, K, M, clamp_root=True)}


_MODEL_CLASSES = {"rigid": RigidWing, "beam": BeamWing, "ffrf": FFRFWing}



def add_wing(mbs, cfg: RunConfig, side: int, root_body: int, root_local_HT, strip_y, *,
             model=None, gravity=True, beam_node="RotVecLG") -> WingModel:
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
        beam_node: 'RotVecLG' (default, fastest in SolveDynamic) or 'EP' for the beam's nodes.
            Measured in Exudyn 1.13.6: SolveStatic does not converge for GE beams on RotVecLG
            nodes whose reference rotation is not the identity (even unloaded); EP nodes work.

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
    if beam_node not in ("RotVecLG", "EP"):
        raise ValueError(f"beam_node must be 'RotVecLG' or 'EP', got {beam_node!r}")
    w.beam_node = beam_node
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


# --------------------------------------------------------------------------------------------
# Clamped-wing frequencies with mode labels (exuflap info)


def _label_modes(measures):
    """measures: list of dicts {'bending','torsion','chordwise','axial'} -> labels 'bending 1', ..."""
    count = {}
    out = []
    for m in measures:
        kind = max(m, key=m.get)
        count[kind] = count.get(kind, 0) + 1
        out.append(f"{kind} {count[kind]}")
    return out


def clamped_frequencies(cfg: RunConfig, model: str = "beam", n: int = 6) -> list:
    """Lowest ``n`` natural frequencies of one wing clamped at its root, with mode labels.

    Returns ``[{'mode': 'bending 1', 'hz': ...}, ...]`` lowest first. Labels from the tip
    motion of each mode shape: flapwise (out-of-plane) translation -> 'bending', twist
    (half-chord times tip rotation about the span) -> 'torsion', in-plane chordwise translation
    -> 'chordwise', spanwise -> 'axial'.

    * 'beam': Exudyn ComputeODE2Eigenvalues of the GE-beam wing with the root node's
      coordinates constrained (dense solve).
    * 'ffrf': the Craig-Bampton fixed-interface eigenmodes of the reduced plate model (Exudyn
      FEMinterface.ComputeHurtyCraigBamptonModes) = clamped-root modes of the plate FE model.
    """
    exu = _exu()
    import exudyn.itemInterface as ii
    from exudyn.FEM import FEMinterface, HCBstaticModeSelection

    if model == "beam":
        SC = exu.SystemContainer()
        mbs = SC.AddSystem()
        g = mbs.AddObject(ii.ObjectGround())
        w = add_wing(mbs, cfg, 1, g, np.eye(4), [0.0], model="beam", gravity=False)
        mbs.Assemble()
        root = [mbs.GetNodeODE2Index(w.nodes[0]) + k for k in range(6)]
        old = exu.config.printToConsole
        exu.config.printToConsole = False
        try:
            hz, vec = mbs.ComputeODE2Eigenvalues(constrainedCoordinates=root, numberOfEigenvalues=n,
                                                 convert2Frequencies=True, ignoreAlgebraicEquations=True)
        finally:
            exu.config.printToConsole = old
        i0 = mbs.GetNodeODE2Index(w.nodes[-1])
        Rn = w.R_nr  # node axes in the root frame = global here
        meas = []
        for k in range(n):
            d = Rn.T @ vec[i0:i0 + 3, k]
            phi = vec[i0 + 3:i0 + 6, k]  # LG rotation vector increment, node-local axes
            meas.append({"axial": abs(d[0]), "chordwise": abs(d[1]), "bending": abs(d[2]),
                         "torsion": abs(phi[0]) * w.chord / 2.0})
        hz = np.asarray(hz)[:n]
    elif model == "ffrf":
        fe = build_plate_model(cfg)
        mesh, cp = fe["mesh"], fe["condensed"]
        fem = FEMinterface()
        fem.nodes = {"Position": mesh.nodes}
        fem.massMatrix, fem.stiffnessMatrix = cp.M, cp.K
        fem.ComputeHurtyCraigBamptonModes(boundaryNodesList=[mesh.root_nodes], nEigenModes=n,
                                          useSparseSolver=False, computationMode=HCBstaticModeSelection.RBE2)
        hz = np.asarray(fem.GetEigenFrequenciesHz())[:n]
        Psi = fem.modeBasis["matrix"]
        le, te = mesh.le_nodes[-1], mesh.te_nodes[-1]
        meas = []
        for k in range(n):
            ul, ut = Psi[3 * le:3 * le + 3, k], Psi[3 * te:3 * te + 3, k]
            meas.append({"bending": abs(ul[2] + ut[2]) / 2, "torsion": abs(ut[2] - ul[2]) / 2,
                         "chordwise": abs(ul[0] + ut[0]) / 2, "axial": abs(ul[1] + ut[1]) / 2})
    else:
        raise UserError(f"'{model}' has no clamped frequencies; allowed values: 'beam', 'ffrf'",
                        key="structure.model")
    labels = _label_modes(meas)
    order = np.argsort(hz)
    return [{"mode": labels[i], "hz": float(hz[i])} for i in order]
