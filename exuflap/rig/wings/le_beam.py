"""The geometrically exact leading-edge beam: the spar wing's spar and the ANCF wing's tube.

A chain of ``ObjectBeamGeometricallyExact`` on ``NodeRigidBodyRotVecLG`` nodes along the leading
edge (exudyn-notes 9.1): node axes x = span (outboard), y = -chord, z = normal, the root frame's
(0, side, 0), (-side, 0, 0), (0, 0, 1) columns; nodes start at the root frame's pose and
velocity. Built by its owner, which keeps what this returns.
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
