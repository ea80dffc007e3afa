"""The wing-model contract (exuflap.rig.wings.base.WingModel) held by every registered model:
the registry, declared capabilities, class-level readouts, edge points and twist, graphics,
memory estimates, and the solver-defaults rule (exuflap.case.resolve) on every input path."""
import dataclasses
import json
import math

import exudyn as exu
import exudyn.itemInterface as ii
import numpy as np
import pytest

from exuflap import case
from exuflap.config import STRUCTURE_MODELS, RunConfig, SolverConfig, load_run
from exuflap.errors import UserError
from exuflap.rig.wings import MODEL_NAMES, WingModel, add_wing, model_class
from exuflap.rig.wings.base import CAPABILITIES

CFG = RunConfig()
L = CFG.wing.half_span_m


def test_registry_names_are_the_config_choices():
    """A renamed or missing model fails here (no skip): the registry's names are exactly
    structure.model's choices minus 'none'."""
    assert set(MODEL_NAMES) == set(STRUCTURE_MODELS) - {"none"}
    for name in MODEL_NAMES:
        cls = model_class(name)
        assert issubclass(cls, WingModel) and cls.name == name
    with pytest.raises(UserError, match="structure.model.*'beam'.*'ffrf'.*'rigid'"):
        model_class("shell")


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_class_level_contract(name):
    """Declared capabilities are known ones and come with their methods; solver defaults are
    valid solver keys and values; the mass and memory estimate need no Exudyn system."""
    cls = model_class(name)
    assert set(cls.capabilities) <= set(CAPABILITIES)
    if "batched_sections" in cls.capabilities:
        assert callable(getattr(cls, "section_states"))
    if "modal_aero_jacobian" in cls.capabilities:
        for m in ("strip_rows", "mode_row_changes", "modal_force", "modal_forces", "set_aero_matrices"):
            assert callable(getattr(cls, m)), m
        assert isinstance(cls.__dict__.get("n_modes"), property)
    fields = {f.name for f in dataclasses.fields(SolverConfig)}
    assert set(cls.solver_defaults) <= fields
    CFG.with_overrides({f"solver.{k}": v for k, v in cls.solver_defaults.items()})   # validates
    assert cls.wing_mass_kg(CFG) == pytest.approx(0.1003, rel=1e-3), "the default plate: 0.100 kg"
    est = cls.memory_estimate_bytes(CFG)
    assert isinstance(est, int) and 50e6 < est < 200e6, est
    cls.check_config(CFG)   # the default case is taken by every model


def _built(model, side=1, **opts):
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    g = mbs.AddObject(ii.ObjectGround())
    HT = np.eye(4)
    HT[:3, :3] = np.array([[1.0, 0.0, 0.0], [0.0, math.cos(0.4), -math.sin(0.4)], [0.0, math.sin(0.4), math.cos(0.4)]])
    y = np.linspace(0.03, L, 6)
    w = add_wing(mbs, CFG, side, g, HT, y, model=model, gravity=False, **opts)
    mbs.Assemble()
    return SC, mbs, w, y


@pytest.mark.parametrize("model", MODEL_NAMES)
def test_edge_points_and_twist_follow_the_deformed_sections(model):
    """Loaded and deformed (20 ms of a nose-up couple from rest, SolveDynamic: every model can
    do that, while SolveStatic refuses geometrically exact beams on rotated RotVecLG nodes,
    exudyn-notes 9.1): ``edge_points()`` = the section state's LE and TE points (1e-12), at
    other stations the chord length stays c (1e-6); ``twist_deg_at`` at the tip =
    ``tip_twist_deg`` (1e-9 deg) and is nose-up positive for a nose-up couple."""
    SC, mbs, w, y = _built(model)
    w.apply_strip_loads(mbs, np.tile([0.0, 0.0, 0.02], (6, 1)), np.tile([0.0, 0.0, -0.02], (6, 1)))
    ss = exu.SimulationSettings()
    ss.solution.file.write = False
    ti = ss.timeIntegration
    ti.numberOfSteps, ti.endTime, ti.verboseMode = 20, 0.02, 0
    ti.newton.relativeTolerance, ti.newton.absoluteTolerance = 1e-8, 1e-10
    mbs.SolveDynamic(ss)
    st = w.section_state(mbs)
    p_le, p_te = w.edge_points(mbs)
    assert np.allclose(p_le, st.p_le, atol=1e-12) and np.allclose(p_te, st.p_te, atol=1e-12)
    ys = np.array([0.0, 0.1234, L])
    q_le, q_te = w.edge_points(mbs, ys)
    assert q_le.shape == (3, 3) and np.allclose(np.linalg.norm(q_te - q_le, axis=1), CFG.wing.chord_m, rtol=1e-6)
    tw = w.twist_deg_at(mbs, ys)
    assert tw.shape == (3,) and tw[-1] == pytest.approx(w.tip_twist_deg(mbs), abs=1e-9)
    if model != "rigid":
        assert tw[-1] > 1e-3 and abs(tw[0]) < 1e-6, "nose-up couple: positive twist, none at the root"


