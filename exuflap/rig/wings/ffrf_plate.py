"""The ffrf wing's reduced plate model: the plate FE model of the wing (plate_fe), kept for the
runs of a process, as Exudyn's FEMinterface with its Craig-Bampton modes, and its memory."""
from __future__ import annotations

import functools

import numpy as np

from ...errors import UserError
from ...threads import one_blas_thread
from .section import spar_tube

# Memory of the plate model's dense linear algebra (condensation, Craig-Bampton eigen-solve):
# about 11 dense (3N x 3N) float arrays at the peak, N = mesh nodes, plus the FE modules and
# per-node data. Measured peak RSS of a run (mesh span x chord: nodes -> measured / estimated):
# 12 x 4: 65 -> 85 / 99 MB; 24 x 8: 225 -> 117 / 141 MB; 40 x 10: 451 -> 238 / 268 MB;
# 60 x 15: 976 -> 738 / 877 MB: an upper estimate, 13-20 % above the measurement.
DENSE_ARRAYS = 11
FE_MODULES_BYTES = 30 * 2 ** 20
BYTES_PER_NODE = 30_000


def build_plate_model(cfg, *, n_span=None, n_chord=None):
    """Plate FE model of the right wing (root-frame coordinates): mesh, full (K, M), condensed model.

    On one BLAS thread whatever the caller: the model is cached and shared by later runs, so
    its round-off must not depend on who built it first (exuflap.threads)."""
    with one_blas_thread():
        return _build_plate_model(cfg, n_span, n_chord)


def _build_plate_model(cfg, n_span, n_chord):
    from .. import plate_fe

    w, st = cfg.wing, cfg.structure
    p = w.structure.plate
    mesh = plate_fe.PlateMesh(w.chord_m, w.half_span_m, n_chord or st.chord_elements, n_span or st.span_elements)
    spar = None
    s = w.structure.spar
    tube = spar_tube(s)
    if tube is not None:
        a_s, i_s = tube.area, tube.second_moment
        spar = {"ei": s.youngs_modulus_pa * i_s, "gj": s.shear_modulus_pa * 2 * i_s, "ea": s.youngs_modulus_pa * a_s,
                "mass_per_length": s.density_kg_m3 * a_s}
    K, M = plate_fe.assemble(mesh, e=p.youngs_modulus_pa, nu=p.poisson_ratio, t=p.thickness_m,
                             rho=p.density_kg_m3, spar=spar, g=p.shear_modulus_pa)
    try:
        condensed = plate_fe.condense(mesh, K, M, clamp_root=True)
    except np.linalg.LinAlgError as exc:
        # an input the plate model cannot take (ill-conditioned far beyond check_config's limits)
        raise UserError(f"the plate model of this wing cannot be factorized ({exc}): check wing.half_span_m, "
                        "wing.chord_m and the wing.structure.plate values", key="wing.structure.plate") from None
    return {"mesh": mesh, "K": K, "M": M, "condensed": condensed}


@functools.lru_cache(maxsize=4)
def plate_model_cached(wing, structure):
    """build_plate_model for the (hashable, frozen) wing and structure sections: both wings of
    a rig, and the cases of a sweep that vary only the motion or flow, share one plate model
    (the condensation is most of a run's start-up). Callers must not modify the arrays."""
    from ...config import RunConfig

    return build_plate_model(RunConfig(wing=wing, structure=structure))


def fem_interface(positions, M, K, root_nodes, elements=None):
    """exudyn FEMinterface of a condensed plate with its Craig-Bampton modes still to compute."""
    from exudyn.FEM import FEMinterface

    fem = FEMinterface()
    fem.nodes = {"Position": positions}
    fem.massMatrix = M
    fem.stiffnessMatrix = K
    if elements is not None:
        fem.elements = [{"Name": "plate", "Quad4": elements}]
        fem.surface = [{"Name": "plate", "Trigs": np.vstack([elements[:, [0, 1, 2]], elements[:, [0, 2, 3]]])}]
    return fem


def craig_bampton(fem, root_nodes, n_modes):
    from exudyn.FEM import HCBstaticModeSelection

    with one_blas_thread():
        fem.ComputeHurtyCraigBamptonModes(boundaryNodesList=[root_nodes], nEigenModes=n_modes,
                                          useSparseSolver=False, computationMode=HCBstaticModeSelection.RBE2)
