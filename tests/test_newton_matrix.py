"""One mass matrix M + f D in a load object gives Exudyn's Newton matrix exactly what the pair of
matrices M, D gives (base.newton_damping_factor): the spar and ANCF wings carry the air's
apparent mass and damping that way (their load objects' terms only shape the iterations).

Checked on Exudyn's own Newton matrix (MainSolverImplicitSecondOrder.ComputeNewtonJacobian) of
a two-coordinate system, for both integrators, three spectral radii and two steps, against the
share the damping matrix adds to it."""
import dataclasses

import numpy as np
import pytest

exu = pytest.importorskip("exudyn")
import exudyn.itemInterface as ii  # noqa: E402

from exuflap.config import RunConfig  # noqa: E402
from exuflap.rig.solver import simulation_settings  # noqa: E402
from exuflap.rig.wings.base import newton_damping_factor, sparse_container  # noqa: E402

M = np.array([[1.0, 0.3], [0.3, 0.5]])
D = np.array([[20.0, -4.0], [-4.0, 9.0]])


def newton_matrix(cfg, mass, damping=None):
    """Exudyn's Newton matrix of a spring-mass system plus a load object (mass, damping)."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    n = mbs.AddNode(ii.NodeGenericODE2(referenceCoordinates=[0.0, 0.0], initialCoordinates=[0.01, 0.0],
                                       initialCoordinates_t=[0.0, 0.2], numberOfODE2Coordinates=2))
    mbs.AddObject(ii.ObjectGenericODE2(nodeNumbers=[n], massMatrix=np.diag([2.0, 3.0]),
                                       stiffnessMatrix=np.array([[400.0, -50.0], [-50.0, 300.0]])))
    z = np.zeros((2, 2))
    mbs.AddObject(ii.ObjectGenericODE2(nodeNumbers=[n], massMatrix=sparse_container(mass),
                                       dampingMatrix=sparse_container(z if damping is None else damping)))
    mbs.Assemble()
    ss = simulation_settings(cfg, 10, 10 * cfg.solver.step_s)
    sol = exu.MainSolverImplicitSecondOrder()
    sol.InitializeSolver(mbs, ss)
    sol.it.currentStepSize = cfg.solver.step_s
    sol.ComputeMassMatrix(mbs)
    sol.ComputeNewtonJacobian(mbs, ss)
    return np.asarray(sol.GetSystemJacobian(), float)


@pytest.mark.parametrize("integrator", ["generalized-alpha", "newmark"])
@pytest.mark.parametrize("rho", [0.0, 0.7, 1.0])
@pytest.mark.parametrize("step", [0.00390625, 0.001])
def test_one_mass_matrix_carries_the_damping(integrator, rho, step):
    """|J(M + f D) - J(M, D)| below 1e-6 of the damping's share |J(M, D) - J(M)| (measured
    5e-9 in every case: round-off of the Jacobian's scaling); a factor 1 % off gives 1e-2."""
    base = RunConfig()
    cfg = dataclasses.replace(base, solver=dataclasses.replace(base.solver, integrator=integrator,
                                                               spectral_radius=rho, step_s=step))
    f = newton_damping_factor(cfg.solver)
    pair, merged, mass_only = newton_matrix(cfg, M, D), newton_matrix(cfg, M + f * D), newton_matrix(cfg, M)
    share = np.abs(pair - mass_only).max()
    assert share > 1e-3 * np.abs(pair).max()          # the damping is visible in the matrix
    assert np.abs(merged - pair).max() < 1e-6 * share
    wrong = newton_matrix(cfg, M + 1.01 * f * D)
    assert np.abs(wrong - pair).max() > 3e-3 * share   # the check sees a 1 % error
