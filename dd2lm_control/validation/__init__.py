"""Model validation against recorded runs (§4.3): open-loop and closed-loop simulations of a
bag with the simulated plant on the arm model, their RMS error and variance accounted for per joint."""
from dd2lm_control.validation.arm_record import ArmRecord, arm_record_from_bag
from dd2lm_control.validation.runs import (Simulation, agreement, closed_loop, open_loop,
                                           validation_plant)

__all__ = ["ArmRecord", "Simulation", "agreement", "arm_record_from_bag", "closed_loop",
           "open_loop", "validate", "validation_plant"]


def validate(rec: ArmRecord, plant, mode: str = "open-loop", controller=None):
    """Simulate ``rec`` on ``plant`` (a :class:`dd2lm_sim.plant.Plant`, normally
    :func:`validation_plant`) open or closed loop; returns (Simulation, metrics dict).

    Metrics: ``position`` and ``velocity``, each with per-joint ``rms``
    (rad, rad/s) and ``vaf`` (%).
    """
    if mode == "open-loop":
        s = open_loop(rec, plant)
    elif mode == "closed-loop":
        if controller is None:
            raise ValueError("closed-loop validation needs a controller")
        s = closed_loop(rec, plant, controller)
    else:
        raise ValueError(f"mode '{mode}' is not one of open-loop, closed-loop")
    return s, {"position": agreement(rec.q, s.q), "velocity": agreement(rec.v, s.v)}
