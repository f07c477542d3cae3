"""The stack nodes' timing and matching logic, without ROS.

Each node decodes its messages (``dd2lm.ros.wire``), hands the decoded
values — stamps [ns], numpy arrays, :class:`dd2lm_sim.signals.JointState` /
``Reference`` — to its core and publishes what the core returns:

- :mod:`.slots`: the controller's pairing of states, references and estimates by sample slot;
- :mod:`.feedback`: the controller's feedback velocity (observed, measured, differentiated);
- :mod:`.observer_steps`: the observer's step schedule (pairing, bridging, output stamps);
- :mod:`.reference_schedule`: the trajectory node's schedule of references ahead of time.

The hardware node's core is :mod:`dd2lm_hw.sample_clock` (with
:class:`dd2lm_hw.failsafe.CommandGuard`). Cores that need time take a clock.
"""


class _Repeat:
    """A sample came again (a lockstep start-up repeats its first one): answer it again with
    what was last published for it."""

    def __repr__(self) -> str:
        return "REPEAT"


REPEAT = _Repeat()
