"""Model validation against recorded runs (§4.3): open-loop and closed-loop simulations of a
bag with the simulated plant on the arm model, their RMS error and variance accounted for per joint.

The bag reader (:mod:`.arm_record`, rosbags) is imported on first use, so the command line
reads :func:`validate`'s and :func:`validation_plant`'s defaults without it."""
import importlib

from dd2lm_control.validation.runs import (Simulation, agreement, closed_loop, open_loop, validate,
                                           validation_plant)

__all__ = ["ArmRecord", "Simulation", "agreement", "arm_record_from_bag", "closed_loop",
           "open_loop", "validate", "validation_plant"]
_LAZY = {"ArmRecord": "arm_record", "arm_record_from_bag": "arm_record"}


def __getattr__(name):
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    globals()[name] = value
    return value
