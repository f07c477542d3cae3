"""``dd2lm_hw_node``: the sample clock, the DAQ and the fail-safes.

Decode -> core -> publish: :class:`dd2lm_hw.sample_clock.SampleClock`
reads the DAQ's inputs each tick (``rate_hz``), converts them to SI, lets
the :class:`dd2lm_hw.failsafe.CommandGuard` choose the output (the latest
valid command, or 0 V) and writes it; the node publishes ``joint_states``
stamped at sampling, then ``applied_voltage`` — the armature voltage the
amplifiers apply from the tick on, their limits included: the monitor
channels vmon1/2 read right after the output was written, calibrated
(:mod:`dd2lm_control.interface` labels) — and ``/diagnostics`` (with a
warning, also in the log, when the commands answer states at another period
than the node's own: a controller at another ``rate_hz``). The core decides
the start-up handshake (real time), the lockstep steps and the end of the run.

Real time: a thread of its own drives the ticks (:meth:`HwNode._run_clock`);
each tick first takes the newest ``voltage_command`` from the node's inbox
(:mod:`dd2lm.ros.inbox`; its DDS reception time counts for the command
timeout), so a command does not wake the node, and the simulated arm moves
one period after the tick has published (off the loop's critical path: the
controller is working on the sample meanwhile). Lockstep (simulated arm
only): a command that answers the last published state wakes the node and
makes the next step; the node publishes ``/clock`` (sim time) so a run is
deterministic; with ``pause_at`` the clock holds at that sim time until the
parameter is set again, so a parameter changed meanwhile (on any node)
applies between two known steps. As the arm does not move while the node
waits, the next sample is read and serialised right after the arm's step, and goes out first
when the command comes (the output, ``applied_voltage``, ``/clock`` and the
next step follow).

A managed (lifecycle) node: unconfigured it has nothing open and outputs
nothing; ``configure`` opens the DAQ backend (builds the simulated arm or
opens the board), checks the calibration, writes 0 V, publishes the URDF on
``robot_description`` and starts the clock (once its readers matched, with
the launcher's settings): inactive, it publishes joint states and outputs
0 V whatever commands come; ``activate`` applies them (the guard's watchdog
and clamps as always); ``deactivate`` gives 0 V from the next tick;
``cleanup`` and ``shutdown`` stop the clock, write 0 V and close the
backend. An error in a transition callback, or a DAQ error while running,
puts 0 V out and goes through error processing (a DAQ error ends the node:
finalized, exit status 1). With ``autostart`` the node configures and
activates itself; otherwise a lifecycle manager does (the stack launcher's
:mod:`dd2lm.stack.lifecycle`, ``launch/dd2lm.launch.py``, ``ros2 lifecycle set``).
"""
from __future__ import annotations

import json
import math
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dd2lm.ros.parameters import Lockstep, ModelFile, SampleRate, arm_group, declare, on_set
from dd2lm.ros.runtime import NodeExit, lifecycle_node_base, run
from dd2lm.ros.scheduling import Scheduling
from dd2lm.ros.trace import StageTrace
from dd2lm.ros.wire import JointWire, clock_bytes
from dd2lm_control import interface
from dd2lm_control.cores.input_period import PeriodWatch
from dd2lm_control.interface import format_label, parse_label, stamp_field
from dd2lm_hw.backends import BACKENDS
from dd2lm_hw.comedi import AREF
from dd2lm_hw.failsafe import CommandGuard
from dd2lm_hw.sample_clock import ANSWERED, PAUSED, REPUBLISH, STEP, SampleClock, next_tick
from dd2lm_sim.arm_model import BACKENDS as MODEL_BACKENDS
from dd2lm_sim.friction import FRICTION_MODELS
from dd2lm_sim.integrators import FIXED_STEP
from dd2lm_sim.params import Params
from dd2lm_sim.schema import choice, flag, integer, integers, number, numbers, text

NAME = interface.HW_NODE
SETTLE = 0.5  # s between our endpoints matching and the clock starting
FAULT_WATCH = 0.05  # s: real time, how often the executor looks for a fault of the clock thread


