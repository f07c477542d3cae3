"""Energy balance: ∫u·i − ∫ra·i² − ∫τf·ω = Δ(kinetic + magnetic energy)."""
import numpy as np
import pytest

from dd2lm_sim.arm_model import build_arm_model
from dd2lm_sim.plant import Plant
from dd2lm_sim.rigid_body import PinocchioArm


def demand(t):
    """Saturating (±30 V) reversing drive with a quiet spell in which stiction holds."""
    if 0.5 <= t < 1.0:
        return (0.3, -0.2)
    return (30.0 * np.sin(2 * np.pi * 2 * t), 12.0 * np.sin(2 * np.pi * 2 * t + 1.0))


@pytest.mark.parametrize("friction, inductance, integrator", [
    ("viscous", False, "rk4"), ("stiction", False, "rk4"), (("stiction", "viscous"), True, "rk4"),
    ("stiction", False, "solve_ivp")])
def test_energy_balance(params, friction, inductance, integrator):
    p = params.replace(inductance=inductance)
    # with inductance, demand jumps excite the 0.26 ms electrical transient: finer steps
    plant = Plant(build_arm_model(p), friction=friction, track_energy=True, integrator=integrator,
                  substeps=32 if inductance else 1)
    plant.reset(q=(0.1, -0.3))
    ke0 = PinocchioArm(p).kinetic_energy(plant.q, plant.v)
    log = []
    for k in range(1500):
        plant.step(1e-3, demand(k * 1e-3))
        log.append((plant.v.copy(), plant.stuck))
    e = plant.energy
    # the stored energy change, independently of the plant's bookkeeping
    ke = PinocchioArm(p).kinetic_energy(plant.q, plant.v)
    stored = ke - ke0
    if inductance:
        i = plant.current
        stored += 0.5 * (p.motor.la_1 * i[0] ** 2 + p.motor.la_2 * i[1] ** 2)
    assert stored == pytest.approx(e["stored"], rel=1e-12)
    residual = e["input"] - e["resistive"] - e["friction"] - stored
    tol = 1e-6  # J; RK4 at 1 ms keeps the books to ~1e-9 J here, every term is ≥ 1e3·tol
    assert abs(residual) < tol
    # the balance with any one term left out must fail the same tolerance
    terms = {"input": e["input"], "resistive": -e["resistive"], "friction": -e["friction"],
             "stored": -stored}
    for name in terms:
        without = sum(v for k, v in terms.items() if k != name)
        assert abs(without) > 1e3 * tol, f"balance would not notice a missing {name} term"
    sticks = "stiction" in (friction if isinstance(friction, tuple) else (friction,))
    assert any(s[0] for _, s in log) == sticks, "the stiction runs must include sticking"
    assert max(abs(u) for k in range(1500) for u in demand(k * 1e-3)) > p.amplifier.v_max


def test_viscous_loss_matches_an_independent_quadrature(params):
    plant = Plant(build_arm_model(params), friction="viscous", track_energy=True, substeps=4)
    b = np.array(params.friction.b)
    dt, loss, prev = 1e-4, 0.0, 0.0
    for k in range(10000):
        plant.step(dt, demand(k * dt))
        now = float(b @ plant.v ** 2)
        loss += 0.5 * (prev + now) * dt
        prev = now
    assert plant.energy["friction"] == pytest.approx(loss, rel=1e-5)
