"""Presets of the offline experiments: the project's defaults, or what the thesis ran.

``modern`` (the default) runs every scenario as the ROS stack does: 1 kHz,
the tachometers for both velocities, the observer's gain designed on the
model it runs, no transport delay. ``thesis`` selects what the thesis ran
where its text says so (the sections are cited per field); a scenario takes
from the preset only what applies to it, and an option given explicitly
(``--rate``, ``--arm``, ``--differentiate``, ``--link``) wins over both.
docs/thesis.md lists every deviation of the defaults from the thesis.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Preset:
    """What a preset fixes; None: the scenario's own choice.

    Rates [Hz]: ``observer_rate`` of the chapter-5 tests and figure 5.11,
    ``computed_torque_rate`` of the §6.4.3 comparison, ``identification_rate``
    of §4.2.3, ``validation_rate`` of §4.3.1 and ``no_observer_rate`` of appendix C's test
    5af; ``arm``: 'model' or 'daq' for
    the experiments on the real arm; ``differentiate_link2``: link 2's velocity
    as Δθ/Δt where the thesis used it (tests 2 and 4, §6.4.3); ``link``: the
    CONIC link between targets and Sun (:mod:`.link`); ``observer_filter_hz``:
    the filter on the observer's inputs; ``observer_voltage``: 'applied' or
    'sampled' (see :mod:`.loop`); ``design_friction``: the model the observer
    gain is designed on (None: the observer's own).
    """
    name: str
    observer_rate: float | None = None
    computed_torque_rate: float | None = None
    identification_rate: float | None = None
    validation_rate: float | None = None
    no_observer_rate: float | None = None
    arm: str | None = None
    differentiate_link2: bool = False
    link: bool = False
    observer_filter_hz: float | None = None
    observer_voltage: str = "applied"
    design_friction: str | None = None


MODERN = Preset("modern")

THESIS = Preset(
    "thesis",
    observer_rate=34.0,            # §5.3.2, §5.4.1: "reduced to 34Hz using Euler integration"
    computed_torque_rate=28.0,     # §6.4.3: "constrained by the speed of ethernet ... to 28Hz"
    identification_rate=100.0,     # §4.2.4: "For each test, sampled at 100Hz"
    validation_rate=100.0,         # §4.3.1: "five seconds at a sample rate of 100Hz"
    no_observer_rate=108.0,        # appendix C.3.1: "increased to 108Hz by not implementing the observer"
    arm="daq",                     # chapters 4-6 ran on the arm: quantised, noisy instruments
    differentiate_link2=True,      # §5.4.2 test 2/4, §6.4.3: "derivative of the second motor position"
    link=True,                     # §5.4.1, §6.4.3: observer and computed torque on the Sun, ethernet
    observer_filter_hz=15.0,       # §5.4.1: observer inputs through 15 Hz Butterworth filters
    observer_voltage="sampled",    # appendix D: u1 := stats1.v, the voltage measured at the sample
    design_friction="none",        # appendix E: getgains.m linearises the frictionless otwolm.m
)

PRESETS = {p.name: p for p in (MODERN, THESIS)}


def preset(name: str) -> Preset:
    """The preset called ``name`` (one of :data:`PRESETS`)."""
    try:
        return PRESETS[name]
    except KeyError:
        raise ValueError(f"preset = {name!r}: choose one of {', '.join(PRESETS)}") from None
