"""DAQ backends of the hardware node: the simulated arm or a Comedi board.

A backend is an object with the DAQ protocol below; the hardware node
converts between its volts and SI with :class:`dd2lm_hw.calibration.Calibration`
and never knows which one it drives.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, Sequence


class Daq(Protocol):
    """Analogue I/O in volts, as a DAQ driver gives it, one channel set per joint."""
    input_channels: Sequence[str]    # pot1, tach1, ..., potn, tachn, vmon1, ..., vmonn
    output_channels: Sequence[str]   # ao1, ..., aon (amplifier inputs)

    def read_inputs(self) -> Sequence[float]: ...
    def read_monitor(self) -> Sequence[float]: ...  # vmon1..vmonn again, after a write
    def write_outputs(self, volts: Sequence[float]) -> None: ...
    def advance(self, dt: float) -> None: ...
    def close(self) -> None: ...


#: name -> what the backend drives (the hardware node's ``backend`` choices)
BACKENDS = {
    "sim": "the simulated arm (dd2lm_sim) behind its simulated DAQ",
    "comedi": "a Linux DAQ board through libcomedi",
}


class BackendError(RuntimeError):
    """The chosen backend cannot be opened."""


@dataclass(frozen=True)
class SimOptions:
    """The simulated arm: initial state [rad, rad/s] (one value per joint; None: zeros),
    noise seed, friction law (one or one per joint), integrator."""
    q0: Sequence[float] | None = None
    v0: Sequence[float] | None = None
    seed: int = 0
    noise: bool = True
    friction: str = "stiction"
    integrator: str = "rk4"
    substeps: int = 1


@dataclass(frozen=True)
class ComediOptions:
    """A Comedi board for an arm of ``joints`` joints: device file, subdevices, analogue
    reference, the board channel of each input (pot1, tach1, ..., vmonn) and output (ao1..aon;
    empty: consecutive from 0), and each input's and the outputs' range ±[V]
    (:func:`dd2lm_hw.calibration.input_ranges`, ``daq.dac_range``)."""
    device: str = "/dev/comedi0"
    ai_subdevice: int = 0
    ao_subdevice: int = 1
    aref: str = "ground"
    ai_ranges: Sequence[float] = (10.0, 10.0, 2.5, 2.5, 10.0, 2.5)
    ao_range: float = 10.0
    joints: int = 2
    ai_channels: Sequence[int] = ()
    ao_channels: Sequence[int] = ()


def open_sim(model, options: SimOptions) -> Daq:
    """The simulated arm (``dd2lm_sim``) on ``model`` (an :class:`~dd2lm_sim.arm_model.ArmModel`)
    behind its simulated DAQ, one channel set per joint of the model."""
    from dd2lm_sim.daq import SimulatedDaq
    from dd2lm_sim.plant import Plant

    plant = Plant(model, friction=options.friction, integrator=options.integrator,
                  substeps=options.substeps)
    plant.reset(None if options.q0 is None else list(options.q0),
                None if options.v0 is None else list(options.v0))
    return SimulatedDaq(plant, model.params, seed=options.seed, noise=options.noise)


def open_comedi(options: ComediOptions) -> Daq:
    """A Comedi board; raises :class:`BackendError` with the reason if it is not there."""
    from dd2lm_hw.comedi import ComediDaq, ComediError

    try:
        return ComediDaq(options.device, options.ai_subdevice, options.ao_subdevice,
                         ai_channels=options.ai_channels or None, ao_channels=options.ao_channels or None,
                         ai_ranges=options.ai_ranges, ao_range=options.ao_range, aref=options.aref,
                         joints=options.joints)
    except ComediError as exc:
        raise BackendError(str(exc)) from exc
