"""``dd2lm_hw_node``: the sample clock, the DAQ and the fail-safes.

Each tick (``rate_hz``) it reads the DAQ's analogue inputs, converts them to
SI with :class:`dd2lm_hw.calibration.Calibration`, lets the
:class:`dd2lm_hw.failsafe.CommandGuard` choose the output (the latest valid
command, or 0 V), writes it to the analogue outputs and publishes
``joint_states`` stamped at sampling, then ``applied_voltage``. In real
time the tick first takes the newest ``voltage_command`` from the node's
inbox (:mod:`dd2lm.ros.inbox`; its DDS reception time counts for
the command timeout), so a command does not wake the node. The command a
tick applies was computed from an earlier state; at best from the previous
tick's (the loop has one sample period of delay, as a sampled-data loop with
a zero-order hold does).

The simulated plant moves one period under a tick's output right after
that tick has published (off the loop's critical path: the controller is
working on the sample meanwhile). Real time: a thread of its own drives
the ticks (:meth:`HwNode._run_clock`); a tick that comes late first lets
the arm move on by the lateness. Lockstep
(simulated arm only): the next sample is taken only when the command for
the last published state has arrived (or ``lockstep_wait`` of wall time
passed), and the node publishes ``/clock`` (sim time) so a run is deterministic.
As the plant does not move while the node waits, that sample is read and
serialised right after the plant's step, and goes out first when the command
comes (the output, ``applied_voltage``, ``/clock`` and the next step follow).
"""
from __future__ import annotations

import json
import math
import sys
import threading
import time
from pathlib import Path

import numpy as np

from dd2lm.ros import scheduling
from dd2lm.ros.parameters import Spec, arm_params, arm_specs, declare, on_set_validator
from dd2lm.ros.runtime import NodeExit, run, stack_node_base
from dd2lm_control import interface
from dd2lm_control.interface import format_label, parse_label, stamp_field
from dd2lm_hw.failsafe import CommandGuard

NAME = interface.HW_NODE
SETTLE = 0.5  # s between our endpoints matching and the clock starting

SPECS = [
    Spec("backend", "sim", "DAQ backend: sim (the simulated arm) or comedi (a Linux DAQ board)",
         choices=("sim", "comedi"), read_only=True),
    Spec("rate_hz", 1000.0, "sample rate of the clock", "Hz", 1.0, 10000.0, read_only=True),
    Spec("duration", 0.0, "stop after this long (sim time in lockstep); 0 runs until stopped",
         "s", 0.0, 1e6, read_only=True),
    Spec("command_timeout", 0.0, "output 0 V when no valid command arrived for this long; "
         "0 means 3 sample periods", "s", 0.0, 10.0),
    Spec("reject_above", 100.0, "commands larger than this in magnitude are rejected, never "
         "applied (smaller ones are clamped to the amplifier's ±v_max)", "V", 0.0, 1e6),
    Spec("joint_limits", False, "output 0 V while a joint is outside [joint_min, joint_max]"),
    Spec("joint_min", [-math.pi, -2.8], "lower joint angles of the range stop", "rad",
         -100.0, 100.0, length=2),
    Spec("joint_max", [math.pi, 2.8], "upper joint angles of the range stop", "rad",
         -100.0, 100.0, length=2),
    Spec("lockstep", False, "step the simulated plant only when the command for the last "
         "state has arrived, and publish /clock", read_only=True),
    Spec("lockstep_wait", 1.0, "lockstep: wall time to wait for that command before stepping "
         "without it (the fail-safe then counts the step as commandless)", "s", 0.001, 600.0),
    Spec("wait_for_subscribers", 0, "hold the clock until joint_states has this many matched "
         "subscriptions and voltage_command a publisher", "", 0, 100, read_only=True),
    Spec("wait_for_applied_subscribers", 0, "and applied_voltage this many", "", 0, 100,
         read_only=True),
    Spec("ready_file", "", "write this file when the clock starts (the launcher waits for it)",
         read_only=True),
    Spec("diagnostics_period", 1.0, "period of /diagnostics", "s", 0.01, 3600.0, read_only=True),
    Spec("initial_position", [0.0, 0.0], "sim: initial joint angles", "rad", -100.0, 100.0,
         length=2, read_only=True),
    Spec("initial_velocity", [0.0, 0.0], "sim: initial joint velocities", "rad/s", -1e3, 1e3,
         length=2, read_only=True),
    Spec("sim_seed", 0, "sim: seed of every sensor noise source", "", 0, 2**31 - 1, read_only=True),
    Spec("sim_noise", True, "sim: sensor noise and tachometer ripple on", read_only=True),
    Spec("sim_friction", "stiction", "sim: joint friction law",
         choices=("none", "viscous", "stiction"), read_only=True),
    Spec("sim_backend", "bondgraph", "sim: rigid-body model of the plant",
         choices=("bondgraph", "pinocchio"), read_only=True),
    Spec("sim_integrator", "rk4", "sim: fixed-step integrator", choices=("rk4", "euler"),
         read_only=True),
    Spec("sim_substeps", 1, "sim: integrator steps per sample period", "", 1, 1000, read_only=True),
    Spec("comedi_device", "/dev/comedi0", "comedi: device file", read_only=True),
    Spec("comedi_ai_subdevice", 0, "comedi: analogue-input subdevice", "", 0, 64, read_only=True),
    Spec("comedi_ao_subdevice", 1, "comedi: analogue-output subdevice", "", 0, 64, read_only=True),
    Spec("comedi_aref", "ground", "comedi: analogue reference", choices=("ground", "common", "diff"),
         read_only=True),
]


