"""Fixed-step integrators against solve_ivp, convergence order, and backend agreement."""
import numpy as np
import pytest
from arm_closed_form import ClosedFormArm

from dd2lm_sim.arm_model import ArmModel, build_arm_model
from dd2lm_sim.plant import Plant


def drive(t):
    """Saturating reversing drive, a quiet spell in which stiction catches the links,
    then a push past break-away."""
    if t >= 1.35:
        return (2.0, -1.0)
    if t >= 0.5:
        return (0.3, -0.2)
    return (30.0 * np.sin(2 * np.pi * 2 * t), 12.0 * np.sin(2 * np.pi * 2 * t + 1.0))


def run(params, integrator, friction, n, dt=1e-3, substeps=1, model=None):
    plant = Plant(model or build_arm_model(params), friction=friction, integrator=integrator,
                  substeps=substeps)
    plant.reset(q=(0.1, -0.3), v=(0.5, -1.0))
    out = []
    for k in range(n):
        plant.step(dt, drive(k * dt))
        out.append(np.r_[plant.q, plant.v, plant.current, plant.stuck])
    return np.array(out), plant


def test_rk4_matches_solve_ivp_through_stick_slip(params):
    rk4, p_rk4 = run(params, "rk4", "stiction", 1500)
    ivp, p_ivp = run(params, "solve_ivp", "stiction", 1500)
    stuck = rk4[:, 6:8]
    assert stuck[:, 0].sum() > 50 and stuck[:, 1].sum() > 200, "both links must stick"
    assert not any(p_rk4.stuck) and not any(p_ivp.stuck), "and slip again"
    np.testing.assert_array_equal(stuck, ivp[:, 6:8], "same stick/slip history")
    # events located inside the step keep RK4 at its smooth-case accuracy (~1e-11 here)
    np.testing.assert_allclose(rk4[:, :6], ivp[:, :6], rtol=0, atol=1e-9)


@pytest.mark.parametrize("integrator, order", [("euler", 1), ("rk4", 4)])
def test_convergence_order(params, integrator, order):
    """On a smooth (viscous, unsaturated) run the error falls as h^order."""
    p = params.replace(v_max=1000.0, i_peak=1000.0, i_cont=1000.0)
    def smooth(n, substeps):
        plant = Plant(build_arm_model(p), friction="viscous", integrator=integrator, substeps=substeps)
        plant.reset(v=(1.0, -2.0))
        for k in range(n):
            plant.step(1e-2, (3.0 * np.sin(3 * k * 1e-2), 2.0))
        return np.r_[plant.q, plant.v]
    ref_plant = Plant(build_arm_model(p), friction="viscous", integrator="solve_ivp",
                      ivp_options={"method": "DOP853", "rtol": 1e-12, "atol": 1e-13})
    ref_plant.reset(v=(1.0, -2.0))
    for k in range(50):
        ref_plant.step(1e-2, (3.0 * np.sin(3 * k * 1e-2), 2.0))
    ref = np.r_[ref_plant.q, ref_plant.v]
    e1 = np.abs(smooth(50, 2) - ref).max()
    e2 = np.abs(smooth(50, 4) - ref).max()
    assert np.log2(e1 / e2) == pytest.approx(order, abs=0.25)


@pytest.mark.parametrize("backend", ["pinocchio", "bondgraph"])
def test_backends_follow_the_hand_derivation(params, backend):
    """The plant on the bond-graph model (the default, generated M and c) and on
    Pinocchio follows a run on the hand derivation (test oracle) through stick/slip
    and saturation."""
    hand = ArmModel(params, ClosedFormArm(params), "hand")
    ref, _ = run(params, "rk4", ("stiction", "viscous"), 300, model=hand)
    got, _ = run(params, "rk4", ("stiction", "viscous"), 300, model=build_arm_model(params, backend))
    np.testing.assert_allclose(got, ref, atol=1e-11)


def test_euler_runs_the_same_model(params):
    coarse, _ = run(params, "euler", "viscous", 300, substeps=20)
    fine, _ = run(params, "rk4", "viscous", 300)
    np.testing.assert_allclose(coarse[:, :4], fine[:, :4], atol=5e-3)
