"""Exudyn rig (exuflap.rig.stand / exuflap.rig.solver): mechanism kinematics, drive, load cell.

Most tests use a *local stand-in wing* (a plain rigid plate, defined below) so that they check
the mechanism, stand and drive independently of the wing models of exuflap.rig.wings; one test
repeats the load-cell and energy checks with every registered wing model.
All runs are wind off (no coupling loads) and short (1.5 flap cycles at 4 Hz, h = 1 ms).
"""
import functools
import math

import numpy as np
import pytest

from exuflap.config import RunConfig
from exuflap.errors import SimulationError
from exuflap.rig.crank_rocker import CrankRocker
from exuflap.rig.solver import simulate_rig, strip_stations
from exuflap.rig.stand import build_rig, rot_y, sinusoid_schedule
from exuflap.rig.wings.base import body_initial_frame

F = 4.0
OMEGA = 2 * math.pi * F
RAMP_S = 0.5 / F                      # rig.ramp_cycles = 0.5 (default)


# ----------------------------------------------------------------------------------------------
# Stand-in wing: a rigid thin plate clamped to the rocker (same interface subset as WingModel).


class StandInWing:
    model = "standin"

    def __init__(self, mbs, cfg, side, root_body, root_HT, strip_y):
        import exudyn.itemInterface as ii
        from exudyn import rigidBodyUtilities as rbu

        L, c = cfg.wing.half_span_m, cfg.wing.chord_m
        p = cfg.wing.structure.plate
        self.mass_kg = m = p.density_kg_m3 * p.thickness_m * c * L
        self.g = cfg.structure.gravity_m_s2
        pb, Rb, _, _ = body_initial_frame(mbs, root_body)    # the rocker's node, whatever its type
        HT = np.asarray(root_HT, float)
        R = Rb @ HT[:3, :3]
        r_cm = np.array([c / 2, side * L / 2, 0.0])
        p_cm = pb + Rb @ HT[:3, 3] + R @ r_cm
        self.J = np.diag([m * L * L / 12, m * c * c / 12, m * (c * c + L * L) / 12])
        self.node = mbs.AddNode(ii.NodeRigidBodyEP(referenceCoordinates=list(p_cm)
                                                   + list(rbu.RotationMatrix2EulerParameters(R))))
        self.body = mbs.AddObject(ii.ObjectRigidBody(nodeNumber=self.node, mass=m,
                                                     inertia=list(np.diag(self.J)) + [0, 0, 0]))
        mk = mbs.AddMarker(ii.MarkerBodyMass(bodyNumber=self.body))
        mbs.AddLoad(ii.LoadMassProportional(markerNumber=mk, loadVector=[0, 0, -self.g]))
        m0 = mbs.AddMarker(ii.MarkerBodyRigid(bodyNumber=root_body, localHT=HT))
        m1 = mbs.AddMarker(ii.MarkerBodyRigid(bodyNumber=self.body, localHT=_ht(np.eye(3), -r_cm)))
        mbs.AddObject(ii.ObjectJointGeneric(markerNumbers=[m0, m1], constrainedAxes=[1] * 6))

    def _out(self, mbs, v):
        import exudyn as exu
        return np.asarray(mbs.GetNodeOutput(self.node, getattr(exu.OutputVariableType, v)))

    def momentum_rate(self, mbs):
        return self.mass_kg * self._out(mbs, "Acceleration")

    def kinetic_energy(self, mbs):
        v, om = self._out(mbs, "Velocity"), self._out(mbs, "AngularVelocityLocal")
        return 0.5 * self.mass_kg * v @ v + 0.5 * om @ self.J @ om

    def gravitational_energy(self, mbs):
        return self.mass_kg * self.g * self._out(mbs, "Position")[2]

    def elastic_energy(self, mbs):
        return 0.0

    def tip_deflection_m(self, mbs):
        return 0.0

    def tip_twist_deg(self, mbs):
        return 0.0


def _ht(R, p):
    h = np.eye(4)
    h[:3, :3], h[:3, 3] = R, p
    return h


def standin_factory(mbs, cfg, side, root_body, root_HT, strip_y):
    return StandInWing(mbs, cfg, side, root_body, root_HT, strip_y)