@dataclass(frozen=True, kw_only=True)
class HwParameters(Scheduling, SampleRate, Lockstep, ModelFile):
    backend: str = choice("DAQ backend: sim (the simulated arm) or comedi (a Linux DAQ board)",
                          BACKENDS, default="sim")
    duration: float = number("stop after this long (sim time in lockstep); 0 runs until stopped",
                             "s", 0.0, 1e6, default=0.0)
    command_timeout: float = number("output 0 V when no valid command arrived for this long; 0 means "
                                    "3 sample periods", "s", 0.0, 10.0, default=0.0, read_only=False)
    reject_above: float = number("commands larger than this in magnitude are rejected, never applied "
                                 "(smaller ones are clamped to the amplifier's ±v_max)", "V", 0.0, 1e6,
                                 default=100.0, read_only=False)
    joint_limits: bool = flag("output 0 V while a joint is outside [joint_min, joint_max]",
                              default=False, read_only=False)
    joint_min: tuple = numbers("lower joint angles of the range stop, one per joint (the default "
                               "is the DD2lm's)", "rad", -100.0, 100.0, default=(-math.pi, -2.8),
                               read_only=False)
    joint_max: tuple = numbers("upper joint angles of the range stop, one per joint", "rad", -100.0,
                               100.0, default=(math.pi, 2.8), read_only=False)
    lockstep_wait: float = number("lockstep: wall time to wait for that command before stepping "
                                  "without it (the fail-safe then counts the step as commandless)",
                                  "s", 0.001, 600.0, default=1.0, read_only=False)
    pause_at: float = number("lockstep: hold the clock once sim time reaches this (the sample there is "
                             "published and answered, the next step waits) until it is set to 0 or "
                             "later; parameters changed meanwhile apply between two known steps. "
                             "0 never pauses", "s", 0.0, 1e6, default=0.0, read_only=False)
    wait_for_subscribers: int = integer("hold the clock until joint_states has this many matched "
                                        "subscriptions and voltage_command a publisher", "", 0, 100,
                                        default=0)
    wait_for_applied_subscribers: int = integer("and applied_voltage this many", "", 0, 100, default=0)
    ready_file: str = text("write this file when the clock starts (the launcher waits for it)",
                           default="")
    diagnostics_period: float = number("period of /diagnostics", "s", 0.01, 3600.0, default=1.0)
    initial_position: tuple = numbers("sim: initial joint angles, one per joint of the model "
                                      "(empty: all 0)", "rad", -100.0, 100.0, default=())
    initial_velocity: tuple = numbers("sim: initial joint velocities, one per joint (empty: all 0)",
                                      "rad/s", -1e3, 1e3, default=())
    sim_seed: int = integer("sim: seed of every sensor noise source", "", 0, 2**31 - 1, default=0)
    sim_noise: bool = flag("sim: sensor noise and tachometer ripple on", default=True)
    sim_friction: str = choice("sim: joint friction law", FRICTION_MODELS, default="stiction")
    sim_backend: str = choice("sim: rigid-body model of the plant", MODEL_BACKENDS, default="bondgraph")
    sim_integrator: str = choice("sim: fixed-step integrator", FIXED_STEP, default="rk4")
    sim_substeps: int = integer("sim: integrator steps per sample period", "", 1, 1000, default=1)
    comedi_device: str = text("comedi: device file", default="/dev/comedi0")
    comedi_ai_subdevice: int = integer("comedi: analogue-input subdevice", "", 0, 64, default=0)
    comedi_ao_subdevice: int = integer("comedi: analogue-output subdevice", "", 0, 64, default=1)
    comedi_aref: str = choice("comedi: analogue reference", AREF, default="ground")
    comedi_ai_channels: tuple = integers("comedi: the board's analogue-input channel of each input, "
                                         "in the order pot1, tach1, ..., potn, tachn, vmon1, ..., "
                                         "vmonn (3 per joint; empty: 0, 1, 2, ...)", "", 0, 1023,
                                         default=())
    comedi_ao_channels: tuple = integers("comedi: the board's analogue-output channel of each "
                                         "amplifier input ao1..aon (one per joint; empty: 0, 1, ...)",
                                         "", 0, 1023, default=())
    autostart: bool = flag("configure and activate at start-up; without it the node waits "
                           "unconfigured for a lifecycle manager", default=False)
    arm: Params = arm_group()


def arm_model(p: HwParameters):
    """The arm of ``model_file`` with the node's parameters (on ``sim_backend``): its joints size
    the messages; the simulated backend runs it."""
    from dd2lm_sim.arm_model import build_arm_model

    try:
        return build_arm_model(p.arm, backend=p.sim_backend, model_file=p.model_path)
    except ValueError as exc:
        raise NodeExit(f"model_file {p.model_file or '(the DD2lm)'}: {exc}") from exc


