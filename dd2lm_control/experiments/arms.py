"""The arm an offline experiment closes its loop around.

``ModelArm`` is the thesis's SIMULAB configuration (figures 5.4 and 6.3):
the forward model itself, integrated by RK4 with the voltage held over each
sample, the amplifier's ±v_max applied, and white noise optionally added to
the measurements from a given time. ``DaqArm`` is the simulated hardware
(``dd2lm_sim.plant.Plant`` behind ``dd2lm_sim.daq.SimulatedDaq``, read
through ``dd2lm_hw.calibration.Calibration``): quantised potentiometers and
tachometers with ripple, amplifier current limits, stiction.

Both have ``reset(q, v)``, ``measure() -> JointState``, ``step(dt, volts)
-> applied volts``, ``true_state() -> JointState`` and ``close()``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..signals import JointState

ARMS = ("model", "daq")


@dataclass(frozen=True)
class MeasurementNoise:
    """White noise std on the measurements: positions [rad], velocities [rad/s].

    Defaults are of the size the thesis saw (§4, §5.3.2): a fraction of a
    potentiometer LSB on positions, a few per cent of full scale on the
    first tachometer and a very poor second velocity (0.5 rad/s, the
    differentiated position of joint 2 at the arm's sample rate).
    """
    q: tuple[float, float] = (0.002, 0.002)
    v: tuple[float, float] = (0.05, 0.5)
    start: float = 0.0

    def __post_init__(self):
        for name in ("q", "v"):
            value = getattr(self, name)
            if len(value) != 2 or any(not np.isfinite(x) or x < 0 for x in value):
                raise ValueError(f"noise.{name} = {value} must be two finite std values >= 0")


QUIET = MeasurementNoise(q=(0.0, 0.0), v=(0.0, 0.0))


class ModelArm:
    """Forward model (eq 6.34-6.36 inverted) integrated by RK4; see module doc."""

    def __init__(self, params, backend: str = "pinocchio", friction: str = "viscous",
                 noise: MeasurementNoise = QUIET, seed: int = 0, substeps: int = 1):
        from dd2lm_sim.arm_model import ArmModel

        if int(substeps) < 1:
            raise ValueError(f"substeps = {substeps} must be >= 1")
        self.model = ArmModel(params, backend, friction)
        self.v_max = params.amplifier.v_max
        self.noise = noise
        self.substeps = int(substeps)
        self.rng = np.random.default_rng(seed)
        self._nq, self._nv = np.asarray(noise.q, float), np.asarray(noise.v, float)
        self.t = 0.0
        self.q, self.v = np.zeros(2), np.zeros(2)

    def reset(self, q, v) -> None:
        self.t = 0.0
        self.q, self.v = np.array(q, float), np.array(v, float)

    def true_state(self) -> JointState:
        return JointState(self.q.copy(), self.v.copy())

    def measure(self) -> JointState:
        q, v = self.q.copy(), self.v.copy()
        if self.t >= self.noise.start - 1e-12:
            q += self._nq * self.rng.standard_normal(2)
            v += self._nv * self.rng.standard_normal(2)
        return JointState(q, v)

    def step(self, dt: float, volts) -> np.ndarray:
        u = np.clip(np.asarray(volts, float), -self.v_max, self.v_max)
        acc = self.model.forward_from_voltage
        h = dt / self.substeps
        q, v = self.q, self.v
        for _ in range(self.substeps):
            a1 = acc(q, v, u)
            q2, v2 = q + 0.5 * h * v, v + 0.5 * h * a1
            a2 = acc(q2, v2, u)
            q3, v3 = q + 0.5 * h * v2, v + 0.5 * h * a2
            a3 = acc(q3, v3, u)
            q4, v4 = q + h * v3, v + h * a3
            a4 = acc(q4, v4, u)
            q = q + h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4)
            v = v + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        self.q, self.v = q, v
        self.t += dt
        return u

    def close(self) -> None:
        pass


class DaqArm:
    """The simulated hardware behind its DAQ (contract in docs/architecture.md)."""

    def __init__(self, params, backend: str = "pinocchio", friction: str = "stiction",
                 noise: bool = True, seed: int = 0, substeps: int = 1):
        try:
            from dd2lm_hw.calibration import Calibration
            from dd2lm_sim.daq import SimulatedDaq
            from dd2lm_sim.plant import Plant
        except ImportError as exc:
            raise ValueError(f"arm 'daq' needs the simulated arm (dd2lm_sim.plant, dd2lm_sim.daq, "
                             f"dd2lm_hw.calibration), which is not available ({exc}); use arm 'model'") from None
        self.plant = Plant(params, friction=friction, backend=backend, integrator="rk4", substeps=substeps)
        self.daq = SimulatedDaq(self.plant, params, seed=seed, noise=noise)
        self.calibration = Calibration(params)

    def reset(self, q, v) -> None:
        self.plant.reset(np.asarray(q, float), np.asarray(v, float))

    def true_state(self) -> JointState:
        return JointState(np.array(self.plant.q, float), np.array(self.plant.v, float))

    def measure(self) -> JointState:
        return self.calibration.to_joint_state(self.daq.read_inputs())

    def step(self, dt: float, volts) -> np.ndarray:
        self.daq.write_outputs(self.calibration.motor_to_dac(np.asarray(volts, float)))
        self.daq.advance(dt)
        return np.array(self.plant.applied_voltage, float)

    def close(self) -> None:
        self.daq.close()


@dataclass(frozen=True)
class ArmSpec:
    """Which arm a run uses and how: kind 'model' or 'daq', friction, noise."""
    kind: str = "model"
    friction: str = "viscous"
    noise: MeasurementNoise = field(default_factory=lambda: QUIET)
    substeps: int = 1


def build_arm(spec: ArmSpec, params, backend: str = "pinocchio", seed: int = 0):
    if spec.kind == "model":
        return ModelArm(params, backend, spec.friction, spec.noise, seed, spec.substeps)
    if spec.kind == "daq":
        noisy = any(x > 0 for x in (*spec.noise.q, *spec.noise.v))
        return DaqArm(params, backend, spec.friction, noisy, seed, spec.substeps)
    raise ValueError(f"arm '{spec.kind}' is not one of {', '.join(ARMS)}")
