"""The ANCF plate wing (structure.model = "ancf", exuflap.rig.wings.ancf) against plate theory.

Physics asserted: the clamped Kirchhoff plate's first bending and torsion frequencies (the
converged values lambda = omega L^2 sqrt(rho t / D) = 3.4225 and 19.801 at L/c = 2.79, nu = 0.3);
a strip under a pure end moment (nu = 0) curls into the closed-form circle of curvature M/(D c);
the small-angle torsional stiffness of the twisted plate equals the project's own linear plate
FE (exuflap.rig.plate_fe) and the plate stiffens as it twists (the trapeze effect); the section
state read from the edge nodes equals Exudyn's own element positions; the left wing mirrors
the right one. The rig cases (load cell split, ffrf against ancf) are in tests/test_ancf_rig.py.
"""
import math

import exudyn as exu
import exudyn.itemInterface as ii
import numpy as np
import pytest

from exuflap.config import RunConfig
from exuflap.rig.wings import add_wing, model_class
from exuflap.rig.plate_fe import edge_shares
from support import quiet_static

CFG = RunConfig().with_overrides({"structure.model": "ancf"})
L, C = CFG.wing.half_span_m, CFG.wing.chord_m


def _on_ground(cfg, y=(0.1,), side=1, HT=None):
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    g = mbs.AddObject(ii.ObjectGround())
    w = add_wing(mbs, cfg, side, g, np.eye(4) if HT is None else HT, list(y), gravity=False)
    return SC, mbs, w


def _static(mbs, steps):
    quiet_static(mbs, load_steps=steps, relative_tolerance=1e-9, absolute_tolerance=1e-9, sparse=True)


def _tip_torque(mbs, w, torque):
    """A total torque (global) at the tip edge: on the tip nodes, trapezoidal shares."""
    for i, s in enumerate(edge_shares(w.nc)):
        mk = mbs.AddMarker(ii.MarkerNodeRigid(nodeNumber=w.nodes[w.node_index(i, w.ns)]))
        mbs.AddLoad(ii.LoadTorqueVector(markerNumber=mk, loadVector=list(s * np.asarray(torque, float))))


def test_clamped_frequencies_are_the_kirchhoff_cantilever_plate_values():
    """Default 8 x 2 mesh, reduced integration: bending 1 and torsion 1 of the clamped uniform
    plate (L/c = 2.79, nu = 0.3) within 1 % of lambda = 3.4225 and 19.801 (converged Kirchhoff
    values; measured 0.1 %), labelled as such."""
    p = CFG.wing.structure.plate
    assert L / C == pytest.approx(2.79, rel=1e-3) and p.poisson_ratio == 0.3
    d = p.youngs_modulus_pa * p.thickness_m ** 3 / (12.0 * (1.0 - p.poisson_ratio ** 2))
    scale = math.sqrt(d / (p.density_kg_m3 * p.thickness_m)) / (2.0 * math.pi * L * L)
    modes = {m["mode"]: m["hz"] for m in model_class("ancf").clamped_frequencies(CFG, 3)}
    assert modes["bending 1"] == pytest.approx(3.4225 * scale, rel=0.01)
    assert modes["torsion 1"] == pytest.approx(19.801 * scale, rel=0.01)


@pytest.mark.parametrize("kappa_L,tol", [(math.pi / 2, 1e-4), (math.pi, 5e-4)])
def test_end_moment_curls_the_strip_into_the_closed_form_circle(kappa_L, tol):
    """nu = 0, the default 8 x 2 mesh, pure end moment M about the chord axis: curvature M / (D c),
    the tip edge at y = sin(kL)/k, z = (1 - cos kL)/k (LE and TE alike); tolerance as a share of
    L (measured 2.2e-5 at pi/2, 9.8e-5 at pi: geometrically exact, no rotation limit)."""
    cfg = CFG.with_overrides({"wing.structure.plate.poisson_ratio": 0.0, "structure.ancf.chord_elements": 2})
    p = cfg.wing.structure.plate
    d = p.youngs_modulus_pa * p.thickness_m ** 3 / 12.0
    SC, mbs, w = _on_ground(cfg)
    kappa = kappa_L / L
    _tip_torque(mbs, w, [kappa * d * C, 0.0, 0.0])
    mbs.Assemble()
    _static(mbs, 4 if kappa_L < 2 else 8)
    p_le, p_te = w.edge_points(mbs, [L])
    exact = np.array([0.0, math.sin(kappa_L) / kappa, (1.0 - math.cos(kappa_L)) / kappa])
    assert np.abs(p_le[0] - exact).max() < tol * L
    assert np.abs(p_te[0] - exact - [C, 0.0, 0.0]).max() < tol * L


def _plate_fe_torsional_stiffness(cfg):
    """Tip twist stiffness (N m / rad) of the project's linear plate FE (8 x 24, root clamped)."""
    from exuflap.rig import plate_fe

    w, p = cfg.wing, cfg.wing.structure.plate
    return plate_fe.tip_torsional_stiffness(plate_fe.PlateMesh(w.chord_m, w.half_span_m, 8, 24), e=p.youngs_modulus_pa,
                                            nu=p.poisson_ratio, t=p.thickness_m, rho=p.density_kg_m3)


def _ancf_twist_deg(cfg, torque, steps=1):
    """Tip twist (deg, nose-up) of the ANCF plate under a tip torque about the span axis (+y,
    nose-up): a dead torque about a fixed axis, on the tip nodes."""
    SC, mbs, w = _on_ground(cfg, y=[L])
    _tip_torque(mbs, w, [0.0, torque, 0.0])
    mbs.Assemble()
    _static(mbs, steps)
    return float(w.twist_deg_at(mbs, [L])[0])