class Probe:
    """A 'coupling' that applies no loads and records energies and extra read-outs per step."""

    attached = 0

    def attach(self, mbs, rig, cfg):
        self.rig = rig
        Probe.attached += 1

    def record(self, mbs, t):
        import exudyn as exu

        r = self.rig
        mr = r.momentum_rate(mbs)
        out = dict(ke=r.kinetic_energy(mbs), pe=r.gravitational_energy(mbs), el=r.elastic_energy(mbs),
                   power=r.motor_power_W(mbs), flap_left=r.flap_angle_left_rad(mbs), inertial_y=-mr[1])
        if r.cranks:
            om = np.asarray(mbs.GetNodeOutput(r.cranks[0].node, exu.OutputVariableType.AngularVelocity))
            out["crank_rate"] = float(om @ r.R_rig[:, 0])
        return out


# Newton tolerance 1e-10 (default 1e-6): the identities tested below (mirror symmetry, half = full,
# pitch = rotation) are exact for the model, and at relTol 1e-6 the load cells of different but
# equivalent models differ at the Newton-tolerance level (~4e-4 relative, measured; 1e-8 gives
# 1e-5, 1e-10 gives 3e-7), which would hide a real error of that size.
# Verification numerics (1 ms step, tight Newton tolerance), not the faster run defaults.
BASE = {"structure.model": "rigid", "aero.model": "none", "solver.cycles": 1.5, "solver.evaluate_cycles": 1.0,
        "solver.relative_tolerance": 1e-10, "solver.step_s": 1e-3}


@functools.lru_cache(maxsize=None)
def run(standin=True, **over):
    cfg = RunConfig().with_overrides({**BASE, **{k.replace("__", "."): v for k, v in over.items()}})
    return simulate_rig(cfg, Probe(), add_wing=standin_factory if standin else None), cfg


def after_ramp(c, extra=0.0):
    return c["time_s"] > RAMP_S + extra + 1e-9


# ----------------------------------------------------------------------------------------------


def test_dof_exactly_one_per_side_and_no_redundant_constraints():
    import exudyn as exu

    cfg = RunConfig().with_overrides(BASE)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    rig = build_rig(mbs, cfg, strip_stations(cfg), add_wing=standin_factory)
    mbs.Assemble()
    exu.config.printToConsole = False
    try:
        driven = mbs.ComputeSystemDegreeOfFreedom()
        for j in rig.drive_joints:          # free the prescribed crank rotation
            mbs.SetObjectParameter(j, "constrainedAxes", [1, 1, 1, 1, 1, 0])
        mbs.Assemble()
        free = mbs.ComputeSystemDegreeOfFreedom()
    finally:
        exu.config.printToConsole = True
    assert driven["redundantConstraints"] == 0 and free["redundantConstraints"] == 0, "no redundant constraints"
    assert driven["degreeOfFreedom"] == 0, "driven rig is fully prescribed"
    assert free["degreeOfFreedom"] == 2, "undriven: exactly 1 DOF per side (two sides)"


def test_flap_angle_equals_closed_form_four_bar():
    c, cfg = run()
    m = CrankRocker.from_config(cfg)
    sel = after_ramp(c)
    beta = np.radians(c["flap_angle_deg"][sel])
    err = np.abs(beta - m.flap_angle(OMEGA * c["time_s"][sel])).max()
    assert err < 1e-6, f"Exudyn vs closed-form flap angle: {err:.2e} rad (tol 1e-6 rad)"
    # During the ramp too, with the ramped crank angle (same closed form).
    psi = np.radians(c["crank_angle_deg"])
    err_all = np.abs(np.radians(c["flap_angle_deg"]) - m.flap_angle(psi)).max()
    assert err_all < 1e-6, f"flap angle vs closed form at the measured crank angle: {err_all:.2e} rad"


def test_crank_turns_at_constant_speed_after_ramp():
    c, _ = run()
    sel = after_ramp(c)
    psi = np.unwrap(np.radians(c["crank_angle_deg"]))[sel]
    t = c["time_s"][sel]
    # psi = omega t (the Eq. 20 phase) exactly after the ramp.
    dev = np.abs(np.angle(np.exp(1j * (psi - OMEGA * t)))).max()
    assert dev < 1e-7, f"crank angle - omega t: {dev:.2e} rad (tol 1e-7 rad)"
    rate = c["crank_rate"][after_ramp(c, 0.1)]
    assert np.abs(rate / OMEGA - 1).max() < 1e-4, "crank angular velocity = omega within 1e-4 relative"
    assert c["crank_rate"][0] == pytest.approx(0.0, abs=1e-12), "starts from rest"


@pytest.mark.parametrize("over", [{}, {"rig__layout": "half"}, {"motion__pitch_deg": 0.0},
                                  {"motion__drive": "sinusoid"}])
