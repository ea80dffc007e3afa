"""The geometrically exact leading-edge beam: the spar wing's spar and the ANCF wing's tube.

A chain of ``ObjectBeamGeometricallyExact`` on ``NodeRigidBodyRotVecLG`` nodes along the leading
edge (exudyn-notes 9.1): node axes x = span (outboard), y = -chord, z = normal, the root frame's
(0, side, 0), (-side, 0, 0), (0, 0, 1) columns; nodes start at the root frame's pose and
velocity. Built by its owner, which keeps what this returns.

Beside the builder, what every model on GE beam elements needs of them (the beam, spar and
ANCF wings): the co-rotating dampers that stand in for the section damping Exudyn ignores, the
root clamp, the lumped node masses and the element read-outs of kinetic and elastic energy.
"""
from __future__ import annotations

import math

import numpy as np

SPAR_COLOR = [0.15, 0.15, 0.15, 1.0]


def node_axes_in_root(side: int) -> np.ndarray:
    """Rotation of a beam node's axes in the wing root frame (x span, y -chord, z normal)."""
    return np.column_stack([[0.0, side, 0.0], [-side, 0.0, 0.0], [0.0, 0.0, 1.0]])


def add_le_beam(mbs, mount, side, s_nodes, stiffness, mass_per_length, inertia, outer_radius):
    """Nodes at the span stations ``s_nodes`` (m from the root, LE), one element between each
    pair with section ``diag(stiffness[k])`` (EA, kGA, kGA, GJ, EI flap, EI chord), mass per
    length and section inertia (3 x 3), drawn as a tube of ``outer_radius``.

    Returns ``(nodes, elements, markers)``: node numbers, element object numbers and a
    ``MarkerNodeRigid`` per node.
    """
    import exudyn as exu
    import exudyn.itemInterface as ii
    from exudyn import rigidBodyUtilities as rbu

    R_nr = node_axes_in_root(side)
    p_r, R_r = mount.position0, mount.rotation0
    Rn = R_r @ R_nr
    rv = list(rbu.RotationMatrix2RotationVector(Rn))
    om_l = list(Rn.T @ mount.angular_velocity0)
    nodes = []
    for si in s_nodes:
        pt = p_r + R_r @ np.array([0.0, side * si, 0.0])
        nodes.append(mbs.AddNode(ii.NodeRigidBodyRotVecLG(
            referenceCoordinates=list(pt) + rv, initialVelocities=list(mount.point_velocity0(pt)) + om_l)))
    geo = exu.BeamSectionGeometry()
    ang = np.linspace(0.0, 2.0 * math.pi, 13)[:-1]
    geo.polygonalPoints = exu.Vector2DList([[outer_radius * math.cos(x), outer_radius * math.sin(x)] for x in ang])
    vis = ii.VObjectBeamGeometricallyExact(sectionGeometry=geo, color=SPAR_COLOR)
    h = np.diff(s_nodes)
    elements = []
    for k in range(len(h)):
        sec = exu.BeamSection()
        sec.stiffnessMatrix = np.diag(stiffness[k])
        sec.massPerLength = mass_per_length
        sec.inertia = inertia
        elements.append(mbs.AddObject(ii.ObjectBeamGeometricallyExact(
            nodeNumbers=[nodes[k], nodes[k + 1]], length=float(h[k]), sectionData=sec, visualization=vis)))
    markers = [mbs.AddMarker(ii.MarkerNodeRigid(nodeNumber=nd)) for nd in nodes]
    return nodes, elements, markers


