"""The nonlinear bond-graph observer of chapter 5, in one place.

- :mod:`.form`: the observer form generated from the bond-graph file (E(x)·ẋ = f(x, u) + l);
- :mod:`.estimator`: the observer itself (pole placement of T, one step per sample);
- :mod:`.appendix_b`: the thesis's appendix-B equations by hand, the tests' cross-check.
"""
from dd2lm_control.observer.form import FRICTIONS
from dd2lm_control.observer.estimator import (
                                              DEFAULT_OUTPUTS,
                                              DEFAULT_POLES,
                                              FORMS,
                                              INTEGRATORS,
                                              Observer,
                                              ObserverGain,
                                              default_outputs,
                                              design_gain,
                                              measured_output,
                                              observer_form,
                                              parse_outputs,
                                              parse_poles,
)

__all__ = ["DEFAULT_OUTPUTS", "DEFAULT_POLES", "FORMS", "FRICTIONS", "INTEGRATORS", "Observer",
           "ObserverGain", "default_outputs", "design_gain", "measured_output", "observer_form",
           "parse_outputs", "parse_poles"]