def test_loadcell_equals_minus_momentum_rate_wind_off(over):
    c, _ = run(**over)
    # Scale: the vertical inertial load (the horizontal one vanishes at pitch 0: the mechanism
    # moves in the rig's y-z plane).
    scale = np.abs(c["inertial_vertical_N"]).max()
    assert scale > 1.0, "sanity: inertial loads of order N"
    for lc, inert in (("loadcell_vertical_N", "inertial_vertical_N"), ("loadcell_horizontal_N", "inertial_horizontal_N")):
        err = np.abs(c[lc] - c[inert]).max()
        assert err <= 1e-6 * scale, f"{lc} vs -sum m a_cm: {err:.2e} N of {scale:.2f} N (tol 1e-6 rel)"
    err_y = np.abs(c["loadcell_lateral_N"] - c["inertial_y"]).max()
    assert err_y <= 1e-6 * np.abs(c["inertial_vertical_N"]).max(), "lateral load cell vs -sum m a_y"
    assert abs(c["loadcell_vertical_N"][0]) < 1e-9, "tared: zero at rest (t = 0)"


@pytest.mark.parametrize("drive", ["crank-rocker", "sinusoid"])
def test_motor_work_equals_energy_change(drive):
    c, _ = run(motion__drive=drive)
    t = c["time_s"]
    e = c["ke"] + c["pe"] + c["el"]
    e = e - e[0]
    w = np.concatenate([[0.0], np.cumsum(0.5 * (c["power"][1:] + c["power"][:-1]) * np.diff(t))])
    scale = np.abs(e).max()
    err = np.abs(w - e).max()
    assert scale > 0.5, "sanity: energy changes of order J"
    assert err <= 0.01 * scale, f"motor work vs change of kinetic + gravitational energy: {err:.3e} J of {scale:.3f} J (tol 1 %)"


def test_mirror_symmetry():
    c, _ = run()
    d = np.abs(c["flap_left"] - np.radians(c["flap_angle_deg"])).max()
    assert d < 1e-9, f"left vs right flap angle: {d:.2e} rad (tol 1e-9 rad)"
    lat = np.abs(c["loadcell_lateral_N"]).max()
    vert = np.abs(c["loadcell_vertical_N"]).max()
    assert lat <= 1e-6 * vert, f"lateral load cell {lat:.2e} N vs vertical {vert:.2f} N (tol 1e-6 rel)"


def test_half_rig_equals_full_rig():
    full, _ = run()
    half, _ = run(rig__layout="half")
    for k in ("loadcell_vertical_N", "loadcell_horizontal_N", "inertial_vertical_N", "inertial_horizontal_N",
              "motor_torque_Nm"):
        scale = np.abs(full[k]).max()
        err = np.abs(full[k] - half[k]).max()
        assert err <= 2e-6 * scale, f"{k}: half vs full {err:.2e} of {scale:.2f} (tol 2e-6 rel)"
    assert np.all(half["loadcell_lateral_N"] == 0.0), "half rig: lateral set to zero (symmetry)"


def test_sinusoid_drive_follows_eq20():
    c, cfg = run(motion__drive="sinusoid")
    t = c["time_s"]
    th0, th1 = math.radians(cfg.motion.flap_mean_deg), math.radians(cfg.motion.flap_amplitude_deg)
    beta = np.radians(c["flap_angle_deg"])
    sel = after_ramp(c)
    err = np.abs(beta[sel] - (th0 + th1 * np.sin(OMEGA * t[sel]))).max()
    assert err < 1e-7, f"flap angle vs Eq. 20 after the ramp: {err:.2e} rad (tol 1e-7)"
    err_r = np.abs(beta - th0 - sinusoid_schedule(t, OMEGA, th1, RAMP_S)).max()
    assert err_r < 1e-7, f"flap angle vs ramped Eq. 20: {err_r:.2e} rad"