def root_clamp(mbs, mount, R_nr, marker, offset=(0.0, 0.0, 0.0)):
    """A 6-axis ``ObjectJointGeneric`` from the root body to ``marker`` (the first beam node's),
    joint frame = the node axes ``R_nr`` at ``offset`` in the root frame. Returns
    ``(joint, joint_in_root, root_marker)``."""
    import exudyn.itemInterface as ii

    joint_in_root = np.eye(4)
    joint_in_root[:3, :3] = R_nr
    joint_in_root[:3, 3] = offset
    m0 = mbs.AddMarker(ii.MarkerBodyRigid(bodyNumber=mount.body, localHT=mount.local_HT @ joint_in_root))
    joint = mbs.AddObject(ii.ObjectJointGeneric(markerNumbers=[m0, marker], constrainedAxes=[1] * 6))
    return joint, joint_in_root, m0


def corotating_dampers(mbs, markers, stiffness, h, beta) -> list:
    """Stiffness-proportional damping of GE beam elements: ``BeamSection.dampingMatrix`` is
    ignored by ObjectBeamGeometricallyExact (Exudyn 1.13.6, measured: a free decay does not
    decay), so each element gets a co-rotating rigid-body damper between its two node markers
    (frame of the first node: x = span) on the stretching rate and the relative angular velocity,
    ``beta (EA, 0, 0, GJ, EI_flap, EI_edge) / h`` from the element's diagonal section ``stiffness[k]``
    (EA, kGA, kGA, GJ, EI_flap, EI_edge): for bending and torsion beta times the element's
    strain-energy rate. No dampers for ``beta`` 0."""
    import exudyn.itemInterface as ii

    dampers = []
    if beta > 0.0:
        for k in range(len(h)):
            K = stiffness[k]
            D = beta * np.diag([K[0], 0.0, 0.0, K[3], K[4], K[5]]) / h[k]
            dampers.append(mbs.AddObject(ii.ObjectConnectorRigidBodySpringDamper(
                markerNumbers=[markers[k], markers[k + 1]], stiffness=np.zeros((6, 6)), damping=D)))
    return dampers


def lumped_masses(h, mass_per_length, inertia_per_length):
    """Node masses and rotary inertias (node axes) of a line mass on elements ``h``: half of each
    element to each of its nodes (exact for the momentum of the GE beam's linearly interpolated
    translations). ``inertia_per_length``: (3,) section inertia per length."""
    m_node = np.zeros(len(h) + 1)
    m_node[:-1] += 0.5 * mass_per_length * h
    m_node[1:] += 0.5 * mass_per_length * h
    J_node = m_node[:, None] * np.asarray(inertia_per_length)[None] / max(mass_per_length, 1e-300)
    return m_node, J_node


def line_kinetic_energy(h, mass_per_length, J_node, V, Wl) -> float:
    """Kinetic energy of the beam's line mass: m' h/3 (v0^2 + v0.v1 + v1^2) per element (linear
    interpolation of the node velocities ``V``) + the lumped rotary inertias ``J_node`` on the
    nodes' local angular velocities ``Wl``."""
    v0, v1 = V[:-1], V[1:]
    return 0.5 * (mass_per_length * float(h @ np.sum(v0 * v0 + v0 * v1 + v1 * v1, 1)) / 3.0
                  + float(np.sum(J_node * Wl * Wl)))


def elastic_energy(mbs, elements, h, stiffness) -> float:
    """Sum over elements of h/2 e^T K e, K = diag(``stiffness[k]``), with the strains and
    curvatures at the element's middle: StrainLocal is a Voigt vector (xx, yy, zz, yz, xz, xy)
    holding the axial strain and the engineering shear strains gamma_y (xy), gamma_z (xz)."""
    import exudyn as exu

    ot = exu.OutputVariableType
    U = 0.0
    for e, hk, k6 in zip(elements, h, stiffness):
        sv = np.asarray(mbs.GetObjectOutputBody(e, ot.StrainLocal, localPosition=[0.5 * hk, 0, 0]))
        k = np.asarray(mbs.GetObjectOutputBody(e, ot.CurvatureLocal, localPosition=[0.5 * hk, 0, 0]))
        eps = np.array([sv[0], sv[5], sv[4], k[0], k[1], k[2]])
        U += 0.5 * hk * float(eps @ (k6 * eps))
    return float(U)
