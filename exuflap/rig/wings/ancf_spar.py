"""The leading-edge spar of the ANCF plate wing: a geometrically exact tube tied to the LE nodes.

A chain of ``ObjectBeamGeometricallyExact`` on ``NodeRigidBodyRotVecLG`` nodes at the plate's
LE nodes (one element per plate element along the span). The tube's section is the spar
model's tube part (:func:`exuflap.rig.wings.spar_section.tube_stiffness`, with the same
:data:`~exuflap.rig.wings.spar_section.AXIAL_STIFFNESS_FACTOR` on its axial stiffness, so the spar
model and this wing carry the same tube); its mass is on its axis. Each beam node from the
second on is tied to its plate LE node by a 6-axis ``ObjectJointGeneric`` (position and the
frame of the node's slopes: bending and twist of tube and plate edge are one), the root beam
node is clamped to the root body beside the plate's root nodes. Built by the ANCF wing, which
adds its read-outs (momentum, energies, root load) to the plate's.
"""
from __future__ import annotations

import numpy as np

from .section import spar_tube
from .le_beam import (add_le_beam, corotating_dampers, elastic_energy, line_kinetic_energy, lumped_masses,
                      node_axes_in_root, root_clamp)
from .spar_section import AXIAL_STIFFNESS_FACTOR, tube_stiffness


class LeadingEdgeSpar:
    """The tube on the LE of ``wing`` (an :class:`~exuflap.rig.wings.ancf.ANCFWing` being built)."""

    def __init__(self, mbs, wing, spar):
        import exudyn.itemInterface as ii

        tube = spar_tube(spar)
        side, mount = wing.side, wing.mount
        s_n = wing.y_nodes
        self.h = h = np.diff(s_n)
        a_s, i_s = tube.area, tube.second_moment
        self.R_nr = R_nr = node_axes_in_root(side)
        self.k6 = k6 = tube_stiffness(spar) * np.array([AXIAL_STIFFNESS_FACTOR, 1.0, 1.0, 1.0, 1.0, 1.0])
        self.mass_per_length = ms = spar.density_kg_m3 * a_s
        self.nodes, self.elements, self.markers = add_le_beam(
            mbs, mount, side, s_n, [k6] * len(h), ms, spar.density_kg_m3 * np.diag([2.0 * i_s, i_s, i_s]),
            0.5 * tube.outer_diameter)
        # the tube's damping: the plate's beta (le_beam.corotating_dampers)
        self.dampers = corotating_dampers(mbs, self.markers, [k6] * len(h), h, wing.beta)
        # ties to the plate's LE nodes: the marker on the plate node turned into the beam node's frame
        A = wing.node_in_root.T @ R_nr
        HT = np.eye(4)
        HT[:3, :3] = A
        self.ties = []
        for j in range(1, len(s_n)):
            m_p = mbs.AddMarker(ii.MarkerNodeRigid(nodeNumber=wing.nodes[wing.node_index(0, j)], localHT=HT))
            self.ties.append(mbs.AddObject(ii.ObjectJointGeneric(markerNumbers=[self.markers[j], m_p],
                                                                 constrainedAxes=[1] * 6)))
        self.clamp_joint, self.clamp_in_root, _ = root_clamp(mbs, mount, R_nr, self.markers[0])
        # the tube's mass lumped at the nodes for the read-outs (exact for the GE beam's linearly
        # interpolated translations) and its weight
        self.m_node, self.J_node = lumped_masses(h, ms, spar.density_kg_m3 * np.array([2.0 * i_s, i_s, i_s]))
        self.mass_kg = float(self.m_node.sum())
        if wing.gravity:
            for mk, mi in zip(self.markers, self.m_node):
                wing.gravity_loads.append(mbs.AddLoad(ii.LoadForceVector(markerNumber=mk,
                                                                         loadVector=[0.0, 0.0, -mi * wing.g])))
        self.g = wing.g
        self.items = {"spar_nodes": list(self.nodes), "spar_elements": list(self.elements),
                      "spar_ties": list(self.ties), "spar_clamp": self.clamp_joint, "spar_dampers": list(self.dampers)}
        self._idx = None

    def clamped_coordinates(self, mbs) -> list:
        i0 = mbs.GetNodeODE2Index(self.nodes[0])
        return list(range(i0, i0 + 6))

    def _read(self, mbs):
        """Node positions, velocities, accelerations (global) and rotation matrices, angular
        velocities (global) from the system's coordinates (RotVecLG nodes)."""
        import exudyn as exu

        ot = exu.OutputVariableType
        g = mbs.GetNodeOutput
        P = np.array([g(n, ot.Position) for n in self.nodes])
        V = np.array([g(n, ot.Velocity) for n in self.nodes])
        A = np.array([g(n, ot.Acceleration) for n in self.nodes])
        R = np.array([np.reshape(g(n, ot.RotationMatrix), (3, 3)) for n in self.nodes])
        Wl = np.array([g(n, ot.AngularVelocityLocal) for n in self.nodes])
        return P, V, A, R, Wl

    def momentum_rate(self, mbs) -> np.ndarray:
        return self.m_node @ self._read(mbs)[2]

    def kinetic_energy(self, mbs) -> float:
        P, V, A, R, Wl = self._read(mbs)
        return line_kinetic_energy(self.h, self.mass_per_length, self.J_node, V, Wl)

    def gravitational_energy(self, mbs) -> float:
        return float(self.g * (self.m_node @ self._read(mbs)[0][:, 2]))

    def elastic_energy(self, mbs) -> float:
        return elastic_energy(mbs, self.elements, self.h, [self.k6] * len(self.h))