def test_pitch_rotates_the_wind_off_load():
    """Rigid kinematics are prescribed, so -sum m a of the pitched rig is the unpitched one rotated by R_y."""
    c0, _ = run(motion__pitch_deg=0.0)
    c20, _ = run()
    R = rot_y(math.radians(20.0))
    f0 = np.column_stack([-c0["loadcell_horizontal_N"], c0["loadcell_lateral_N"], c0["loadcell_vertical_N"]])
    f20 = np.column_stack([-c20["loadcell_horizontal_N"], c20["loadcell_lateral_N"], c20["loadcell_vertical_N"]])
    rot = f0 @ R.T
    scale = np.abs(f0).max()
    err = np.abs(rot[:, [0, 2]] - f20[:, [0, 2]]).max()
    assert err <= 2e-6 * scale, f"pitched load vs rotated unpitched: {err:.2e} N of {scale:.2f} N (tol 2e-6 rel)"
    # and it is not trivially unchanged: pitch moves load from z into x
    assert np.abs(f20[:, 0] - f0[:, 0]).max() > 0.1 * scale


def test_coupling_protocol_and_columns():
    before = Probe.attached
    c, cfg = run(standin=True, solver__cycles=0.25, solver__evaluate_cycles=0.25, solver__relative_tolerance=1e-6)
    assert Probe.attached == before + 1, "attach called once, before solving"
    n = math.ceil(cfg.end_time_s / cfg.solver.step_s - 1e-9) + 1   # the run ends on a step boundary
    for k in ("time_s", "flap_angle_deg", "crank_angle_deg", "loadcell_vertical_N", "loadcell_horizontal_N",
              "loadcell_lateral_N", "inertial_vertical_N", "inertial_horizontal_N", "motor_torque_Nm",
              "tip_deflection_m", "tip_twist_deg", "lift_N", "thrust_N", "ke", "power"):
        assert len(c[k]) == n, f"one row per step plus t = 0: {k}"
    assert np.allclose(np.diff(c["time_s"]), cfg.solver.step_s, rtol=0, atol=1e-12)
    assert np.all(c["lift_N"] == 0) and np.all(c["thrust_N"] == 0), "wind off: lift/thrust stay 0"


def test_solver_failure_is_simulation_error():
    class Broken(Probe):
        def attach(self, mbs, rig, cfg):
            super().attach(mbs, rig, cfg)

            def bad(mbs, t):
                if t > 0.01:
                    raise FloatingPointError("aero diverged")
                return True
            rig.add_pre_step(bad)

    cfg = RunConfig().with_overrides({**BASE, "solver.cycles": 0.25, "solver.evaluate_cycles": 0.25})
    with pytest.raises(SimulationError) as e:
        simulate_rig(cfg, Broken(), add_wing=standin_factory)
    assert e.value.time_s is not None and 0.0 < e.value.time_s <= 0.012
    assert "likely cause" in str(e.value)


@pytest.mark.parametrize("model", ["rigid", "beam", "ffrf", "ancf"])
def test_with_the_wing_models(model):
    """Load cell = -sum m a and motor work = change of kinetic + elastic + gravitational energy
    with the wing models of exuflap.rig.wings (a missing or renamed model fails: model_class
    raises). Gravity on: every model's gravitational_energy enters the balance. Flexible wings:
    no structural damping (no dissipation read-out), one cycle, Newton relTol 1e-8 (at the
    default 1e-6 the FFRF wing agrees to 1.1e-6 only: the Newton tolerance, measured). The ANCF
    plate (1 ms step): load cell to 2e-15, motor work to 0.05 % with 27 % of the energy change
    elastic (measured)."""
    from exuflap.rig.wings import model_class

    model_class(model)
    over = {"structure__model": model, "standin": False}
    if model != "rigid":
        # The beam's stiff axial coordinates put Newton's round-off floor near 1e-7 relative
        # (exudyn-notes §4): 1e-8 stalls there, so the beam runs at the default 1e-6.
        over.update(structure__damping_ratio=0.0, solver__cycles=1.0,
                    solver__relative_tolerance=1e-6 if model == "beam" else 1e-8)
    standin = over.pop("standin")
    c, _ = run(standin=standin, **over)
    scale = np.abs(c["inertial_vertical_N"]).max()
    for k in ("vertical", "horizontal"):
        err = np.abs(c[f"loadcell_{k}_N"] - c[f"inertial_{k}_N"]).max()
        assert err <= 1e-6 * scale, f"{model}: {k} load cell vs -sum m a: {err:.2e} of {scale:.2f} N (tol 1e-6 rel)"
    e = c["ke"] + c["pe"] + c["el"]
    e = e - e[0]
    w = np.concatenate([[0.0], np.cumsum(0.5 * (c["power"][1:] + c["power"][:-1]) * np.diff(c["time_s"]))])
    err = np.abs(w - e).max()
    assert err <= 0.01 * np.abs(e).max(), f"{model}: motor work vs energy change {err:.3e} J (tol 1 %)"