@pytest.mark.parametrize("model", MODEL_NAMES)
def test_every_model_has_graphics_and_items(model):
    """Exudyn's renderer shows the wing as built: the rigid wing a plate-sized brick, the beam
    its plate cross-section, the ffrf wing its FE surface; ``items`` holds the clamp."""
    SC, mbs, w, _ = _built(model)
    assert "clamp_joint" in w.items and w.items["clamp_joint"] == w.clamp_joint
    if model == "rigid":
        gd = mbs.GetObject(w.body, addGraphicsData=True)["VgraphicsData"]
        pts = np.asarray(gd[0]["points"]).reshape(-1, 3)
        assert np.allclose(np.ptp(pts, axis=0), [CFG.wing.chord_m, L, CFG.wing.structure.plate.thickness_m])
    elif model == "beam":
        poly = np.asarray(mbs.GetObject(w.elements[0])["VsectionGeometry"].polygonalPoints.GetPythonObject())
        assert np.allclose(np.ptp(poly, axis=0), [CFG.wing.chord_m, CFG.wing.structure.plate.thickness_m])
    elif model == "spar":   # the tube along the LE, the skin as the ribs' thin plates tiling the planform
        poly = np.asarray(mbs.GetObject(w.elements[0])["VsectionGeometry"].polygonalPoints.GetPythonObject())
        assert np.allclose(np.ptp(poly, axis=0), CFG.wing.structure.plate.thickness_m, rtol=0.05)   # no tube: skin thickness
        span = 0.0
        for rib in w.items["ribs"]:
            pts = np.asarray(mbs.GetObject(rib, addGraphicsData=True)["VgraphicsData"][0]["points"]).reshape(-1, 3)
            ext = np.ptp(pts @ w.R_nr.T, axis=0)      # root axes: chord, span, normal
            assert ext[0] == pytest.approx(CFG.wing.chord_m) and ext[2] == pytest.approx(CFG.wing.structure.plate.thickness_m)
            span += ext[1]
        assert span == pytest.approx(L)
    elif model == "ancf":   # the plate elements, drawn by Exudyn as they deform
        a = CFG.structure.ancf
        assert len(w.elements) == a.span_elements * a.chord_elements
        assert all(mbs.GetObject(e)["Vshow"] for e in w.elements)
    else:
        assert len(mbs.GetObject(w.body)["VtriangleMesh"]) == 2 * CFG.structure.span_elements * CFG.structure.chord_elements


def test_ffrf_memory_estimate_grows_with_the_mesh_and_refuses_nothing_by_itself():
    """The plate model's dense linear algebra: the estimate grows as (nodes)^2; the mesh of
    issue 10 that was killed at 24 GB (200 x 50) is estimated above 24 GiB; the measured peaks
    (ffrf.py's table) lie below the estimates."""
    ffrf = model_class("ffrf")
    est = {n: ffrf.memory_estimate_bytes(CFG.with_overrides({"structure.span_elements": n[0],
                                                               "structure.chord_elements": n[1]}))
           for n in ((12, 4), (40, 10), (60, 15), (200, 50))}
    for mesh, measured_mb in (((12, 4), 85), ((40, 10), 238), ((60, 15), 738)):
        assert measured_mb * 2 ** 20 < est[mesh] < 1.3 * measured_mb * 2 ** 20, (mesh, est[mesh] / 2 ** 20)
    assert est[(200, 50)] > 24 * 2 ** 30
    assert case.memory_estimate_bytes(CFG) == est[(12, 4)]
    assert case.memory_estimate_bytes(CFG.with_overrides({"structure.model": "none"})) is None


