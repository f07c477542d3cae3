"""The observer's written-out step (dd2lm_control.observer.plain_step) against the loop it replaces."""
import numpy as np
import pytest

from dd2lm_control.observer.plain_step import plain_step


def _xdot(x, w):           # a small nonlinear system: 3 states, 2 volts, then 3 observer inputs
    u, l = w[:2], w[2:]
    return (x[1] + l[0], -np.sin(x[0]) + u[0] * x[2] + l[1], -0.5 * x[2] + u[1] + l[2])


def _outputs(x, w):
    assert w[2:] == (0.0, 0.0, 0.0)
    return (x[0], x[1] * x[2], x[2] + 0.1 * w[0])


def _friction(x, u):       # a state-dependent correction of the volts, as the smooth law's
    return (u[0] - 0.2 * np.tanh(x[1] / 0.01), u[1])


def _reference_step(x, u, y, dt, index, T, integrator, motor_input=None):
    def f(x):
        yh = _outputs(x, (*u, 0.0, 0.0, 0.0))
        e = [yk - yh[i] for yk, i in zip(y, index)]
        v = u if motor_input is None else motor_input(x, u)
        return _xdot(x, (*v, *[sum(t * ek for t, ek in zip(row, e)) for row in T]))
    if integrator == "euler":
        return [a + dt * b for a, b in zip(x, f(x))]
    k1 = f(x)
    k2 = f([a + 0.5 * dt * b for a, b in zip(x, k1)])
    k3 = f([a + 0.5 * dt * b for a, b in zip(x, k2)])
    k4 = f([a + dt * b for a, b in zip(x, k3)])
    return [a + dt / 6.0 * (b1 + 2.0 * (b2 + b3) + b4) for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4)]


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
@pytest.mark.parametrize("motor_input", [None, _friction])
def test_the_written_out_step_is_the_loop_s_integration(integrator, motor_input):
    rng = np.random.default_rng(4)
    index, T = [2, 0], rng.uniform(-3.0, 3.0, (3, 2)).tolist()
    step = plain_step(_xdot, _outputs, index, T, integrator, 2, motor_input)
    x = [0.3, -0.2, 0.7]
    for _ in range(50):
        u, y = rng.uniform(-1, 1, 2).tolist(), rng.uniform(-1, 1, 2).tolist()
        want = _reference_step(x, u, y, 1e-2, index, T, integrator, motor_input)
        x = step(x, u, y, 1e-2)
        np.testing.assert_allclose(x, want, rtol=1e-14, atol=1e-15)


def test_a_bad_gain_or_integrator_is_refused_by_name():
    with pytest.raises(ValueError, match="integrator 'heun' is not one of euler, rk4"):
        plain_step(_xdot, _outputs, [0], [[1.0]] * 3, "heun", 2)
    with pytest.raises(ValueError, match="each of the 3 rows needs 2 entries"):
        plain_step(_xdot, _outputs, [0, 1], [[1.0, 2.0], [1.0], [0.0, 0.0]], "rk4", 2)
    with pytest.raises(ValueError, match="the gain must be finite"):
        plain_step(_xdot, _outputs, [0], [[1.0], [float("nan")], [0.0]], "rk4", 2)
