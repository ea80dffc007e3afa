"""The wing-model contract: what every wing model provides, and the root mount it is built on.

A wing model is a :class:`WingModel` subclass with a ``name`` (the ``structure.model`` value)
in its own module of this package; :mod:`exuflap.rig.wings.registry` finds it there. docs/DESIGN.md
("Adding a wing model") lists what a new model must provide and touch.

Frames (docs/DESIGN.md "Frames and signs"). Wing root frame (``root_local_HT`` in the root
body's frame): origin at the leading edge of the root section, x along the chord LE -> TE, z the
plate normal (up), y = z x x. The right wing (``side=+1``) extends along +y of that frame, the
left wing (``side=-1``) along -y: it is the mirror image of the right wing in the root frame's
x-z plane, built from its own mirrored geometry (not a rotated copy), in the *same* root-frame
convention (x chord, z up). Strip station ``s`` (``strip_y``, 0..half_span) is the point
``(0, side*s, 0)`` (LE) / ``(c, side*s, 0)`` (TE).

Ownership: a model's constructor receives everything it needs (the run configuration, its side,
a :class:`RootMount`, the strip stations) and builds the wing in the Exudyn system; it keeps what
it created in ``items`` (Exudyn item numbers by role). Nothing outside the model writes into it.

SI units, radians inside.
"""
from __future__ import annotations

import abc
import math
from dataclasses import dataclass
from types import MappingProxyType
from typing import ClassVar, Mapping

import numpy as np

from ...aero.sections import SectionState, concatenate, row_cross
from ...errors import UserError
from .. import joints
from .section import plate_mass_properties, wing_section

# Known optional capabilities (WingModel.capabilities); the coupling uses them when declared.
MODAL_AERO_JACOBIAN = "modal_aero_jacobian"
BATCHED_SECTIONS = "batched_sections"
LOCAL_MODES = "local_modes"
CAPABILITIES = (MODAL_AERO_JACOBIAN, BATCHED_SECTIONS, LOCAL_MODES)

# Peak memory of the process itself (Python, numpy, scipy, Exudyn and a small rig): measured
# peak RSS of a rigid-wing or beam-wing run is 52-53 MB; the memory estimates start here.
PROCESS_BYTES = 64 * 2 ** 20
# Exudyn graphics colour of the wing plate (RGBA)
PLATE_COLOR = [0.85, 0.75, 0.55, 1.0]


# --------------------------------------------------------------------------------------------
# Root mount


@dataclass(frozen=True, eq=False)
class RootMount:
    """Where a wing is clamped: made by :func:`mount_root` before the wing is built.

    ``body``: object number of the root body (a rigid body or ground); ``local_HT``: 4x4 pose
    of the wing root frame in that body's frame; ``is_ground``; ``HT0``: initial global pose of
    the root frame; ``velocity0`` / ``angular_velocity0``: initial global velocity of the root
    frame's origin and angular velocity of the root body; ``marker``: the MarkerBodyRigid on
    the root body at the root frame.
    """

    body: int
    local_HT: np.ndarray
    is_ground: bool
    HT0: np.ndarray
    velocity0: np.ndarray
    angular_velocity0: np.ndarray
    marker: int

    @property
    def position0(self) -> np.ndarray:
        return self.HT0[:3, 3]

    @property
    def rotation0(self) -> np.ndarray:
        return self.HT0[:3, :3]

    def point_velocity0(self, p) -> np.ndarray:
        """Initial velocity of a point ``p`` (global) rigidly attached to the root frame."""
        return self.velocity0 + row_cross(self.angular_velocity0, np.asarray(p, float) - self.position0)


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