def robot_description(p: HwParameters, model) -> str | None:
    """The URDF on ``robot_description``: the DD2lm's from its parameters, an imported arm's the
    URDF its model file was made from (None: a model without one; the bag then has no /tf)."""
    if p.model_path is None:
        from dd2lm_sim.rigid_body import urdf
        return urdf(p.arm)
    from dd2lm_sim.bondgraph.model import source_urdf
    return source_urdf(p.model_path)


def open_backend(p: HwParameters, model):
    """The DAQ the node drives: the simulated arm (``model``) or a comedi board."""
    from dd2lm_hw.backends import BackendError, ComediOptions, SimOptions, open_comedi, open_sim

    try:
        if p.backend == "comedi":
            from dd2lm_hw.calibration import input_ranges
            return open_comedi(ComediOptions(p.comedi_device, p.comedi_ai_subdevice,
                                             p.comedi_ao_subdevice, p.comedi_aref,
                                             ai_ranges=input_ranges(p.arm), ao_range=p.arm.daq.dac_range,
                                             joints=p.arm.n_joints, ai_channels=p.comedi_ai_channels,
                                             ao_channels=p.comedi_ao_channels))
        return open_sim(model, SimOptions(
            p.initial_position or None, p.initial_velocity or None, p.sim_seed, p.sim_noise,
            p.sim_friction, p.sim_integrator, p.sim_substeps))
    except BackendError as exc:
        raise NodeExit(f"backend {p.backend}: {exc}") from exc


def command_timeout(p: HwParameters) -> float:
    """The guard's command timeout [s]: the parameter, or 3 sample periods for 0."""
    return p.command_timeout or 3 * int(round(1e9 / p.rate_hz)) * 1e-9


def joint_range(p: HwParameters) -> tuple:
    """The guard's (joint_min, joint_max) [rad], (None, None) without the range stop."""
    return (p.joint_min, p.joint_max) if p.joint_limits else (None, None)


def _transition(callback):
    """A lifecycle callback that logs and returns ERROR on an exception (then on_error runs)."""
    from rclpy.lifecycle import TransitionCallbackReturn

    def wrapped(self, state):
        try:
            return callback(self, state)
        except Exception as exc:  # noqa: BLE001 (reported, then the error-processing path)
            self._error = f"{callback.__name__}: {exc!r}"
            self.get_logger().error(self._error)
            return TransitionCallbackReturn.ERROR
    wrapped.__name__ = callback.__name__
    return wrapped


