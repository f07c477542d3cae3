"""The distributed system of §3.5, §5.4.1 and §6.4.3: the CONIC link between targets and Sun.

The link (:mod:`dd2lm_control.experiments.link`) is built from the thesis's
own figures: 1/400 s per value, 8 values a sample, the computation each
module's rate leaves. The row that matters is its prediction for both
modules together; ``dd2lm thesis`` shows beside it the ROS 2 stack running
both at 1 kHz (from a lockstep run's summary).
"""
from __future__ import annotations

from dd2lm_control.thesis.rows import Tolerance, row
from dd2lm_control.thesis.tasks import task

CH = "distributed"
STACK_ROW = "s6.4.3-observer-and-ct"


@task(CH, ["thesis-preset-rates"], cost=0.2)
def rates(ctx):
    """The sample rates the thesis preset runs each chapter at, against the text."""
    from dd2lm_control.experiments.presets import THESIS as T

    yield row("thesis-preset-rates", CH, "§4.2.4, §4.3.1, §5.3.2, §6.4.3, app. C.3.1", "sample rates of "
              "the thesis preset: identification, validation, observer, computed torque, no observer",
              [100.0, 100.0, 34.0, 28.0, 108.0], [T.identification_rate, T.validation_rate,
                                                  T.observer_rate, T.computed_torque_rate,
                                                  T.no_observer_rate],
              Tolerance("equal"), unit="Hz", reason="the preset is not the thesis's")


@task(CH, ["s5.4.1-link-limit", STACK_ROW], cost=0.5)
def link(ctx):
    """The link's rate limit from the exchange alone, and with both modules on the Sun."""
    from dd2lm_control.experiments.link import ModuleLink, conic_link

    exchange = ModuleLink(("exchange",), compute=0.0)
    yield row("s5.4.1-link-limit", CH, "§5.4.1", "sample-rate limit of passing 8 values at 1/400 s "
              "each ('limits the maximum sample rate to approximately 50Hz')", 50.0, exchange.max_rate,
              Tolerance("rel", 0.01), unit="Hz", reason="the link model's exchange time differs")
    both = conic_link(["observer", "computed_torque"])
    try:
        both.check_rate(28.0)
        refusal = "accepted"
    except ValueError as exc:
        refusal = str(exc)
    yield row(STACK_ROW, CH, "§6.4.3", "fastest sample rate of the CONIC link with the observer and "
              "computed torque both on the Sun, against the 28 Hz computed torque ran at ('it was not "
              "possible to run the model-based observer alongside')", 28.0, both.max_rate,
              Tolerance("at_most", why="below 28 Hz: they do not fit"), unit="Hz",
              reason="the link model lets both run at 28 Hz",
              note=f"a 28 Hz run with both: {refusal}")
