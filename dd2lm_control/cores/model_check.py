"""The controller's run-time cross-check of its inverse model against the other backend.

The controller runs one backend's inverse model (``bondgraph`` by default);
:class:`ModelCrossCheck` evaluates the other one (``pinocchio``: RNEA on the
URDF of the parameters) at the same sample every ``every`` samples and keeps
the torque discrepancy: max over both joints of |τ_model − τ_other| [N·m] at
the state's (θ, θ̇) and the reference's θ̈d, each with the controller's
friction law (motors left out: both share eq 6.36). The two are independent
derivations of one arm, so they agree to rounding (1e-12 N·m); a bad model
file, or parameters one backend reads and the other does not, shows as a
discrepancy, reported as ERROR above ``threshold``. The node schedules it and
publishes :meth:`report` on /diagnostics; nothing here imports ROS.
"""
from __future__ import annotations

from dataclasses import dataclass

#: the other backend of each (:data:`dd2lm_sim.arm_model.BACKENDS`)
OTHER = {"bondgraph": "pinocchio", "pinocchio": "bondgraph"}
OK, ERROR = "OK", "ERROR"


@dataclass(frozen=True)
class CheckReport:
    """/diagnostics values of the cross-check: ``level`` OK | ERROR, ``message``, ``values``."""
    level: str
    message: str
    values: dict


class ModelCrossCheck:
    """``model`` (the controller's ArmModel) against ``other`` (an ArmModel on another backend),
    every ``every`` samples (0: never), ERROR above ``threshold`` [N·m]."""

    def __init__(self, model, other, every: int, threshold: float, friction: str = "viscous"):
        if not (isinstance(every, int) and every >= 0):
            raise ValueError(f"cross_check_every = {every!r} is out of range: must be an integer >= 0 "
                             "(samples; 0 is off)")
        if not threshold > 0:
            raise ValueError(f"cross_check_threshold = {threshold!r} is out of range: must be > 0 N*m")
        self.model, self.other = model, other
        self.every, self.threshold, self.friction = every, float(threshold), friction
        self.samples = 0
        self.checks = 0
        self.last = None     # [N·m] the latest discrepancy
        self.largest = 0.0   # [N·m] the largest so far
        self.worst_at = None  # (q, v, a) of the largest

    def discrepancy(self, q, v, a) -> float:
        """max_j |τ_model,j − τ_other,j| [N·m] at (q, v, a)."""
        t1 = self.model.inverse_torque(q, v, a, self.friction)
        t2 = self.other.inverse_torque(q, v, a, self.friction)
        return float(max(abs(t1[0] - t2[0]), abs(t1[1] - t2[1])))

    def sample(self, q, v, a) -> float | None:
        """Count one sample; every ``every``-th, the discrepancy [N·m] (else None)."""
        if self.every == 0:
            return None
        self.samples += 1
        if self.samples % self.every:
            return None
        d = self.discrepancy(q, v, a)
        self.checks += 1
        self.last = d
        if d > self.largest or self.worst_at is None:
            self.largest = max(d, self.largest)
            self.worst_at = (tuple(map(float, q)), tuple(map(float, v)), tuple(map(float, a)))
        return d

    @property
    def level(self) -> str:
        return ERROR if self.largest > self.threshold else OK

    def report(self) -> CheckReport:
        """What /diagnostics says: the largest discrepancy, the threshold, the backends."""
        names = f"{self.model.backend} against {self.other.backend}"
        values = {"backends": names, "every": str(self.every), "checks": str(self.checks),
                  "largest_discrepancy_nm": f"{self.largest:.3e}", "threshold_nm": f"{self.threshold:g}",
                  "last_discrepancy_nm": "none" if self.last is None else f"{self.last:.3e}"}
        if self.every == 0:
            return CheckReport(OK, "model cross-check off", values)
        if self.level == ERROR:
            q, v, a = self.worst_at
            return CheckReport(ERROR, f"inverse models disagree: {self.largest:.3g} N*m > {self.threshold:g} "
                                      f"N*m ({names}, at q={q}, v={v}, a={a})", values)
        return CheckReport(OK, f"inverse models agree within {self.threshold:g} N*m ({names})", values)