# ---------------------------------------------------------------------------------------------
# solver defaults: applied wherever the case leaves the key out, never over a given value


@pytest.fixture
def beam_wants_full_newton(monkeypatch):
    monkeypatch.setattr(model_class("beam"), "solver_defaults", {"newton": "full", "relative_tolerance": 1e-5})


def test_solver_defaults_python_api_and_with_overrides(beam_wants_full_newton):
    beam = case.resolve(RunConfig().with_overrides({"structure.model": "beam"}))
    assert (beam.solver.newton, beam.solver.relative_tolerance) == ("full", 1e-5)
    assert case.resolve(beam) == beam, "idempotent"
    given = case.resolve(RunConfig().with_overrides({"structure.model": "beam", "solver.newton": "modified"}))
    assert (given.solver.newton, given.solver.relative_tolerance) == ("modified", 1e-5), "a given key wins"
    direct = RunConfig(structure=dataclasses.replace(RunConfig().structure, model="beam"),
                       solver=dataclasses.replace(RunConfig().solver, relative_tolerance=3e-4))
    r = case.resolve(direct)
    assert (r.solver.newton, r.solver.relative_tolerance) == ("full", 3e-4), "a non-default value set in Python wins"
    assert case.resolve(RunConfig()).solver == RunConfig().solver, "ffrf declares no defaults"


def test_solver_defaults_run_file_and_set(beam_wants_full_newton, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "r.toml").write_text('[solver]\nnewton = "modified"\n')
    from_set = case.resolve(load_run(None, {"structure.model": "beam"}))          # model from --set
    assert from_set.solver.newton == "full"
    kept = case.resolve(load_run(tmp_path / "r.toml", {"structure.model": "beam"}))
    assert (kept.solver.newton, kept.solver.relative_tolerance) == ("modified", 1e-5), "the file's key wins"
    over = case.resolve(load_run(None, {"structure.model": "beam", "solver.relative_tolerance": 1e-4}))
    assert over.solver.relative_tolerance == 1e-4, "--set of the default value still counts as given"


def test_solver_defaults_in_a_sweep_over_the_model(beam_wants_full_newton, tmp_path):
    from exuflap.results import config_hash
    from exuflap.sweeps import load_sweep

    p = tmp_path / "s.toml"
    p.write_text('[solver]\nrelative_tolerance = 1e-4\n[sweep]\nstructure.model = ["rigid", "beam"]\n')
    (_, rigid), (_, beam) = load_sweep(p)[3]
    assert (rigid.solver.newton, beam.solver.newton) == ("modified", "full")
    assert beam.solver.relative_tolerance == 1e-4, "the sweep file's own key wins"
    assert config_hash(beam) != config_hash(case.resolve(beam.with_overrides({"solver.newton": "modified"})))


def test_summary_records_the_resolved_solver_keys(monkeypatch, tmp_path):
    """A rigid-wing run whose model (for this test) wants a Newton tolerance of 3e-5: the run
    uses it and summary.json's config records it; rerunning that config changes nothing."""
    import exuflap

    monkeypatch.setattr(model_class("rigid"), "solver_defaults", {"relative_tolerance": 3e-5})
    over = {"structure.model": "rigid", "aero.strips": 4, "solver.cycles": 0.5, "solver.evaluate_cycles": 0.5,
            "solver.step_s": 5e-3, "output.plots": False}
    res = exuflap.run(None, tmp_path / "r", overrides=over)
    assert res.config.solver.relative_tolerance == 3e-5
    s = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert s["config"]["solver"]["relative_tolerance"] == 3e-5
    exuflap.run(exuflap.config.from_dict(RunConfig, s["config"]), tmp_path / "r2")
    assert (tmp_path / "r2" / "timeseries.csv").read_bytes() == (tmp_path / "r" / "timeseries.csv").read_bytes()