def test_twisted_plate_small_angle_stiffness_equals_linear_plate_fe_and_stiffens():
    """Tip torque on the clamped plate (default 8 x 2 mesh): at small twist (0.5 deg) the ANCF
    plate's stiffness is the linear plate FE's within 1 %; at 15 deg of linear twist the plate
    twists less (membrane tension of the twisted plate: the trapeze effect; the full curve and
    a moderate-rotation estimate are in docs/validation.md section 9)."""
    k_fe = _plate_fe_torsional_stiffness(CFG)
    small = k_fe * math.radians(0.5)
    assert small / math.radians(_ancf_twist_deg(CFG, small)) == pytest.approx(k_fe, rel=0.01)
    assert _ancf_twist_deg(CFG, k_fe * math.radians(15.0), steps=4) < 0.95 * 15.0, "trapeze stiffening"


def test_section_state_reads_the_elements_own_positions():
    """The Hermite rows over the edge nodes give the elements' own positions (Exudyn's
    GetObjectOutputBody) at the strip points of a deformed wing, 1e-12 m."""
    SC, mbs, w = _on_ground(CFG, y=np.linspace(0.01, L, 7))
    rng = np.random.default_rng(2)
    mbs.Assemble()
    q = np.asarray(mbs.systemData.GetODE2Coordinates())
    q = q + 1e-3 * rng.normal(size=q.size)
    mbs.systemData.SetODE2Coordinates(q)
    st = w.section_state(mbs)
    ot = exu.OutputVariableType
    k = np.clip(np.searchsorted(w.y_nodes, w.strip_y, side="right") - 1, 0, w.ns - 1)
    eta = 2.0 * (w.strip_y - w.y_nodes[k]) / (w.y_nodes[1] - w.y_nodes[0]) - 1.0
    for r in range(w.n):
        le = mbs.GetObjectOutputBody(w.elements[k[r] * w.nc], ot.Position, localPosition=[-1.0, eta[r], 0.0])
        te = mbs.GetObjectOutputBody(w.elements[k[r] * w.nc + w.nc - 1], ot.Position, localPosition=[1.0, eta[r], 0.0])
        assert np.allclose(st.p_le[r], le, atol=1e-12) and np.allclose(st.p_te[r], te, atol=1e-12)


def test_left_wing_mirrors_the_right_wing():
    """The same normal loads on both wings: the left wing's LE/TE points are the right wing's
    mirrored in the root x-z plane (1e-9 m), deflection and twist equal."""
    out = {}
    for side in (1, -1):
        SC, mbs, w = _on_ground(CFG, y=[0.3, L], side=side)
        w.apply_strip_loads(mbs, np.tile([0.0, 0.0, 0.3], (2, 1)), np.tile([0.0, 0.0, 0.1], (2, 1)))
        mbs.Assemble()
        _static(mbs, 1)
        out[side] = (w.section_state(mbs), w.tip_deflection_m(mbs), w.tip_twist_deg(mbs))
    (r, dr, tr), (lft, dl, tl) = out[1], out[-1]
    P = np.array([1.0, -1.0, 1.0])
    assert np.allclose(lft.p_le, r.p_le * P, atol=1e-9) and np.allclose(lft.p_te, r.p_te * P, atol=1e-9)
    assert dl == pytest.approx(dr, rel=1e-8) and tl == pytest.approx(tr, rel=1e-8) and dr > 0


def test_what_the_model_cannot_take_is_a_user_error_naming_the_key():
    """A non-rectangular planform, an orthotropic plate, needle elements: UserError with the key."""
    from exuflap.errors import UserError

    cls = model_class("ancf")
    for over, key in (({"wing.planform.kind": "elliptic"}, "wing.planform.kind"),
                      ({"wing.structure.plate.shear_modulus_pa": 1e8}, "wing.structure.plate.shear_modulus_pa"),
                      ({"structure.ancf.span_elements": 100, "structure.ancf.chord_elements": 1}, None)):
        with pytest.raises(UserError) as e:
            cls.check_config(CFG.with_overrides(over))
        assert e.value.key == key or (key is None and e.value.key.startswith("structure.ancf."))


def test_leading_edge_tube_tied_to_the_plate_equals_the_plate_fe_with_its_spar():
    """wings/rect-ar558-spar-plate.toml (6/4 mm carbon tube, 1.5 mm plate skin): the ANCF plate
    with the tube as GE-beam elements tied to its LE nodes has the clamped frequencies of the
    linear plate FE with its Hermite LE beam (the ffrf wing's model) within 1 % for the first
    three modes (measured within 0.5 %; the two share only the tube's EI, GJ and mass, not the
    discretization), and the built wing's mass is tube + skin."""
    from exuflap.config import load_run

    cfg = load_run(None, {"wing.file": "wings/rect-ar558-spar-plate.toml", "structure.model": "ancf"})
    ancf = model_class("ancf").clamped_frequencies(cfg, 3)
    ffrf = model_class("ffrf").clamped_frequencies(cfg, 3)
    assert [m["mode"] for m in ancf] == [m["mode"] for m in ffrf] == ["bending 1", "torsion 1", "torsion 2"]
    for a, f in zip(ancf, ffrf):
        assert a["hz"] == pytest.approx(f["hz"], rel=0.01), (a, f)
    SC, mbs, w = _on_ground(cfg)
    assert w.spar is not None and w.mass_kg == pytest.approx(model_class("ancf").wing_mass_kg(cfg), rel=1e-9)
    assert w.mass_kg == pytest.approx(0.0382, abs=5e-4)
