"""The floating frame's rigid-body motion in the ffrf wing's aero Jacobian (pure numpy).

The ffrf wing's modal coordinates are relative to its floating frame, which the mechanism moves.
The strip loads depend on the frame's motion as much as on the modes (the flapping velocity is
most of every strip's velocity), and Exudyn's Newton matrix has no load derivatives: the
coupling's finite differences give them (exuflap.coupling, capability "modal_aero_jacobian"),
and this module supplies the frame's part -- six more "modes" beside the modal coordinates:
velocity / acceleration of the frame along global x, y, z and angular velocity / acceleration
about them.

All six, not only the flapping the mechanism admits: Exudyn's predictor (zero accelerations)
leaves the frame off its path, and Newton's first correction moves it back along the constrained
directions too, at velocities gamma / (beta h) times that offset. Measured on 4 cycles of the
default case (Exudyn's iteration counters): 1165 Newton iterations with the modal derivatives
alone, 960 with the flapping rotation added, 839 with the six (docs/validation.md section 4).
"""
from __future__ import annotations

import numpy as np

from ...aero.sections import row_cross

#: frame modes after the modal ones: translation x, y, z, then rotation about x, y, z (global)
N_FRAME_MODES = 6


def frame_row_changes(rows, p0, om, n, dq):
    """Changes ``(d_vel, d_acc)``, each (6, 3n, 9), of strip rows [P, V, A] (LE points, TE points,
    span tangents: ``exuflap.aero.sections.sections_from_rows``) when the frame's velocity or
    acceleration moves by ``dq`` along one frame mode: every point moves rigidly, by dq e_k
    (translation) or dq e_k x r (rotation, r = P - p0 from the frame's origin; the tangents turn
    with it and the centripetal acceleration om x (om x r) changes with it)."""
    n2 = 2 * n
    r = rows[:n2, 0:3] - p0
    E = np.eye(3)[:, None, :] * dq                    # (3, 1, 3): dq e_k
    er = row_cross(E, r[None])                        # (3, 2n, 3): dq e_k x r
    d_vel = np.zeros((N_FRAME_MODES,) + rows.shape)
    d_acc = np.zeros_like(d_vel)
    d_vel[:3, :n2, 3:6] = E
    d_acc[:3, :n2, 6:9] = E
    d_vel[3:, :n2, 3:6] = er
    d_vel[3:, n2:, 3:6] = row_cross(E, rows[None, n2:, 0:3])
    d_vel[3:, :n2, 6:9] = row_cross(E, row_cross(om, r)[None]) + row_cross(om, er)
    d_acc[3:, :n2, 6:9] = er
    return d_vel, d_acc


def frame_forces(f, r):
    """Generalized forces of point forces ``f`` (..., m, 3) at ``r`` (m, 3) from the frame's origin on
    the frame modes: the resultant and its moment about the origin, (..., 6)."""
    return np.concatenate([f.sum(-2), row_cross(r, f).sum(-2)], axis=-1)


def coordinate_map(nm, G):
    """T (nm + 6, 7 + nm): mode rates [q_t, v, omega] from the rates of the frame node's and modal
    node's coordinates [position, Euler parameters p, q] (v = the position rate, omega = G(p) p_t
    with Exudyn's global G; the same for the accelerations, G(p_t) p_t being 0). Its transpose
    maps the modes' forces [Q, F, tau] to generalized forces (G^T tau on p)."""
    T = np.zeros((nm + N_FRAME_MODES, 7 + nm))
    T[:nm, 7:] = np.eye(nm)
    T[nm:nm + 3, 0:3] = np.eye(3)
    T[nm + 3:, 3:7] = G
    return T