def mount_root(mbs, root_body: int, root_local_HT) -> RootMount:
    """The root mount of a wing on ``root_body`` at ``root_local_HT`` (4x4 in the body frame):
    adds the MarkerBodyRigid at the root frame and reads the root frame's initial state, so the
    wing starts with the rigid-body motion of its root body (a body spinning at t = 0 carries
    the wing with it)."""
    import exudyn.itemInterface as ii

    HT = np.asarray(root_local_HT, float).reshape(4, 4)
    p_b, R_b, v_b, om_b = body_initial_frame(mbs, root_body)
    HT0 = np.eye(4)
    HT0[:3, :3] = R_b @ HT[:3, :3]
    HT0[:3, 3] = p_b + R_b @ HT[:3, 3]
    v0 = v_b + row_cross(om_b, HT0[:3, 3] - p_b)
    marker = mbs.AddMarker(ii.MarkerBodyRigid(bodyNumber=root_body, localHT=HT))
    return RootMount(body=root_body, local_HT=HT, is_ground=mbs.GetObject(root_body)["objectType"] == "Ground",
                     HT0=HT0, velocity0=v0, angular_velocity0=om_b, marker=marker)


# --------------------------------------------------------------------------------------------
# Small numeric helpers shared by the models


def strip_widths(strip_y, half_span) -> np.ndarray:
    """Tributary widths of strips at stations ``strip_y`` (any order): from the midpoints between
    neighbours, 0 at the root and ``half_span`` at the tip."""
    order = np.argsort(strip_y)
    ys = np.asarray(strip_y, float)[order]
    width = np.empty(len(ys))
    width[order] = np.diff(np.concatenate([[0.0], 0.5 * (ys[1:] + ys[:-1]), [half_span]]))
    return width


def chord_twist_deg(ec) -> float:
    """Nose-up twist (deg) of a section whose chord direction (LE -> TE) is ``ec`` in the root
    frame: the chord line's angle about the span."""
    return math.degrees(math.atan2(-ec[2], ec[0]))


def sparse_container(A):
    """Exudyn MatrixContainer holding the nonzero entries of the dense square ``A`` (sparse)."""
    import exudyn as exu

    A = np.asarray(A, float)
    r, c = np.nonzero(A)
    mc = exu.MatrixContainer()
    mc.SetWithSparseMatrix(np.column_stack([r, c, A[r, c]]) if r.size else np.zeros((0, 3)),
                           numberOfRows=A.shape[0], numberOfColumns=A.shape[1], useDenseMatrix=False)
    return mc


def newton_damping_factor(solver) -> float:
    """``gamma' / beta'`` of Exudyn's implicit integrator for ``cfg.solver``: its Newton matrix is
    ``beta' M + gamma' D + K`` with ``beta' = (1 - alpha_m) / (h^2 beta (1 - alpha_f))`` and
    ``gamma' = gamma / (h beta)`` (Arnold & Bruls' generalized-alpha, as CSolverImplicitSecondOrder
    of Exudyn 1.13 sets it up: ``alpha_m = (2 rho - 1)/(rho + 1)``, ``alpha_f = rho/(rho + 1)``,
    ``gamma = 1/2 + alpha_f - alpha_m``; its Newmark option takes ``alpha_m = alpha_f`` and the
    ``gamma`` of ``rig.solver.simulation_settings``). So a mass matrix ``M + f D`` gives Newton's
    matrix exactly what the pair ``M``, ``D`` gives, with one matrix's entries instead of two."""
    h = solver.step_s
    if solver.integrator == "newmark":
        al = (1.0 - solver.spectral_radius) / (1.0 + solver.spectral_radius)
        return (0.5 + al) * h
    rho = solver.spectral_radius
    am, af = (2.0 * rho - 1.0) / (rho + 1.0), rho / (rho + 1.0)
    return (0.5 + af - am) * h * (1.0 - af) / (1.0 - am)


def compiled_kernels(cfg):
    """The compiled kernels (``exuflap.aero.induced_compiled.kernels()``) when the run asks for
    them (``aero.kernel = "compiled"``) and numba loads, else None (the numpy path). The config
    edge (``aero_config``) has already told the user when numba is missing."""
    if cfg.aero.kernel != "compiled":
        return None
    from ...aero import induced_compiled

    return induced_compiled.kernels()


def system_coordinates(mbs):
    """The system's ODE2 coordinates and their rates at the current iterate, (q, q_t, q_tt)."""
    sd = mbs.systemData
    return (np.asarray(sd.GetODE2Coordinates()), np.asarray(sd.GetODE2Coordinates_t()),
            np.asarray(sd.GetODE2Coordinates_tt()))


def skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def hat_weights(stations, grid):
    """Element index k and weights (1 - xi, xi) of ``stations`` on the sorted ``grid`` (hat functions)."""
    stations = np.asarray(stations, float)
    h = np.diff(grid)
    k = np.clip(np.searchsorted(grid, stations, side="right") - 1, 0, len(grid) - 2)
    xi = np.clip((stations - grid[k]) / h[k], 0.0, 1.0)
    return k, 1.0 - xi, xi


def hat_matrix(stations, grid):
    """(m, len(grid)) interpolation matrix of the hat functions of ``grid`` at ``stations``."""
    k, w0, w1 = hat_weights(stations, grid)
    W = np.zeros((len(k), len(grid)))
    r = np.arange(len(k))
    W[r, k], W[r, k + 1] = w0, w1
    return W


def stiffness_damping_beta(cfg, f1_hz):
    """Stiffness-proportional damping C = beta K with zeta = beta omega_1 / 2 at mode 1."""
    return 2.0 * cfg.structure.damping_ratio / (2.0 * math.pi * f1_hz)


def quiet_exudyn():
    """Context manager: Exudyn's console output off (eigen-solvers print otherwise)."""
    import contextlib

    import exudyn as exu

    @contextlib.contextmanager
    def cm():
        old = exu.config.printToConsole
        exu.config.printToConsole = False
        try:
            yield
        finally:
            exu.config.printToConsole = old
    return cm()


# --------------------------------------------------------------------------------------------
# The contract


