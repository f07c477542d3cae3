"""The link between the modules of the thesis's distributed controller (§3.5, §5.4.1, §6.4.3).

The observer and the computed-torque controller ran in CONIC on a Sun3 that
exchanged values with the two MC68020 targets over ethernet, one value at a
time: "The average time for the passing of a piece of data from targets to
the Sun, and vice versa, is approximately 1/400 second. As 8 parameters are
passed in each time step, this limits the maximum sample rate to
approximately 50Hz. Computation time further reduces this to 34Hz" (§5.4.1);
computed torque on the Sun ran at "approximately 28Hz" (§6.4.3), "it was not
possible to run the model-based observer alongside".

A :class:`ModuleLink` is that exchange: per sample, ``up`` values go to the
Sun (θ, ω and the motor voltage of each link: the StatType of appendix D),
the Sun's modules compute, ``down`` values come back (the observed
velocities, or the voltages). Its ``max_rate`` is the fastest sample rate
the exchange allows and its ``delay`` the time from a sample to the command
it produces reaching the amplifier (the offline loop holds the previous
command that long). Each module's computation time is what the thesis's
rates leave after the exchange: 1/34 − 8/400 s for the observer, 1/28 −
8/400 s for computed torque.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

#: Time to pass one value between a target and the Sun [s] (§5.4.1).
VALUE_TIME_S = 1.0 / 400.0
#: Values per sample: θ, ω, v of each link up (appendix D's StatType), two values down.
VALUES_UP, VALUES_DOWN = 6, 2
#: The sample rates the thesis reached with each module on the Sun [Hz].
THESIS_RATES_HZ = {"observer": 34.0, "computed_torque": 28.0}
#: Computation time of each Sun module [s]: its rate's period less the exchange.
COMPUTE_S = {name: 1.0 / rate - (VALUES_UP + VALUES_DOWN) * VALUE_TIME_S
             for name, rate in THESIS_RATES_HZ.items()}
MODULES = tuple(COMPUTE_S)


@dataclass(frozen=True)
class ModuleLink:
    """One sample's exchange between the targets and the Sun's ``modules``.

    ``value_time`` [s] per value, ``up``/``down`` values per sample,
    ``compute`` [s] the Sun's computation per sample.
    """
    modules: tuple[str, ...]
    compute: float
    up: int = VALUES_UP
    down: int = VALUES_DOWN
    value_time: float = VALUE_TIME_S

    def __post_init__(self):
        for name in ("compute", "value_time"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"link {name} = {value!r} must be a finite time >= 0 s")
        if self.up < 0 or self.down < 0 or self.up + self.down == 0:
            raise ValueError(f"link values up = {self.up}, down = {self.down} must be >= 0, "
                             "not both 0")

    @property
    def period(self) -> float:
        """Time one sample's exchange and computation take [s]."""
        return (self.up + self.down) * self.value_time + self.compute

    @property
    def max_rate(self) -> float:
        """The fastest sample rate the link allows [Hz]."""
        return 1.0 / self.period

    @property
    def delay(self) -> float:
        """From a sample to its command at the amplifier [s]: values up, compute, values down."""
        return self.period

    def check_rate(self, rate: float) -> None:
        """Refuse a sample rate [Hz] the link cannot carry, naming the budget."""
        if rate > self.max_rate * (1.0 + 1e-9):
            raise ValueError(
                f"rate = {rate:g} Hz does not fit the CONIC link of {' + '.join(self.modules)}: "
                f"{self.up + self.down} values x {self.value_time * 1e3:g} ms + "
                f"{self.compute * 1e3:.1f} ms computation = {self.period * 1e3:.1f} ms a sample, "
                f"at most {self.max_rate:.1f} Hz")


def conic_link(modules) -> ModuleLink:
    """The link of the thesis's CONIC system with ``modules`` (names in :data:`MODULES`) on the Sun."""
    names = tuple(dict.fromkeys(modules))
    unknown = [m for m in names if m not in COMPUTE_S]
    if not names or unknown:
        raise ValueError(f"link modules {list(names)}: each must be one of {', '.join(MODULES)}")
    return ModuleLink(names, sum(COMPUTE_S[m] for m in names))