class HwNode(lifecycle_node_base()):
    """The hardware-interface node; see the module docstring."""
    PARAMETERS = HwParameters

    def __init__(self, argv):
        super().__init__(NAME, namespace=interface.NAMESPACE)
        self.params = p = declare(self, self.PARAMETERS, argv)
        self.trace = StageTrace(NAME)  # (off unless DD2LM_TRACE_DIR is set)
        on_set(self, self._set)
        self.lockstep = p.lockstep
        if self.lockstep and p.backend != "sim":
            raise NodeExit("lockstep needs the sim backend: a real arm cannot wait for commands")
        if p.pause_at and not self.lockstep:
            raise NodeExit(f"pause_at = {p.pause_at:g} s: only a lockstep run can pause its clock")
        self.model = arm_model(p)
        self.wire = JointWire(self.model.joint_names)
        for key in ("initial_position", "initial_velocity") + (
                ("joint_min", "joint_max") if p.joint_limits else ()):
            if getattr(p, key) and len(getattr(p, key)) != self.model.n_joints:
                raise NodeExit(f"{key} = {list(getattr(p, key))}: {len(getattr(p, key))} values for "
                               f"the {self.model.n_joints} joints of the model")
        self.clock: SampleClock | None = None  # configured: the core, over the open DAQ
        self.pub_state = self.pub_applied = self.pub_diag = self.pub_clock = self.pub_description = None
        self.sub_cmd = None
        self._timers = []
        self._error = ""  # the last transition error or DAQ fault, reported on /diagnostics
        self._fault: BaseException | None = None  # a DAQ error while running
        if p.autostart:
            from rclpy.lifecycle import TransitionCallbackReturn as R
            if self.trigger_configure() != R.SUCCESS:
                raise NodeExit(f"autostart: configure failed: {self._error}")
            if self.trigger_activate() != R.SUCCESS:
                raise NodeExit(f"autostart: activate failed: {self._error}")

    # --- lifecycle ----------------------------------------------------------------------------
    @_transition
    def on_configure(self, state):
        """Open the backend, check the calibration, 0 V out, publishers, the clock's gate."""
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.lifecycle import TransitionCallbackReturn
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray, String

        from dd2lm.ros import qos
        from dd2lm_hw.calibration import check_daq

        p = self.params
        try:
            daq = open_backend(p, self.model)
        except NodeExit as exc:  # the backend is not there: configure fails, nothing is open
            self._error = str(exc)
            self.get_logger().error(f"configure failed: {exc}")
            return TransitionCallbackReturn.FAILURE
        joint_min, joint_max = joint_range(p)
        guard = CommandGuard(command_timeout(p), v_max=p.arm.amplifier.v_max,
                             reject_above=p.reject_above, joint_min=joint_min, joint_max=joint_max,
                             n_joints=self.model.n_joints)
        try:
            calibration = check_daq(p.arm, daq)
            self.clock = SampleClock(daq, calibration, guard, p.rate_hz, lockstep=p.lockstep,
                                     duration=p.duration, lockstep_wait=p.lockstep_wait,
                                     pause_at=p.pause_at, clock=lambda: self.get_clock().now().nanoseconds)
            self.clock.deactivate()
            # the states the commands answer: at another period than ours, the controller
            # runs at another rate_hz
            self.periods = PeriodWatch(self.clock.period_ns, (interface.VOLTAGE_COMMAND,))
            daq.write_outputs(calibration.motor_to_dac(np.zeros(self.model.n_joints)))
        except Exception:
            daq.close()
            self.clock = None
            raise
        profile = qos.profile(interface.publisher_qos())
        self.pub_state = self.create_publisher(JointState, interface.JOINT_STATES, profile)
        self.pub_applied = self.create_publisher(Float64MultiArray, interface.APPLIED_VOLTAGE, profile)
        self.pub_diag = self.create_publisher(DiagnosticArray, interface.DIAGNOSTICS, qos.profile(interface.diagnostics_qos()))
        self.pub_clock = self.create_publisher(Clock, interface.CLOCK, profile) if self.lockstep else None
        self.pub_description = self.create_publisher(String, interface.ROBOT_DESCRIPTION,
                                                     qos.profile(interface.description_qos()))
        description = robot_description(p, self.model)
        if description is not None:
            self.pub_description.publish(String(data=description))
        self.publish_config()
        command_qos = qos.profile(interface.control_qos(self.lockstep, newest_only=True))
        if self.lockstep:  # a command makes the next step: it must wake the node
            self.sub_cmd = self.create_subscription(Float64MultiArray, interface.VOLTAGE_COMMAND,
                                                    self._on_command, command_qos, raw=True)
        else:  # the newest command is taken at the tick (:mod:`dd2lm.ros.inbox`)
            self.sub_cmd = self.inbox().subscribe(Float64MultiArray, interface.VOLTAGE_COMMAND,
                                                  command_qos)
        self._last_msgs = ()  # (applied_voltage, joint_states) messages of the last tick
        self._ahead_msg = None  # lockstep: the joint_states message of the sample read ahead
        self._clock_thread: threading.Thread | None = None  # real time: the sample clock
        self._clock_stop = threading.Event()
        self._matched_at = None
        self._announced = False
        self._start_watch = self._timer(0.02, self._maybe_start)
        return TransitionCallbackReturn.SUCCESS

    @_transition
    def on_activate(self, state):
        from rclpy.lifecycle import TransitionCallbackReturn

        sample = self.clock.activate()
        if sample is not None:  # lockstep: the first sample, now for the run
            self._publish(sample)
        self._maybe_announce()
        return TransitionCallbackReturn.SUCCESS

    @_transition
    def on_deactivate(self, state):
        from rclpy.lifecycle import TransitionCallbackReturn

        self.clock.deactivate()
        if self._fault is not None:  # a DAQ error: on to error processing
            return TransitionCallbackReturn.ERROR
        return TransitionCallbackReturn.SUCCESS

    @_transition
    def on_cleanup(self, state):
        from rclpy.lifecycle import TransitionCallbackReturn

        self._release()
        self._unconfigure()
        return TransitionCallbackReturn.SUCCESS

    @_transition
    def on_shutdown(self, state):
        from rclpy.lifecycle import TransitionCallbackReturn

        self._release()  # (the publishers stay: the runtime waits for their last samples' acks)
        self.finished = True  # finalized: the process ends
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state):
        """0 V out, the error on /diagnostics, the backend closed; unconfigured again after a
        callback's error, finalized (the node ends, exit status 1) after a DAQ error."""
        from rclpy.lifecycle import TransitionCallbackReturn

        fault = self._fault is not None
        try:
            self._release(error=self._error or "error")
            if not fault:
                self._unconfigure()
        except Exception as exc:  # noqa: BLE001 (nothing more to close)
            self.get_logger().error(f"on_error: {exc!r}")
        if fault:
            self.exit_code = 1
            self.finished = True
            return TransitionCallbackReturn.FAILURE
        return TransitionCallbackReturn.SUCCESS

    def _fail(self, exc: BaseException) -> None:
        """A DAQ or plant error while running: 0 V now, then deactivate -> error processing,
        on the executor's thread (lockstep: now; real time: the clock thread stops and
        :meth:`_on_fault`'s watch, every FAULT_WATCH s, takes it up; the EventsExecutor has
        no guard conditions, and a timer reset from another thread does not wake it)."""
        if self._fault is None:
            self._fault = exc
            self._error = f"DAQ error: {exc}"
            self.get_logger().error(f"sample clock stopped: {exc!r}")
            self.clock.fault()
            if self.lockstep:
                self._on_fault()

    def _on_fault(self):
        if self._fault is None:
            return
        if self.lifecycle_state == "active":
            self.trigger_deactivate()  # -> ERROR -> on_error
        elif self.lifecycle_state == "inactive":  # (no transition into error processing from here)
            self._release(error=self._error)
            self.exit_code, self.finished = 1, True

    def _timer(self, period: float, callback):
        timer = self.create_timer(period, callback, clock=self._steady())
        self._timers.append(timer)
        return timer

    def _release(self, error: str = ""):
        """Stop the clock, 0 V out and say so, close the DAQ (idempotent)."""
        if self.clock is None or getattr(self, "_released", False):
            return
        self._released = True
        self._clock_stop.set()
        if self._clock_thread is not None and self._clock_thread is not threading.current_thread():
            self._clock_thread.join(timeout=1.0)  # no tick after the shutdown sample
        for timer in self._timers:
            timer.cancel()
        try:
            now = self.clock.shutdown()
        except Exception as exc:  # noqa: BLE001 (a broken board: the fault is reported below)
            self.get_logger().error(f"0 V not written: {exc!r}")
            now = self.clock.now if self.clock.started else None
        if now is not None:
            label = format_label(tick_ns=now, state_stamp_ns=None, mode="shutdown")
            self.pub_applied.publish(self.wire.volts_bytes(np.zeros(self.model.n_joints), label))
        if now is not None or error:
            self._publish_diagnostics(final=True, error=error)
        try:
            self.clock.daq.close()
        except Exception as exc:  # noqa: BLE001
            self.get_logger().error(f"closing the DAQ: {exc!r}")

    def _unconfigure(self):
        """Back to unconfigured: timers, publishers and the command subscription go."""
        from rclpy.duration import Duration

        for timer in self._timers:
            self.destroy_timer(timer)
        self._timers = []
        for name in ("pub_state", "pub_applied", "pub_diag", "pub_description", "pub_clock"):
            pub = getattr(self, name)
            if pub is not None:
                pub.wait_for_all_acked(Duration(seconds=0.5))
                self.destroy_publisher(pub)
                setattr(self, name, None)
        if self.sub_cmd is not None:
            if self.lockstep:
                self.destroy_subscription(self.sub_cmd)
            else:
                self.inbox().unsubscribe(self.sub_cmd)
            self.sub_cmd = None
        self.clock = None
        self._released = False

    # --- set-up -------------------------------------------------------------------------------
    def _steady(self):
        from rclpy.clock import Clock, ClockType
        return Clock(clock_type=ClockType.STEADY_TIME)

    def _set(self, new: HwParameters, changed: set[str]) -> None:
        if self.clock is None:  # unconfigured: configure reads the parameters
            return
        guard = self.clock.guard
        guard.command_timeout = command_timeout(new)
        guard.reject_above = new.reject_above
        guard.joint_min, guard.joint_max = joint_range(new)
        self.clock.lockstep_wait = new.lockstep_wait
        if "pause_at" in changed:
            if new.pause_at and not self.lockstep:
                raise ValueError(f"pause_at = {new.pause_at:g} s: only a lockstep run can pause its clock")
            if self.clock.set_pause(new.pause_at) is STEP:
                self.get_logger().info(f"lockstep goes on (pause_at = {new.pause_at:g} s)")
                self._lockstep_safely(self._step)

    def _maybe_start(self):
        p = self.params
        if (self.pub_state.get_subscription_count() < p.wait_for_subscribers
                or self.pub_applied.get_subscription_count() < p.wait_for_applied_subscribers
                or (p.wait_for_subscribers and self.sub_cmd.get_publisher_count() < 1)):
            return
        if p.wait_for_subscribers and self._matched_at is None:
            # Our own endpoints matched; give the other nodes' pairs a moment too.
            self._matched_at = time.monotonic()
        if self._matched_at is not None and time.monotonic() - self._matched_at < SETTLE:
            return
        self._start_clock()

    def _start_clock(self):
        p = self.params
        self._start_watch.cancel()
        self.republish_config_once()
        self._timer(p.diagnostics_period, self._publish_diagnostics)
        if self.lockstep:
            self._publish_clock(0)
            self._publish(self.clock.first())
            self._read_ahead()
            self._timer(0.01, self._lockstep_watch)
        else:
            # Under the launcher, the first samples are a handshake until a command answers one.
            self.clock.start(handshake=bool(p.wait_for_subscribers))
            self._clock_thread = threading.Thread(target=self._run_clock, name="dd2lm_hw_clock",
                                                  daemon=True)
            self._clock_thread.start()
            self._timer(FAULT_WATCH, self._on_fault)
        self._maybe_announce()

    def _maybe_announce(self):
        """Once the run proper starts (clock started, active, handshake answered): the ready
        file and a log line."""
        c = self.clock
        if self._announced or not (c.started and c.active and c.answered):
            return
        self._announced = True
        p = self.params
        if p.ready_file:
            Path(p.ready_file).write_text(json.dumps({"started": time.time()}))
        self.get_logger().info(f"clock started: {p.rate_hz:g} Hz, "
                               f"{'lockstep' if self.lockstep else 'real time'}, backend {p.backend}")

    # --- the loop -----------------------------------------------------------------------------
    def _run_clock(self):
        """Real time: the sample clock on its own thread, at ``rate_hz`` on the node's clock.

        (An executor timer wakes two threads a tick: its timer thread, then the
        executor's.)"""
        from dd2lm.ros.runtime import collect_when_due

        clock, T = self.get_clock(), self.clock.period_ns
        stop = self._clock_stop
        next_ns = clock.now().nanoseconds + T
        try:
            while not stop.is_set() and not self.finished:
                wait = next_ns - clock.now().nanoseconds
                if wait > 0:
                    time.sleep(wait * 1e-9)
                self._tick(next_ns)
                collect_when_due()  # (the collector waits for the tick, not inside it)
                next_ns = next_tick(next_ns, clock.now().nanoseconds, T)
        except Exception as exc:  # a DAQ or plant failure: 0 V, reported, the node leaves active
            self._fail(exc)

    def _tick(self, due: int):
        for data, received in self.sub_cmd.take():
            self._on_command(data, received)
        self._publish(self.clock.tick(due))
        self.clock.move_on()
        if self.clock.finished:
            self.finished = True

    def _publish(self, sample, state_msg: bytes | None = None):
        """Publish a tick: ``joint_states`` first (unless ``state_msg`` went out already: the
        controller waits for it, and the observer takes it when the volts come), then
        ``applied_voltage``."""
        label = format_label(tick_ns=sample.stamp, state_stamp_ns=sample.state_stamp, mode=sample.mode,
                             start_ns=sample.start, due_ns=sample.due)
        applied = self.wire.volts_bytes(sample.applied, label)
        if state_msg is None:
            state_msg = self.wire.joint_state_bytes(sample.stamp, sample.state.q, sample.state.v)
            self.pub_state.publish(state_msg)
        self.trace.mark("state_out", sample.stamp)
        self.pub_applied.publish(applied)
        if sample.due is not None:
            self.trace.mark("due", sample.stamp, sample.due)
        self.trace.mark("applied_out", sample.stamp)
        self._last_msgs = (applied, state_msg)

    def _on_command(self, data: bytes, received_ns: int | None = None):
        """A command, received at ``received_ns`` (DDS time) or now."""
        parsed = self.wire.read_volts(data)
        if parsed is None:
            self.clock.guard.reject("not a std_msgs/Float64MultiArray")
            return
        label, values = parsed
        stamp = stamp_field(parse_label(label))
        self.trace.mark("cmd_rx", stamp, received_ns)
        self.check_period(interface.VOLTAGE_COMMAND, stamp)
        action = self.clock.command(values, stamp, received_ns)
        if action is STEP:
            self._lockstep_safely(self._step)
        elif action is ANSWERED:
            self._maybe_announce()
        elif action is PAUSED:
            self.get_logger().info(f"lockstep paused at sim time {self.clock.now * 1e-9:.6f} s "
                                   "(pause_at): set pause_at to 0 or later to go on")
            self._publish_diagnostics()  # (so a waiting tool sees the pause at once)

    def _lockstep_safely(self, step):
        """Lockstep: a step on the executor's thread; a DAQ or plant error leaves active."""
        try:
            step()
        except Exception as exc:  # noqa: BLE001
            self._fail(exc)

    def _step(self):
        """Lockstep: the sample read ahead goes out at once; then the output for it, /clock,
        one period of the arm and the reading after it."""
        step = self.clock.step()
        if step is None:
            return
        stamp, state = step
        self.pub_state.publish(self._ahead_msg)  # (the arm has not moved since the reading)
        self._publish(self.clock.output(stamp, state), state_msg=self._ahead_msg)
        self._publish_clock(stamp)
        self._read_ahead()
        if self.clock.finished:
            self.finished = True

    def _read_ahead(self):
        stamp, state = self.clock.read_ahead()
        self._ahead_msg = self.wire.joint_state_bytes(stamp, state.q, state.v)

    def _lockstep_watch(self):
        action = self.clock.watch()
        if action is REPUBLISH:
            # Start-up: the first state may have gone out before every reader matched.
            applied, state = self._last_msgs
            self.pub_state.publish(state)  # in the tick's order: the observer wakes for the volts
            self.pub_applied.publish(applied)
        elif action is STEP:
            self._lockstep_safely(self._step)

    def _publish_clock(self, stamp: int):
        """Lockstep: sim time on /clock for tools run with use_sim_time (no stack node reads
        it), while any reader listens: even to no reader a publish costs about 40 µs of the
        step (``bench.publish_cost``)."""
        if self.pub_clock.get_subscription_count():
            self.pub_clock.publish(clock_bytes(stamp))

    # --- reporting and shutdown ---------------------------------------------------------------
    def _publish_diagnostics(self, final: bool = False, error: str = ""):
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

        from dd2lm.ros.wire import time_msg
        mode = self.clock.mode
        values = dict(self.clock.report(), **(self.periods.values() if self.periods else {}), final=final,
                      ignored_commands=self.clock.ignored, lifecycle_state=self.lifecycle_state)
        overrun = values["overrun"]
        level = DiagnosticStatus.OK if mode == "command" else DiagnosticStatus.WARN
        message = error or f"output: {mode}"
        if error:
            level = DiagnosticStatus.ERROR
        elif overrun:  # (the cause of any rate mismatch of the commands too: said instead of it)
            level = DiagnosticStatus.WARN
            message += "; " + overrun
            self.get_logger().warning(overrun, throttle_duration_sec=10.0)
        elif self.periods is not None and self.periods.mismatched:
            level = DiagnosticStatus.WARN
            message += "; " + self.periods.message(interface.VOLTAGE_COMMAND)
        if error:
            values["error"] = error
        status = DiagnosticStatus(level=level, name=f"{NAME}: sample clock", hardware_id=self.params.backend,
                                  message=message,
                                  values=[KeyValue(key=k, value=str(v)) for k, v in values.items()])
        arr = DiagnosticArray(status=[status])
        arr.header.stamp = time_msg(self.clock.now)
        self.pub_diag.publish(arr)

    def close(self):
        """The end of the process (its duration, SIGINT, SIGTERM): deactivate (0 V) if active,
        then shut down (0 V said on applied_voltage and /diagnostics, the DAQ closed)."""
        if self.lifecycle_state == "active":
            self.trigger_deactivate()
        if self.lifecycle_state in ("unconfigured", "inactive", "active"):
            self.trigger_shutdown()


def main() -> int:
    return run(HwNode, "dd2lm_hw_node")


if __name__ == "__main__":
    sys.exit(main())