class WingModel(abc.ABC):
    """One wing in an Exudyn system (frames: module docstring).

    Class level (no Exudyn system needed; ``exuflap info`` and the pre-flight check use these):

    * ``name`` -- the ``structure.model`` value (a subclass without its own ``name`` is a helper
      base, not a model);
    * ``capabilities`` -- optional features the coupling may use, declared, never discovered:
      ``"modal_aero_jacobian"`` (``n_modes``, ``strip_rows``, ``mode_row_changes``,
      ``modal_force`` and ``modal_forces`` of stacked copies, ``set_aero_matrices``: the strip
      loads' derivatives on the wing's modes go into Newton's matrix), ``"batched_sections"`` (a
      classmethod ``section_states(wings, mbs)`` reads several wings of the model in one
      vectorized pass), ``"local_modes"`` (with the modal aero Jacobian: ``mode_reach()``, the
      (n_modes, n_modes) pattern of which modal force a mode can move: the coupling perturbs
      modes that reach no common force in one copy);
    * ``solver_defaults`` -- solver keys (``{"newton": "full"}``, ...) this model wants where
      the run file, ``--set``, a sweep and the Python API leave them out (exuflap.case.resolve);
    * :meth:`wing_mass_kg`, :meth:`memory_estimate_bytes`, :meth:`clamped_frequencies`,
      :meth:`check_config`.

    Construction ``Model(mbs, cfg, side, mount, strip_y, *, gravity=True, **model_options)``
    builds the wing in ``mbs`` (before ``Assemble``), clamped to ``mount`` (:func:`mount_root`).

    Per state (valid inside Exudyn user functions and after a solve): :meth:`section_state`,
    :meth:`apply_strip_loads`, :meth:`momentum_rate`, the energies, the tip readouts,
    :meth:`twist_deg_at`, :meth:`edge_points`, :meth:`root_frame`, :meth:`root_load`.

    Built attributes: ``cfg``, ``side``, ``strip_y`` (n,), ``n``, ``section``
    (:class:`~exuflap.rig.wings.section.WingSection`), ``chord``, ``half_span``, ``mass_kg``
    (of the built wing), ``mount``, ``items`` (Exudyn item numbers by role; always
    ``"clamp_joint"``), ``gravity_loads`` (load numbers of the wing's weight, may be empty).
    """

    name: ClassVar[str]
    capabilities: ClassVar[frozenset] = frozenset()
    solver_defaults: ClassVar[Mapping[str, object]] = MappingProxyType({})
    # the dotted keys that size the model's memory (named when the pre-flight check refuses)
    size_keys: ClassVar[tuple] = ()

    # -- class level ----------------------------------------------------------------------
    @classmethod
    def wing_mass_kg(cls, cfg) -> float:
        """Mass of one wing before building (default: the uniform plate over the planform + the
        spar along its leading edge)."""
        return plate_mass_properties(cfg).mass

    @classmethod
    @abc.abstractmethod
    def memory_estimate_bytes(cls, cfg) -> int:
        """Peak memory (bytes) to build and run this model's wings, estimated before building
        (both wings, the process's own start-up included)."""

    @classmethod
    @abc.abstractmethod
    def clamped_frequencies(cls, cfg, n: int = 6) -> list:
        """Lowest ``n`` natural frequencies of one wing clamped at its root: ``[{"mode":
        "bending 1" | "torsion 1" | "chordwise 1" | "axial 1" ..., "hz": float}, ...]``, lowest
        first; ``[]`` for a model without elastic modes."""

    @classmethod
    def check_config(cls, cfg) -> None:
        """UserError for what this model cannot take (naming the key); nothing by default."""

    @classmethod
    def _require_rectangle(cls, cfg, why: str) -> None:
        """A model built on a rectangular mesh or section: UserError (key ``wing.planform.kind``)
        for any other planform, saying why and what takes it."""
        shape = cfg.wing.shape
        if not shape.is_rectangle:
            raise UserError(f"structure.model '{cls.name}' takes rectangular planforms only ({why}); planform "
                            f"kind '{shape.kind}' runs with structure.model 'rigid' or 'none'", key="wing.planform.kind")

    # -- construction ---------------------------------------------------------------------
    def __init__(self, mbs, cfg, side: int, mount: RootMount, strip_y, *, gravity: bool = True):
        """Common set-up; a model's own ``__init__`` calls this first, then builds in ``mbs``."""
        if side not in (1, -1):
            raise ValueError(f"side must be +1 (right) or -1 (left), got {side!r}")
        strip_y = np.asarray(strip_y, float).reshape(-1)
        L = cfg.wing.half_span_m
        if strip_y.size == 0 or np.any(strip_y < -1e-12) or np.any(strip_y > L * (1 + 1e-12)):
            raise ValueError(f"strip_y must be non-empty and within 0..half_span ({L} m)")
        self.cfg = cfg
        self.side = int(side)
        self.strip_y = strip_y
        self.n = strip_y.size
        self.mount = mount
        self.section = wing_section(cfg)
        self.chord = self.section.chord
        self.half_span = self.section.half_span
        self.mass_kg = self.section.mass
        self.gravity = bool(gravity)
        self.g = float(cfg.structure.gravity_m_s2) if gravity else 0.0
        self.items = {}
        self.gravity_loads = []
        self._joint_in_root = np.eye(4)
        # Strip LE / TE points in the root frame (the undeformed wing): the planform's leading
        # edge and chord at the strips (Planform.at_stations: the strips' means at the centres
        # of the strip layout), so the points are those the strip loads were computed for.
        sy = self.side * self.strip_y
        x_le, self.strip_chord = cfg.wing.shape.at_stations(self.strip_y)
        self.le_root = np.column_stack([x_le, sy, np.zeros(self.n)])
        self.te_root = np.column_stack([x_le + self.strip_chord, sy, np.zeros(self.n)])

    def _set_clamp(self, joint: int, joint_in_root=None):
        """Record the clamp joint (marker 0 on the root body, marker 1 on the wing) and its
        frame in the root frame (for :meth:`root_load`)."""
        self.items["clamp_joint"] = joint
        if joint_in_root is not None:
            self._joint_in_root = np.asarray(joint_in_root, float)

    @property
    def clamp_joint(self) -> int:
        return self.items["clamp_joint"]

    def _check_loads(self, f_le, f_te):
        f_le = np.asarray(f_le, float).reshape(self.n, 3)
        f_te = np.asarray(f_te, float).reshape(self.n, 3)
        return f_le, f_te

    # -- per state ------------------------------------------------------------------------
    @abc.abstractmethod
    def section_state(self, mbs) -> SectionState:
        """LE/TE points, velocities, accelerations, section frame and pitch rate of every strip
        (global, DESIGN.md frames)."""

    @abc.abstractmethod
    def apply_strip_loads(self, mbs, f_le, f_te, *, same_iterate: bool = False):
        """Global point forces ``f_le``, ``f_te`` (n, 3) at each strip's LE and TE, applied
        work-equivalently (the same interpolation as :meth:`section_state`).

        ``same_iterate=True`` is the caller's promise that the state has not changed since this
        wing's last :meth:`section_state` (or batched ``section_states``) read -- the coupling's
        residual reads, evaluates and applies on one iterate -- so a model may reuse that read
        instead of reading again. Without it a model must read the state it needs itself.
        """

    @abc.abstractmethod
    def momentum_rate(self, mbs) -> np.ndarray:
        """Rate of the wing's linear momentum, sum m a (global, N)."""

    @abc.abstractmethod
    def kinetic_energy(self, mbs) -> float:
        ...

    @abc.abstractmethod
    def elastic_energy(self, mbs) -> float:
        ...

    @abc.abstractmethod
    def gravitational_energy(self, mbs) -> float:
        """m g z of the wing (0 when built without gravity)."""

    @abc.abstractmethod
    def tip_deflection_m(self, mbs) -> float:
        """Normal deflection of the tip section's mid-chord point in the root frame (m)."""

    def tip_twist_deg(self, mbs) -> float:
        """Twist of the tip section relative to the root frame, nose-up positive (deg)."""
        return float(self.twist_deg_at(mbs, [self.half_span])[0])

    def twist_deg_at(self, mbs, y_m) -> np.ndarray:
        """Section twist relative to the root frame at span stations ``y_m`` (from the root),
        nose-up positive (deg): the chord line's angle about the span, from :meth:`edge_points`."""
        p_le, p_te = self.edge_points(mbs, y_m)
        _, R_r = self.root_frame(mbs)
        d = (p_te - p_le) @ R_r
        return np.degrees(np.arctan2(-d[:, 2], d[:, 0]))

    @abc.abstractmethod
    def edge_points(self, mbs, y_m=None):
        """``(p_le (m, 3), p_te (m, 3))``: global LE and TE points of the deformed wing at span
        stations ``y_m`` from the root (default: the strip stations)."""

    # -- common ---------------------------------------------------------------------------
    def root_frame(self, mbs):
        """Current global pose (p, R) of the root frame (read from the root body)."""
        import exudyn as exu

        m = self.mount
        if m.is_ground:
            return m.HT0[:3, 3].copy(), m.HT0[:3, :3].copy()
        ot = exu.OutputVariableType
        p = np.asarray(mbs.GetObjectOutputBody(m.body, ot.Position, localPosition=m.local_HT[:3, 3]))
        Rb = np.asarray(mbs.GetObjectOutputBody(m.body, ot.RotationMatrix, localPosition=[0.0, 0.0, 0.0])).reshape(3, 3)
        return p, Rb @ m.local_HT[:3, :3]

    def root_load(self, mbs, solver: str = "dynamic"):
        """Force and moment (about the root-frame origin) that the wing exerts on the root body.

        Global frame, from the clamp joint's reaction on its marker-0 body (the root body;
        :mod:`exuflap.rig.joints` has Exudyn's sign facts): ``(force (3,), moment (3,))``.
        ``solver`` is the solver that produced the state: 'dynamic' (SolveDynamic, any implicit
        scheme) or 'static' (SolveStatic).
        """
        j = self.clamp_joint
        f_j = joints.force_on(mbs, j, 0, solver)
        t_j = joints.torque_on(mbs, j, 0, solver)
        p_r, R_r = self.root_frame(mbs)
        Rj = R_r @ self._joint_in_root[:3, :3]
        f, m = Rj @ f_j, Rj @ t_j
        # Shift the moment from the joint point to the root-frame origin.
        pj = p_r + R_r @ self._joint_in_root[:3, 3]
        m = m + row_cross(pj - p_r, f)
        return f, m


def section_states(wings, mbs) -> SectionState:
    """One SectionState for all strips of ``wings`` (in order), as the coupling needs them:
    wings of one model that declares ``"batched_sections"`` in one vectorized pass, others
    per wing, concatenated."""
    wings = list(wings)
    if wings and len({type(w) for w in wings}) == 1 and BATCHED_SECTIONS in wings[0].capabilities:
        return type(wings[0]).section_states(wings, mbs)
    return concatenate([w.section_state(mbs) for w in wings])
