"""CPU scheduling of a node's process: real-time priority or nice value, for every thread.

The 1 kHz loop's critical path is the hardware node's tick → the controller
→ the hardware node (the observer's estimate and the reference are published
a tick ahead). On a machine with fewer cores than nodes, a state sample that
wakes four processes at once waits behind whichever the kernel picks first;
giving the two ends of the loop and then the observer, whose estimate is
due a tick later, ``SCHED_FIFO`` priority (``rt_priority``) and the
recorder a positive ``nice`` lets the command come back within the period
(``bench.stack_rate``). Every thread of the process gets the policy:
the DDS receive threads deliver the samples, and threads started later (the
executor's) inherit it from the main thread.

Raising priority needs CAP_SYS_NICE (root, or ``rtprio``/``nice`` limits in
/etc/security/limits.conf); without it the node logs a warning and runs at
normal priority, so the stack still works, only with more jitter.
"""
from __future__ import annotations

import os
from dataclasses import dataclass

from dd2lm_sim.schema import integer


@dataclass(frozen=True, kw_only=True)
class Scheduling:
    """Every node's scheduling parameters (applied by :func:`apply`)."""
    rt_priority: int = integer("SCHED_FIFO priority of every thread of this node's process; "
                               "0 keeps the normal scheduler", "", 0, 99, default=0)
    nice: int = integer("nice value of every thread of this node's process (normal scheduler "
                        "only; positive yields the CPU to the control loop)", "", -20, 19, default=0)


def _each_thread(set_one) -> None:
    """``set_one(tid)`` for every thread of this process (one that has just exited is skipped)."""
    for tid in os.listdir("/proc/self/task"):
        try:
            set_one(int(tid))
        except ProcessLookupError:
            continue


def apply(values: Scheduling, log_warning=print) -> str:
    """Apply ``rt_priority`` / ``nice`` of ``values``; returns what is in force, e.g. 'fifo 60'."""
    prio, nice = values.rt_priority, values.nice
    try:
        if prio:
            _each_thread(lambda tid: os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(prio)))
            return f"fifo {prio}"
        if nice:
            _each_thread(lambda tid: os.setpriority(os.PRIO_PROCESS, tid, nice))
            return f"nice {nice}"
    except OSError as exc:  # PermissionError without CAP_SYS_NICE
        log_warning(f"scheduling rt_priority={prio} nice={nice} not applied ({exc}); running at "
                    "normal priority. Needs CAP_SYS_NICE or rtprio/nice limits "
                    "(/etc/security/limits.conf).")
    return "normal"


def strongest(values: list[Scheduling]) -> Scheduling:
    """The scheduling of a process that runs several nodes (a composed stack): the highest
    ``rt_priority`` among them, else (none real-time) the lowest ``nice``."""
    return max(values, key=lambda v: (v.rt_priority, -v.nice))
