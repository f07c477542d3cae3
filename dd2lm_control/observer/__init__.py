"""The nonlinear bond-graph observer of chapter 5, in one place.

- :mod:`.form`: the observer form generated from the bond-graph file (E(x)·ẋ = f(x, u) + l);
- :mod:`.estimator`: the observer itself (pole placement of T, one step per sample);
- :mod:`.appendix_b`: the thesis's appendix-B equations by hand, the tests' cross-check.
"""
from dd2lm_control.observer.form import FRICTIONS
from dd2lm_control.observer.estimator import (
                                              ALIASES,
                                              DEFAULT_OUTPUTS,
                                              DEFAULT_POLES,
                                              FORMS,
                                              INTEGRATORS,
                                              Observer,
                                              ObserverGain,
                                              design_gain,
                                              observer_form,
                                              parse_outputs,
                                              parse_poles,
)

__all__ = ["ALIASES", "DEFAULT_OUTPUTS", "DEFAULT_POLES", "FORMS", "FRICTIONS", "INTEGRATORS", "Observer",
           "ObserverGain", "design_gain", "observer_form", "parse_outputs", "parse_poles"]
