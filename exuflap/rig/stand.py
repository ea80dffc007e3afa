"""Rig assembly in Exudyn 1.13: test stand with its load-cell joint, crank-rocker (or ideal) drive, wings.

:func:`build_rig` adds to an Exudyn ``MainSystem`` (before ``Assemble``):

* **Stand**: an ``ObjectRigidBody`` tied to ground by ONE ``ObjectJointGeneric`` with all six axes
  constrained; its ``ForceLocal`` (joint frame = global axes) is the load cell. Everything that
  moves hangs on the stand: flapping hinges and crank pivots.
* **Rig frame**: the stand, hinges and flapping axis are tilted nose-up by ``motion.pitch_deg``
  about +y (``R_rig = R_y(pitch)``, docs/DESIGN.md); flapping axis = rig x axis through the
  global origin; the mechanism moves in the rig's y-z plane. Gravity
  ``structure.gravity_m_s2`` along global -z (links here, wings in ``add_wing``).
* **Mechanism** (``motion.drive = 'crank-rocker'``, geometry from
  :class:`~exuflap.rig.crank_rocker.CrankRocker`): per side a crank, a coupler and a rocker, each an
  ``ObjectRigidBody`` (square bar ``rig.link_section_m``, density ``rig.link_density_kg_m3``) on a
  ``NodeRigidBodyRotVecLG`` at its centre of mass (the stand's node too: see :func:`_rigid_node`). Joints without redundant constraints: the rocker hinge
  and the crank-coupler pin are 5-axis revolutes (``ObjectJointGeneric`` [1,1,1,1,1,0], joint z =
  flapping axis); the coupler-rocker pin constrains only the two in-plane translations
  ([0,1,1,0,0,0]), so the undriven mechanism has exactly 1 DOF per side.
* **Drive**: each crank's pivot is a 6-axis ``ObjectJointGeneric`` whose rotation about the
  flapping axis is prescribed by a symbolic (C++) ``offsetUserFunction`` (exudyn-notes 2): the
  crank speed rises from rest with a C2 smooth-step ramp ``s(x) = 10x^3 - 15x^4 + 6x^5`` over
  ``rig.ramp_cycles`` flap cycles, ``psi(t) = psi_0 + omega T S(t/T)``, ``S(x) = int_0^x s =
  5x^4/2 - 3x^5 + x^6`` (S(1) = 1/2), then ``psi = omega t`` exactly
  (``psi_0 = omega T / 2`` makes the phase after the ramp that of Eq. 20). The two cranks turn in
  opposite senses (twin cranks geared together), mirror images in the rig's x-z plane, so both
  wings have the same flap angle at every instant (interface.md). The motor torque is the drive
  joints' ``TorqueLocal`` about the flapping axis, summed in the drive sense (power = torque x
  d psi/dt). A prescribed rotation rather than a velocity-level CoordinateConstraint because the
  crank rotates about a *tilted* axis, which no single node coordinate of a well-conditioned
  node describes (Rxyz has a gimbal lock at pitch 0 for this axis).
* ``motion.drive = 'sinusoid'``: no crank or coupler; the rocker hinge itself is the 6-axis drive
  joint with ``beta(t) = theta_0 + s(t/T) theta_1 sin(2 pi f t)`` (Eq. 20 exactly after the ramp;
  the C2 smooth step ``s(x)`` multiplies the amplitude, so the start is smooth), or with
  ``motion.flap_fourier_deg`` ``beta(t) = a0 + s(t/T) sum_n (a_n cos n w t + b_n sin n w t)``
  (the series exactly after the ramp). The reported "crank"
  angle is then the phase ``2 pi f t``; the motor torque is the rocker drive torque (power =
  torque x d beta/dt). A crank-rocker with ``motion.flap_amplitude_deg = 0`` (a steady case) has a
  zero-length crank; the rig then holds the rocker at theta_0 with the same 6-axis joint.
* **Wings**: ``add_wing(mbs, cfg, side, rocker_body, root_local_HT, strip_y)``
  (:func:`exuflap.rig.wings.add_wing`, the model of ``structure.model``) with the root frame on
  the rocker at the hinge, offset
  ``wing.root_offset_m`` along the span, chord along the rig x axis at beta = 0 pitched by
  ``motion.wing_pitch_deg`` about the span (``R_y``).
* ``rig.layout = 'half'``: only the right side. By mirror symmetry the full rig's load is twice the
  half rig's in x and z and zero in y: ``loadcell``, ``momentum_rate`` and ``motor_torque_Nm``
  return the full-rig equivalent (x, z and torque doubled, y set to 0).

**Load cell** (interface.md): the force of the rig on the stand in wind-tunnel axes, tared.
The stand does not move and carries no gravity load, so that force is ``-F_ground->stand``. The
tare is the at-rest, wind-off reading, which for any configuration at rest equals the weight of
all moving bodies ``M g (0, 0, -1)`` (static equilibrium of the moving bodies; exact for flexible
wings too, whatever their static sag), so the tared reading is ``-F_ground->stand - M g_vec``.
Wind off it equals ``-sum m a_cm`` of all moving bodies (the inertial part).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import UserError
from ..aero.geometry import rot_y
from ..aero_config import flap_series
from . import drawing, joints
from .crank_rocker import CrankRocker

_STAND_MASS_KG = 1.0         # immaterial for the tared load cell (fully constrained, no gravity load)
_STAND_INERTIA = 0.01


def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


_A_Z = rot_y(0.5 * math.pi)   # joint frame whose local z is the body's local x (flapping axis)


def _ht(R=np.eye(3), p=(0.0, 0.0, 0.0)):
    h = np.eye(4)
    h[:3, :3] = R
    h[:3, 3] = p
    return h


def _exu():
    import exudyn as exu
    return exu


def _angle_about_x(R_rel):
    """Rotation angle of a matrix R_x(a) (rel. rotation about the flapping axis)."""
    return math.atan2(R_rel[2, 1], R_rel[1, 1])


# ------------------------------------------------------------------------------------------------
# Moving rigid links


@dataclass
class LinkBody:
    """A rigid link (square bar) on a NodeRigidBodyRotVecLG at its centre of mass."""

    name: str
    node: int
    body: int
    mass_kg: float
    J_body: np.ndarray            # inertia about the COM, body axes
    R0: np.ndarray                # reference rotation (global)
    gravity: float
    ends_local: np.ndarray = None  # (2, 3) the link's two pin points, body axes from the COM

    def momentum_rate(self, mbs) -> np.ndarray:
        """m a_cm, global (N)."""
        ot = _exu().OutputVariableType
        return self.mass_kg * np.asarray(mbs.GetNodeOutput(self.node, ot.Acceleration))

    def kinetic_energy(self, mbs) -> float:
        ot = _exu().OutputVariableType
        v = np.asarray(mbs.GetNodeOutput(self.node, ot.Velocity))
        om = np.asarray(mbs.GetNodeOutput(self.node, ot.AngularVelocityLocal))
        return 0.5 * self.mass_kg * float(v @ v) + 0.5 * float(om @ self.J_body @ om)

    def gravitational_energy(self, mbs) -> float:
        ot = _exu().OutputVariableType
        return self.mass_kg * self.gravity * float(mbs.GetNodeOutput(self.node, ot.Position)[2])

    def rotation(self, mbs) -> np.ndarray:
        ot = _exu().OutputVariableType
        return np.asarray(mbs.GetNodeOutput(self.node, ot.RotationMatrix)).reshape(3, 3)

    def ends(self, mbs) -> np.ndarray:
        """(2, 3) global positions of the link's two pins (the bar's ends)."""
        ot = _exu().OutputVariableType
        p = np.asarray(mbs.GetNodeOutput(self.node, ot.Position))
        return p + self.ends_local @ self.rotation(mbs).T


def _rigid_node(mbs, position, R):
    """A rigid-body node at rest at ``position`` with rotation ``R``: NodeRigidBodyRotVecLG (Lie
    group: no algebraic equation per node). With Euler-parameter nodes the crank-rocker's Newton
    iterations stalled at the second iterate of every step (contraction ~0.9, wind off and with
    full Newton alike; the LG nodes' ~0.06), one residual evaluation more a step
    (docs/validation.md section 4); exudyn-notes 4 measured the same on the beam wing."""
    import exudyn.itemInterface as ii
    from exudyn import rigidBodyUtilities as rbu

    rv = rbu.RotationMatrix2RotationVector(np.asarray(R, float))
    return mbs.AddNode(ii.NodeRigidBodyRotVecLG(referenceCoordinates=list(np.asarray(position, float)) + list(rv)))


def _add_bar(mbs, name, p0, p1, R_body, cfg, gravity, *, extra_mass=None):
    """Square bar from p0 to p1 (global) as a rigid body with body rotation R_body."""
    import exudyn.itemInterface as ii

    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    L = float(np.linalg.norm(p1 - p0))
    s = cfg.rig.link_section_m
    m = cfg.rig.link_density_kg_m3 * s * s * L
    u = R_body.T @ ((p1 - p0) / L)
    # Slender square bar: about its axis m s^2/6, across m (L^2 + s^2)/12.
    i_ax, i_perp = m * s * s / 6.0, m * (L * L + s * s) / 12.0
    J = i_ax * np.outer(u, u) + i_perp * (np.eye(3) - np.outer(u, u))
    com = 0.5 * (p0 + p1)
    ends_local = (np.array([p0, p1]) - com) @ R_body
    node = _rigid_node(mbs, com, R_body)
    body = mbs.AddObject(ii.ObjectRigidBody(
        nodeNumber=node, mass=m, inertia=[J[0, 0], J[1, 1], J[2, 2], J[1, 2], J[0, 2], J[0, 1]],
        visualization=ii.VObjectRigidBody(graphicsData=drawing.bar_graphics(*ends_local, s))))
    if gravity > 0.0:
        mk = mbs.AddMarker(ii.MarkerBodyMass(bodyNumber=body))
        mbs.AddLoad(ii.LoadMassProportional(markerNumber=mk, loadVector=[0.0, 0.0, -gravity]))
    return LinkBody(name=name, node=node, body=body, mass_kg=m, J_body=J, R0=R_body.copy(), gravity=gravity,
                    ends_local=ends_local), com


def _marker(mbs, body, R_body, com, p_global, R_local=np.eye(3)):
    import exudyn.itemInterface as ii
    return mbs.AddMarker(ii.MarkerBodyRigid(bodyNumber=body, localHT=_ht(R_local, R_body.T @ (np.asarray(p_global) - com))))


# ------------------------------------------------------------------------------------------------
# Rig


@dataclass
class Rig:
    """Handle of the built rig (item numbers, read-outs). See the module docstring for frames.

    ``wings``: list of WingModel, right first; ``links``: the LinkBody list; ``bodies``: links +
    wings (everything that moves; each has ``momentum_rate(mbs)`` and ``kinetic_energy(mbs)``).
    """

    cfg: object
    R_rig: np.ndarray
    mechanism: CrankRocker | None
    stand_body: int
    stand_joint: int
    drive_joints: list
    sides: list
    rockers: list
    cranks: list
    links: list
    wings: list
    omega: float
    half: bool
    gravity: float
    stand_segments: np.ndarray = None   # (m, 2, 3) the stand's outline, global (rig.drawing)
    psi0: float = 0.0             # crank angle at t = 0 (after the ramp's phase shift)
    beta0: float = 0.0            # flap angle at t = 0
    ramp_s: float = 0.0           # duration of the crank's start-up ramp
    _keep: list = field(default_factory=list)
    _pre_step: list = field(default_factory=list)
    _pre_newton: list = field(default_factory=list)
    _post_newton: list = field(default_factory=list)
    _post_step: list = field(default_factory=list)

    # -- composition ------------------------------------------------------------------------
    @property
    def bodies(self) -> list:
        return list(self.links) + list(self.wings)

    @property
    def moving_mass_kg(self) -> float:
        return float(sum(b.mass_kg for b in self.links) + sum(w.mass_kg for w in self.wings))

    @property
    def layout_factor(self) -> np.ndarray:
        """Half rig -> full-rig equivalent: x and z doubled, y zero (mirror symmetry)."""
        return np.array([2.0, 0.0, 2.0]) if self.half else np.ones(3)

    # -- read-outs (valid on the current state: inside user functions or after a solve) ------
    def stand_force(self, mbs) -> np.ndarray:
        """Force of ground on the stand, global: the load-cell joint's reaction on its marker-1
        body (the stand; marker 0 is on ground; joint frame = global axes; exuflap.rig.joints)."""
        return joints.force_on(mbs, self.stand_joint, 1)

    def loadcell(self, mbs) -> np.ndarray:
        """Tared force of the rig on the stand, wind-tunnel axes (3,), full-rig equivalent."""
        f = -self.stand_force(mbs) - self.moving_mass_kg * np.array([0.0, 0.0, -self.gravity])
        return f * self.layout_factor

    def momentum_rate(self, mbs) -> np.ndarray:
        """sum m a_cm of all moving bodies (links + wings), global, full-rig equivalent."""
        tot = np.zeros(3)
        for b in self.bodies:
            tot += b.momentum_rate(mbs)
        return tot * self.layout_factor

    @property
    def link_names(self) -> list:
        """Names of :attr:`links` (``crank+1``, ``coupler+1``, ``rocker+1``, then side -1)."""
        return [b.name for b in self.links]

    def link_segments(self, mbs) -> np.ndarray:
        """(links, 2, 3) global pin points of every link (crank: pivot, pin; coupler: crank pin,
        rocker pin; rocker: hinge, pin), in :attr:`links` order."""
        return np.array([b.ends(mbs) for b in self.links])

    def flap_angle_rad(self, mbs) -> float:
        """Right rocker's rotation about the flapping axis (= the flap angle, tip up positive)."""
        r = self.rockers[0]
        return _angle_about_x(self.R_rig.T @ r.rotation(mbs))

    def flap_angle_left_rad(self, mbs) -> float:
        """Left wing's flap angle (tip up positive = rotation by -beta about the flapping axis)."""
        if len(self.rockers) < 2:
            return self.flap_angle_rad(mbs)
        return -_angle_about_x(self.R_rig.T @ self.rockers[1].rotation(mbs))

    def crank_angle_rad(self, mbs, t=None) -> float:
        """Right crank angle psi in [0, 2 pi) (Eq. 20 phase, see crank_rocker); sinusoid: 2 pi f t."""
        if self.mechanism is None or self.mechanism.is_steady:
            if t is None:
                raise ValueError("sinusoid drive: crank_angle_rad needs the time t (it is the phase 2 pi f t)")
            return float(np.mod(self.omega * t, 2 * np.pi))
        phi = _angle_about_x(self.R_rig.T @ self.cranks[0].rotation(mbs))
        return float(np.mod(phi - self.mechanism.phi_lower - 0.5 * np.pi, 2.0 * np.pi))

    def motor_torque_Nm(self, mbs) -> float:
        """Drive torque about the flapping axis in the drive sense, summed over sides (full-rig equivalent)."""
        # drive joints: marker 0 on the stand, marker 1 on the crank / rocker they drive
        tq = sum(s * joints.torque_on_z(mbs, j, 1) for s, j in zip(self.sides, self.drive_joints))
        return tq * (2.0 if self.half else 1.0)

    def _driven_bodies(self):
        if self.mechanism is None or self.mechanism.is_steady:
            return self.rockers
        return self.cranks

    def motor_power_W(self, mbs) -> float:
        """Drive power sum(torque . omega) of the driven bodies (full-rig equivalent)."""
        ot = _exu().OutputVariableType
        ax = self.R_rig[:, 0]
        p = 0.0
        for j, b in zip(self.drive_joints, self._driven_bodies()):
            om = float(np.asarray(mbs.GetNodeOutput(b.node, ot.AngularVelocity)) @ ax)
            p += joints.torque_on_z(mbs, j, 1) * om
        return p * (2.0 if self.half else 1.0)

    def kinetic_energy(self, mbs) -> float:
        return float(sum(b.kinetic_energy(mbs) for b in self.bodies))

    def elastic_energy(self, mbs) -> float:
        return float(sum(w.elastic_energy(mbs) for w in self.wings))

    def gravitational_energy(self, mbs) -> float:
        """m g z of links and wings (every wing model provides its own)."""
        e = sum(b.gravitational_energy(mbs) for b in self.links)
        for w in self.wings:
            e += w.gravitational_energy(mbs)
        return float(e)

    # -- user-function hooks (Exudyn takes one function of each kind; the rig multiplexes) --
    def add_pre_step(self, fn):
        """fn(mbs, t) -> bool, before each step (state = last accepted step, t = its time)."""
        self._pre_step.append(fn)

    def add_pre_newton(self, fn):
        """fn(mbs, t, newton_it, discontinuous_it), before each residual evaluation."""
        self._pre_newton.append(fn)

    def add_post_newton(self, fn):
        """fn(mbs, t) -> [error, recommended_step] after each Newton solve (discontinuous iterations)."""
        self._post_newton.append(fn)

    def add_post_step(self, fn):
        """fn(mbs, t) -> bool, after each accepted step."""
        self._post_step.append(fn)

    def install_user_functions(self, mbs):
        """Register the multiplexed hooks with Exudyn (only the kinds that have functions)."""
        def chain_bool(fns):
            if len(fns) == 1:
                f0 = fns[0]
                return lambda mbs, t: f0(mbs, t) is not False
            return lambda mbs, t: all([f(mbs, t) is not False for f in fns])

        if self._pre_step:
            mbs.SetPreStepUserFunction(chain_bool(list(self._pre_step)))
        if self._pre_newton:
            fns_pn = list(self._pre_newton)

            def pre_newton(mbs, t, it, dit):
                for f in fns_pn:
                    f(mbs, t, it, dit)
            mbs.SetPreNewtonResidualUserFunction(pre_newton)
        if self._post_newton:
            fns_po = list(self._post_newton)

            def post_newton(mbs, t):
                err, step = 0.0, -1.0
                for f in fns_po:
                    e, s = f(mbs, t)
                    err = max(err, float(e))
                    if s > 0:
                        step = s if step <= 0 else min(step, s)
                return [err, step]
            mbs.SetPostNewtonUserFunction(post_newton)
        if self._post_step:
            mbs.SetPostStepUserFunction(chain_bool(list(self._post_step)))


# ------------------------------------------------------------------------------------------------
# Drive schedules (symbolic C++ offset functions; the sinusoid's plain-float twin for checks)


def series_schedule(t, series, T):
    """beta(t) - a0 = s(t/T) (series(t) - a0): the sinusoid drive's flap angle for a
    :class:`~exuflap.aero.flap.FlapSeries` (the series after the ramp)."""
    t = np.asarray(t, float)
    wave = series.angle(t) - series.a0
    if T <= 0.0:
        return wave
    x = np.clip(t / T, 0.0, 1.0)
    return x ** 3 * (10.0 - 15.0 * x + 6.0 * x * x) * wave


def sinusoid_schedule(t, omega, theta_1, T):
    """beta(t) - theta_0 = s(t/T) theta_1 sin(omega t), s = C2 smooth step (Eq. 20 after the ramp)."""
    t = np.asarray(t, float)
    if T <= 0.0:
        return theta_1 * np.sin(omega * t)
    x = np.clip(t / T, 0.0, 1.0)
    return x ** 3 * (10.0 - 15.0 * x + 6.0 * x * x) * theta_1 * np.sin(omega * t)


def _symbolic_wave(esym, t, omega, series):
    """The series' oscillating part sum_n (a_n cos n w t + b_n sin n w t) as a symbolic
    expression, zero terms left out (Eq. 20's series is then sin(w t) theta_1 as before); None
    when there is none."""
    wave = None
    for n, an, bn in series.terms():
        w = omega if n == 1 else n * omega
        for coef, fn in ((an, esym.cos), (bn, esym.sin)):
            if coef != 0.0:
                term = fn(t * w) * coef
                wave = term if wave is None else wave + term
    return wave


def _symbolic_drive(mbs, joint, kind, sign, omega, T, series, keep):
    exu = _exu()
    import exudyn.advancedUtilities as au
    esym = exu.symbolic

    if kind == "crank":
        def uf(mbs, t, itemNumber, par):
            if T > 0.0:
                x = t * (1.0 / T)
                ramp = (x * x * x * x * (2.5 - 3.0 * x + x * x)) * (omega * T)
                ang = esym.IfThenElse(t < T, ramp, (t - 0.5 * T) * omega)
            else:
                ang = t * omega
            return [0, 0, 0, 0, 0, ang * sign]

    else:
        if not series.terms():
            return    # no oscillating part: the joint holds the rocker at a0
        def uf(mbs, t, itemNumber, par):
            wave = _symbolic_wave(esym, t, omega, series)
            if T > 0.0:
                x = t * (1.0 / T)
                ang = esym.IfThenElse(t < T, (x * x * x * (10.0 - 15.0 * x + 6.0 * x * x)) * wave, wave)
            else:
                ang = wave
            return [0, 0, 0, 0, 0, ang * sign]

    sym = au.CreateSymbolicUserFunction(mbs, uf, "offsetUserFunction", itemIndex=joint)
    keep.append(sym)   # the expression tree must outlive the simulation
    mbs.SetObjectParameter(joint, "offsetUserFunction", sym)


# ------------------------------------------------------------------------------------------------


def build_rig(mbs, cfg, strip_y, *, add_wing=None) -> Rig:
    """Add stand, load-cell joint, drive, mechanism and wings to ``mbs``; return the :class:`Rig`.

    ``strip_y``: spanwise strip stations measured from the wing root (0..half_span), passed to
    ``add_wing``. ``add_wing``: wing factory with the signature of
    :func:`exuflap.rig.wings.add_wing` (default: that function).
    """
    import exudyn.itemInterface as ii

    if add_wing is None:
        from .wings import add_wing
    if cfg.motion.kind != "flap":
        raise UserError(f"the rig flaps the wings; motion.kind '{cfg.motion.kind}' needs structure.model = 'none'",
                        key="motion.kind")
    drive = cfg.motion.drive
    mech = CrankRocker.from_config(cfg) if drive == "crank-rocker" else None
    g = float(cfg.structure.gravity_m_s2)
    R_rig = rot_y(math.radians(cfg.motion.pitch_deg))
    omega = 2.0 * math.pi * cfg.motion.frequency_hz
    T = cfg.rig.ramp_cycles / cfg.motion.frequency_hz
    series = flap_series(cfg)          # Eq. 20 or the Fourier series (sinusoid drive)
    theta_0 = series.a0
    half = cfg.rig.layout == "half"
    sides = [1] if half else [1, -1]
    keep = []

    def rig_point(side, y, z):
        """Global position of the rig-plane point (y, z) of the right mechanism, mirrored for side -1."""
        return R_rig @ np.array([0.0, side * y, z])

    def rig_rot(side, angle):
        """Body rotation: rig frame turned about the flapping axis by the mirrored angle."""
        return R_rig @ rot_x(angle if side > 0 else math.pi - angle)

    # Stand, tied to ground by the one 6-axis load-cell joint (joint frame = global axes); its
    # body frame is the rig frame at the hinge (the global origin), drawn as rig.drawing's outline.
    hinge = np.zeros(3)
    pivots = [rig_point(side, *mech.pivot) for side in sides] if mech is not None and not mech.is_steady else []
    outline = drawing.stand_segments(R_rig, hinge, pivots)
    o_ground = mbs.AddObject(ii.ObjectGround())
    n_stand = _rigid_node(mbs, np.zeros(3), R_rig)
    stand = mbs.AddObject(ii.ObjectRigidBody(
        nodeNumber=n_stand, mass=_STAND_MASS_KG, inertia=[_STAND_INERTIA] * 3 + [0.0] * 3,
        visualization=ii.VObjectRigidBody(graphicsData=drawing.stand_graphics(outline @ R_rig, cfg.rig.link_section_m))))
    m_g = mbs.AddMarker(ii.MarkerBodyRigid(bodyNumber=o_ground, localHT=_ht()))
    m_s = mbs.AddMarker(ii.MarkerBodyRigid(bodyNumber=stand, localHT=_ht(R_rig.T)))
    stand_joint = mbs.AddObject(ii.ObjectJointGeneric(markerNumbers=[m_g, m_s], constrainedAxes=[1] * 6))

    psi0 = float(np.mod(0.5 * omega * T, 2.0 * math.pi))
    beta0 = float(mech.flap_angle(psi0)) if mech is not None else theta_0
    rockers, cranks, links, drives, wings = [], [], [], [], []
    for side in sides:
        # Rocker: arm from the hinge to the coupler pin, body frame = rig frame turned by the flap
        # angle (right +beta, left -beta), so at beta = 0 its axes are the rig's.
        R_r = R_rig @ rot_x(side * beta0)
        b = cfg.rig.rocker_length_m
        pin_b = R_r @ np.array([0.0, 0.0, -b])
        rocker, com_r = _add_bar(mbs, f"rocker{side:+d}", hinge, pin_b, R_r, cfg, g)
        m_hinge_st = _marker(mbs, stand, R_rig, np.zeros(3), hinge, R_rig.T @ R_r @ _A_Z)
        m_hinge_r = _marker(mbs, rocker.body, R_r, com_r, hinge, _A_Z)
        if mech is None or mech.is_steady:
            # Prescribed rotation (sinusoid drive), or the wing held at theta_0 (zero amplitude).
            j = mbs.AddObject(ii.ObjectJointGeneric(markerNumbers=[m_hinge_st, m_hinge_r], constrainedAxes=[1] * 6))
            if mech is None:
                _symbolic_drive(mbs, j, "rocker", side, omega, T, series, keep)
            drives.append(j)
        else:
            mbs.AddObject(ii.ObjectJointGeneric(markerNumbers=[m_hinge_st, m_hinge_r], constrainedAxes=[1, 1, 1, 1, 1, 0]))
            o = rig_point(side, *mech.pivot)
            a0 = rig_point(side, *mech.crank_pin(psi0))
            phi0 = float(mech.crank_phi(psi0))
            R_c = rig_rot(side, phi0)
            crank, com_c = _add_bar(mbs, f"crank{side:+d}", o, a0, R_c, cfg, g)
            m_piv_st = _marker(mbs, stand, R_rig, np.zeros(3), o, R_rig.T @ R_c @ _A_Z)
            m_piv_c = _marker(mbs, crank.body, R_c, com_c, o, _A_Z)
            j = mbs.AddObject(ii.ObjectJointGeneric(markerNumbers=[m_piv_st, m_piv_c], constrainedAxes=[1] * 6))
            _symbolic_drive(mbs, j, "crank", side, omega, T, None, keep)
            drives.append(j)
            bl = pin_b
            chi = math.atan2(*(np.array(mech.rocker_pin(beta0)) - mech.crank_pin(psi0))[::-1])
            R_k = rig_rot(side, chi)
            coupler, com_k = _add_bar(mbs, f"coupler{side:+d}", a0, bl, R_k, cfg, g)
            mbs.AddObject(ii.ObjectJointGeneric(markerNumbers=[
                _marker(mbs, crank.body, R_c, com_c, a0, _A_Z), _marker(mbs, coupler.body, R_k, com_k, a0, _A_Z)],
                constrainedAxes=[1, 1, 1, 1, 1, 0]))
            # Coupler-rocker pin: only the two in-plane translations (joint x = flapping axis),
            # which removes the redundancy of a planar loop of four 3-D revolutes.
            mbs.AddObject(ii.ObjectJointGeneric(markerNumbers=[
                _marker(mbs, rocker.body, R_r, com_r, bl), _marker(mbs, coupler.body, R_k, com_k, bl)],
                constrainedAxes=[0, 1, 1, 0, 0, 0]))
            cranks.append(crank)
            links += [crank, coupler]
        rockers.append(rocker)
        links.append(rocker)
        # Wing root frame on the rocker: at the hinge + root offset along the span, chord along
        # the rig x axis pitched by wing_pitch about the span (body axes = rig axes at beta = 0).
        root = _ht(rot_y(math.radians(cfg.motion.wing_pitch_deg)),
                   R_r.T @ (hinge - com_r) + np.array([0.0, side * cfg.wing.root_offset_m, 0.0]))
        wings.append(add_wing(mbs, cfg, side, rocker.body, root, strip_y))

    rig = Rig(cfg=cfg, R_rig=R_rig, mechanism=mech, stand_body=stand, stand_joint=stand_joint,
              drive_joints=drives, sides=sides, rockers=rockers, cranks=cranks, links=links, wings=wings,
              omega=omega, half=half, gravity=g, stand_segments=outline, psi0=psi0, beta0=beta0, ramp_s=T,
              _keep=keep)
    return rig