class TickStats:
    """Counters of the sample clock for /diagnostics (whole run and current window)."""

    def __init__(self, period_ns: int):
        self.period_ns = period_ns
        self.t0: int | None = None
        self.ticks = 0
        self.skipped = 0
        self.deadline_misses = 0
        self.window_ticks = 0
        self.window_start: int | None = None
        self.window_late_max = 0
        self._slot = -1

    def tick(self, now: int, on_time: bool) -> int:
        """Record a tick at ``now`` [ns]; returns its lateness against the ideal grid [ns]."""
        if self.t0 is None:
            self.t0 = self.window_start = now
        slot = round((now - self.t0) / self.period_ns)
        if self._slot >= 0 and slot > self._slot + 1:
            self.skipped += slot - self._slot - 1
        self._slot = max(slot, self._slot + 1)
        late = now - (self.t0 + slot * self.period_ns)
        self.ticks += 1
        self.window_ticks += 1
        self.deadline_misses += not on_time
        self.window_late_max = max(self.window_late_max, late)
        return late

    def window(self, now: int) -> tuple[float, float]:
        """(achieved rate [Hz], max lateness [µs]) since the last call."""
        span = (now - self.window_start) * 1e-9 if self.window_start is not None else 0.0
        rate = self.window_ticks / span if span > 0 else 0.0
        late = self.window_late_max * 1e-3
        self.window_ticks, self.window_start, self.window_late_max = 0, now, 0
        return rate, late


