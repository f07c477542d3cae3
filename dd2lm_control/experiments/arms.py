"""The arm an offline experiment closes its loop around.

``ModelArm`` is the thesis's SIMULAB configuration (figures 5.4 and 6.3):
the simulated plant (``dd2lm_sim.plant.Plant`` on an arm model built once:
links, motors, amplifier limits, friction; RK4 with the voltage held over
each sample) read without
instruments, with white noise optionally added to the measurements from a
given time. ``DaqArm`` is the same plant behind its instruments
(``dd2lm_sim.daq.SimulatedDaq``, read through
``dd2lm_hw.calibration.Calibration``): quantised potentiometers and
tachometers with ripple.

Both have ``reset(q, v)``, ``measure() -> JointState``, ``true_state()
-> JointState``, ``read() -> (true, measured)``, ``step(dt, volts) ->
applied volts`` and ``close()``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dd2lm_sim.signals import JointState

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
            if len(value) == 0 or any(not np.isfinite(x) or x < 0 for x in value):
                raise ValueError(f"noise.{name} = {value} must be finite std values >= 0, one per joint")


QUIET = MeasurementNoise(q=(0.0, 0.0), v=(0.0, 0.0))


class ModelArm:
    """The simulated plant measured ideally, plus optional white noise; see module doc."""

    def __init__(self, model, friction: str = "viscous", noise: MeasurementNoise = QUIET,
                 seed: int = 0, substeps: int = 1, amplifier: bool = True):
        from dd2lm_sim.plant import Plant

        self.plant = Plant(model, friction=friction, integrator="rk4", substeps=int(substeps),
                           amplifier=amplifier)
        self.noise = noise
        self.rng = np.random.default_rng(seed)
        self._nq, self._nv = np.asarray(noise.q, float), np.asarray(noise.v, float)
        self._noisy = bool(np.any(self._nq > 0) or np.any(self._nv > 0))

    def reset(self, q, v) -> None:
        self.plant.reset(np.asarray(q, float), np.asarray(v, float))

    def true_state(self) -> JointState:
        return JointState(self.plant.q, self.plant.v)

    def measure(self) -> JointState:
        return self.read()[1]

    def read(self) -> tuple[JointState, JointState]:
        """(true state, measured state) now."""
        q, v = self.plant.q, self.plant.v
        true = JointState(q, v)
        if self._noisy and self.plant.t >= self.noise.start - 1e-12:
            return true, JointState(q + self._nq * self.rng.standard_normal(len(q)),
                                    v + self._nv * self.rng.standard_normal(len(v)))
        return true, true

    def step(self, dt: float, volts) -> np.ndarray:
        self.plant.step(dt, volts)
        return self.plant.applied_voltage

    def close(self) -> None:
        pass


class DaqArm:
    """The simulated hardware behind its DAQ (contract in docs/architecture.md)."""

    def __init__(self, model, friction: str = "stiction", noise: bool = True, seed: int = 0,
                 substeps: int = 1):
        from dd2lm_hw.calibration import Calibration
        from dd2lm_sim.daq import SimulatedDaq
        from dd2lm_sim.plant import Plant

        self.plant = Plant(model, friction=friction, integrator="rk4", substeps=substeps)
        self.daq = SimulatedDaq(self.plant, model.params, seed=seed, noise=noise)
        self.calibration = Calibration(model.params)

    def reset(self, q, v) -> None:
        self.plant.reset(np.asarray(q, float), np.asarray(v, float))

    def true_state(self) -> JointState:
        return JointState(self.plant.q, self.plant.v)   # fresh arrays each call

    def measure(self) -> JointState:
        return self.calibration.to_joint_state(self.daq.read_inputs())

    def read(self) -> tuple[JointState, JointState]:
        """(true state, measured state) now."""
        return self.true_state(), self.measure()

    def step(self, dt: float, volts) -> np.ndarray:
        self.daq.write_outputs(self.calibration.motor_to_dac(np.asarray(volts, float)))
        self.daq.advance(dt)
        return self.plant.applied_voltage     # a new array each call

    def close(self) -> None:
        self.daq.close()


@dataclass(frozen=True)
class ArmSpec:
    """Which arm a run uses and how: kind 'model' or 'daq', friction, noise, plant substeps;
    ``amplifier`` False (model arm only) drives the armatures with the command itself, no
    voltage or current limit (the ideal model of the thesis's SIMULAB simulations)."""
    kind: str = "model"
    friction: str = "viscous"
    noise: MeasurementNoise = field(default_factory=lambda: QUIET)
    substeps: int = 1
    amplifier: bool = True


def build_arm(spec: ArmSpec, model, seed: int = 0):
    """The arm of ``spec`` on the arm ``model`` (an :class:`~dd2lm_sim.arm_model.ArmModel`)."""
    if spec.kind == "model":
        return ModelArm(model, spec.friction, spec.noise, seed, spec.substeps, spec.amplifier)
    if not spec.amplifier:
        raise ValueError("arm amplifier = False: only the model arm runs without the amplifier")
    if spec.kind == "daq":
        noisy = any(x > 0 for x in (*spec.noise.q, *spec.noise.v))
        return DaqArm(model, spec.friction, noisy, seed, spec.substeps)
    raise ValueError(f"arm '{spec.kind}' is not one of {', '.join(ARMS)}")