class HwNode(stack_node_base()):
    """The hardware-interface node; see the module docstring."""

    def __init__(self, argv):
        super().__init__(NAME, namespace=interface.NAMESPACE)
        from diagnostic_msgs.msg import DiagnosticArray
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray

        from dd2lm.ros import qos

        self.p = p = declare(self, SPECS + arm_specs() + scheduling.specs(), argv)
        self.params = arm_params(p, self.get_fully_qualified_name())
        self.period_ns = int(round(1e9 / p["rate_hz"]))
        self.period = self.period_ns * 1e-9
        timeout = p["command_timeout"] or 3 * self.period
        self.guard = CommandGuard(timeout, v_max=self.params.amplifier.v_max,
                                  reject_above=p["reject_above"],
                                  joint_min=p["joint_min"] if p["joint_limits"] else None,
                                  joint_max=p["joint_max"] if p["joint_limits"] else None)
        on_set_validator(self, SPECS, self._set)
        self.lockstep = p["lockstep"]
        if self.lockstep and p["backend"] != "sim":
            raise NodeExit("lockstep needs the sim backend: a real arm cannot wait for commands")
        self.daq = self._open_backend()
        from dd2lm_hw.calibration import Calibration
        self.calibration = Calibration(self.params)

        self.pub_state = self.create_publisher(JointState, interface.JOINT_STATES, qos.profile(interface.publisher_qos()))
        self.pub_applied = self.create_publisher(Float64MultiArray, interface.APPLIED_VOLTAGE, qos.profile(interface.publisher_qos()))
        self.pub_diag = self.create_publisher(DiagnosticArray, interface.DIAGNOSTICS, qos.profile(interface.diagnostics_qos()))
        self.pub_clock = self.create_publisher(Clock, interface.CLOCK, qos.profile(interface.publisher_qos())) if self.lockstep else None
        self.publish_config(p)
        command_qos = qos.profile(interface.control_qos(self.lockstep, newest_only=True))
        if self.lockstep:  # a command makes the next step: it must wake the node
            self.sub_cmd = self.create_subscription(Float64MultiArray, interface.VOLTAGE_COMMAND,
                                                    self._on_command, command_qos, raw=True)
        else:  # the newest command is taken at the tick (:mod:`dd2lm.ros.inbox`)
            self.sub_cmd = self.inbox().subscribe(Float64MultiArray, interface.VOLTAGE_COMMAND,
                                                  command_qos)
        self.stats = TickStats(self.period_ns)
        self.mode = "no_command"
        self.saturated = False
        self._now = 0                 # stamp of the last tick [ns]
        self._last_state_stamp = None  # stamp of the last published state [ns]
        self._last_msgs = ()
        self._ahead = None  # lockstep: the next sample's (state, joint_states message)
        self._clock_started = False
        self._clock_thread: threading.Thread | None = None  # real time: the sample clock
        self._clock_stop = threading.Event()
        self._waiting_since = time.monotonic()
        self._sim_t = 0
        self._plant_t: int | None = None  # real time: how far the simulated arm has moved [ns]
        self._matched_at = None
        self._answered = True  # real time: False while the start-up handshake lasts
        self._start_watch = self.create_timer(0.02, self._maybe_start, clock=self._steady())

    # --- set-up -------------------------------------------------------------------------------
    def _steady(self):
        from rclpy.clock import Clock, ClockType
        return Clock(clock_type=ClockType.STEADY_TIME)

    def _open_backend(self):
        from dd2lm_hw.backends import BackendError, ComediOptions, SimOptions, open_comedi, open_sim
        p = self.p
        try:
            if p["backend"] == "comedi":
                return open_comedi(ComediOptions(p["comedi_device"], p["comedi_ai_subdevice"],
                                                 p["comedi_ao_subdevice"], p["comedi_aref"]))
            from dd2lm_sim.arm_model import build_arm_model
            return open_sim(build_arm_model(self.params, backend=p["sim_backend"]), SimOptions(
                p["initial_position"], p["initial_velocity"], p["sim_seed"], p["sim_noise"],
                p["sim_friction"], p["sim_integrator"], p["sim_substeps"]))
        except BackendError as exc:
            raise NodeExit(f"backend {p['backend']}: {exc}") from exc

    def _set(self, name, value):
        if name == "command_timeout":
            self.guard.command_timeout = value or 3 * self.period
        elif name == "reject_above":
            self.guard.reject_above = value
        elif name in ("joint_limits", "joint_min", "joint_max"):
            p = dict(self.p, **{name: value})
            self.guard.joint_min = p["joint_min"] if p["joint_limits"] else None
            self.guard.joint_max = p["joint_max"] if p["joint_limits"] else None
        self.p[name] = value
        self.publish_config(self.p)

    def _maybe_start(self):
        p = self.p
        if (self.pub_state.get_subscription_count() < p["wait_for_subscribers"]
                or self.pub_applied.get_subscription_count() < p["wait_for_applied_subscribers"]
                or (p["wait_for_subscribers"] and self.sub_cmd.get_publisher_count() < 1)):
            return
        if p["wait_for_subscribers"] and self._matched_at is None:
            # Our own endpoints matched; give the other nodes' pairs a moment too.
            self._matched_at = time.monotonic()
        if self._matched_at is not None and time.monotonic() - self._matched_at < SETTLE:
            return
        self._start_clock()

    def _start_clock(self):
        p = self.p
        self._start_watch.cancel()
        self.destroy_timer(self._start_watch)
        self._clock_started = True
        self.republish_config_once()
        self.create_timer(p["diagnostics_period"], self._publish_diagnostics, clock=self._steady())
        if self.lockstep:
            self._publish_clock()
            self._output(0, *self._read(0))
            self._advance(self.period)
            self._ahead = self._read(self.period_ns)
            self.create_timer(0.01, self._lockstep_watch, clock=self._steady())
        else:
            # Under the launcher, the first samples are a handshake (0 V out, not
            # counted, the plant held) until a command answers one: the run
            # proper starts only once the whole loop is closed.
            self._answered = not p["wait_for_subscribers"]
            self._clock_thread = threading.Thread(target=self._run_clock, name="dd2lm_hw_clock",
                                                  daemon=True)
            self._clock_thread.start()
        if self._answered:
            self._announce()

    def _announce(self):
        p = self.p
        if p["ready_file"]:
            Path(p["ready_file"]).write_text(json.dumps({"started": time.time()}))
        self.get_logger().info(f"clock started: {p['rate_hz']:g} Hz, "
                               f"{'lockstep' if self.lockstep else 'real time'}, backend {p['backend']}")

    # --- the loop -----------------------------------------------------------------------------
    def _run_clock(self):
        """Real time: the sample clock on its own thread, at ``rate_hz`` on the node's clock.

        (An executor timer wakes two threads a tick: its timer thread, then the
        executor's.) A tick that comes more than a period late skips to the next
        grid point; the skipped slots are counted (:class:`TickStats`)."""
        from dd2lm.ros.runtime import collect_when_due

        clock, T = self.get_clock(), self.period_ns
        next_ns = clock.now().nanoseconds + T
        try:
            while not self._clock_stop.is_set() and not self.finished:
                wait = next_ns - clock.now().nanoseconds
                if wait > 0:
                    time.sleep(wait * 1e-9)
                self._tick()
                collect_when_due()  # (the collector waits for the tick, not inside it)
                next_ns += T
                late = clock.now().nanoseconds - next_ns
                if late > 0:
                    next_ns += (late // T + 1) * T
        except Exception as exc:  # a DAQ or plant failure ends the run, loudly
            self.get_logger().error(f"sample clock stopped: {exc!r}")
            self.exit_code = 1
            self.finished = True

    def _tick(self):
        for data, received in self.sub_cmd.take():
            self._on_command(data, received)
        now = self.get_clock().now().nanoseconds
        handshake = not self._answered
        if not handshake and self._plant_t is not None and now > self._plant_t:
            self._advance((now - self._plant_t) * 1e-9)  # a late tick: the arm moved on meanwhile
        self._sample(now, handshake=handshake)
        if not handshake:  # (the arm is held while the start-up handshake lasts)
            self._advance(self.period)
            self._plant_t = now + self.period_ns
        if self.p["duration"] and self.stats.t0 is not None and (now - self.stats.t0) * 1e-9 >= self.p["duration"] - 0.5 * self.period:
            self.finished = True

    def _advance(self, dt: float):
        """Let the arm move for ``dt`` [s] under the held outputs (in steps ≤ one period)."""
        n = max(1, math.ceil(dt / self.period - 1e-6))
        for _ in range(n):
            self.daq.advance(dt / n)

    def _read(self, now: int):
        """The DAQ's inputs in SI, and their ``joint_states`` message stamped ``now`` [ns]."""
        from dd2lm.ros.wire import joint_state_bytes

        state = self.calibration.to_joint_state(self.daq.read_inputs())
        return state, joint_state_bytes(now, state.q, state.v)

    def _sample(self, now: int, handshake: bool = False):
        """Real time: one tick's inputs, output and messages (the output first)."""
        self._output(now, *self._read(now), handshake=handshake)

    def _output(self, now: int, state, state_msg: bytes, handshake: bool = False,
                state_sent: bool = False):
        """Choose and write the output for the sample ``state`` taken at ``now`` [ns]; publish
        ``joint_states`` (unless ``state_sent``) and then ``applied_voltage``."""
        from dd2lm.ros.wire import volts_bytes

        decision = self.guard.decide(now * 1e-9, state.q)
        ao = self.calibration.motor_to_dac(decision.volts)
        self.daq.write_outputs(ao)
        applied = self.calibration.dac_to_motor(ao)
        on_time = (decision.state_stamp_ns is not None
                   and decision.state_stamp_ns == self._last_state_stamp)
        if not handshake:
            self.stats.tick(now, on_time or self._last_state_stamp is None)
        self.mode, self.saturated = decision.mode, decision.saturated
        label = format_label(tick_ns=now, state_stamp_ns=decision.state_stamp_ns,
                             mode="handshake" if handshake else decision.mode, start_ns=self.stats.t0)
        msgs = (volts_bytes(applied, label), state_msg)
        if not state_sent:  # first: the controller waits for it, and the observer
            self.pub_state.publish(state_msg)  # takes it when the volts come
        self.pub_applied.publish(msgs[0])
        self._last_msgs = msgs
        self._now = now
        self._last_state_stamp = now
        self._waiting_since = time.monotonic()

    def _on_command(self, data: bytes, received_ns: int | None = None):
        """A command, received at ``received_ns`` (DDS time) or now."""
        from dd2lm.ros.wire import read_volts

        parsed = read_volts(data)
        if parsed is None:
            self.guard.reject("not a std_msgs/Float64MultiArray")
            return
        label, values = parsed
        stamp = stamp_field(parse_label(label))
        if self.lockstep:
            now = self._sim_t
        else:
            now = received_ns if received_ns is not None else self.get_clock().now().nanoseconds
        self.guard.submit(values, now * 1e-9, stamp)
        if stamp != self._last_state_stamp:
            return
        if self.lockstep and self._clock_started:
            self._step()
        elif not self._answered and self.guard.stats.accepted:
            self._answered = True  # a handshake sample was answered: the run starts
            self._announce()

    def _step(self):
        """Lockstep: the next sample, read when the plant stopped, goes out at once; then
        the output for it, /clock, one period of the plant and the reading after it."""
        if self.finished:
            return
        self._sim_t += self.period_ns
        state, state_msg = self._ahead
        self.pub_state.publish(state_msg)  # (the plant has not moved since the reading)
        self._output(self._sim_t, state, state_msg, state_sent=True)
        self._publish_clock()
        self._advance(self.period)
        self._ahead = self._read(self._sim_t + self.period_ns)
        if self.p["duration"] and self._sim_t * 1e-9 >= self.p["duration"] - 0.5 * self.period:
            self.finished = True

    def _lockstep_watch(self):
        waited = time.monotonic() - self._waiting_since
        if self.guard.stats.accepted == 0 and waited > 0.1:
            # Start-up: the first state may have gone out before every reader matched.
            applied, state = self._last_msgs
            self.pub_state.publish(state)  # in the tick's order: the observer wakes for the volts
            self.pub_applied.publish(applied)
            self._waiting_since = time.monotonic()
        elif self.guard.stats.accepted and waited > self.p["lockstep_wait"]:
            self._step()

    def _publish_clock(self):
        from rosgraph_msgs.msg import Clock

        from dd2lm.ros.wire import time_msg
        self.pub_clock.publish(Clock(clock=time_msg(self._sim_t)))

    # --- reporting and shutdown ---------------------------------------------------------------
    def _publish_diagnostics(self, final: bool = False):
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

        from dd2lm.ros.wire import time_msg
        rate, late_us = self.stats.window(self._now)
        g, s = self.guard.stats, self.stats
        level = DiagnosticStatus.OK if self.mode == "command" else DiagnosticStatus.WARN
        values = {
            "rate_hz": f"{rate:.1f}", "nominal_rate_hz": f"{self.p['rate_hz']:g}",
            "ticks": s.ticks, "skipped_ticks": s.skipped, "deadline_misses": s.deadline_misses,
            "max_lateness_us": f"{late_us:.0f}", "rejected_commands": g.rejected,
            "last_rejection": g.last_rejection, "accepted_commands": g.accepted,
            "saturated_ticks": g.saturated_ticks, "timeout_ticks": g.timeout_ticks,
            "joint_limit_ticks": g.limit_ticks, "mode": self.mode, "final": final,
        }
        status = DiagnosticStatus(level=level, name=f"{NAME}: sample clock", hardware_id=self.p["backend"],
                                  message=f"output: {self.mode}",
                                  values=[KeyValue(key=k, value=str(v)) for k, v in values.items()])
        arr = DiagnosticArray(status=[status])
        arr.header.stamp = time_msg(self._now)
        self.pub_diag.publish(arr)

    def close(self):
        """0 V out, say so, close the DAQ (on shutdown, SIGINT and SIGTERM)."""
        from dd2lm.ros.wire import volts_bytes

        self._clock_stop.set()
        if self._clock_thread is not None:
            self._clock_thread.join(timeout=1.0)  # no tick after the shutdown sample

        self.guard.shutdown()
        self.daq.write_outputs(self.calibration.motor_to_dac(np.zeros(2)))
        self.mode = "shutdown"
        if self._clock_started:
            now = self._sim_t if self.lockstep else self.get_clock().now().nanoseconds
            label = format_label(tick_ns=now, state_stamp_ns=None, mode="shutdown")
            self.pub_applied.publish(volts_bytes(np.zeros(2), label))
            self._publish_diagnostics(final=True)  # (the runtime waits for the recorder's acks)
        self.daq.close()


def main() -> int:
    return run(HwNode, "dd2lm_hw_node")


if __name__ == "__main__":
    sys.exit(main())
