"""Starting the stack as one process per node (or composed), running it, stopping it cleanly.

This machine has no ``ros2 launch``; :func:`run_stack` does its job (and
``launch/dd2lm.launch.py`` does the same on a real ROS install). A run is
isolated: its own ``ROS_DOMAIN_ID`` (a free one claimed in 100-230) unless
one is given (:func:`requested_domain`: ``--domain-id``, else the
environment's ``ROS_DOMAIN_ID``), discovery limited to localhost unless the
environment says otherwise. Every node reads
``config/dd2lm.yaml``, the stack file, and a file of the launcher's own
settings (rate, lockstep, bag, how many subscribers the hardware node waits
for), in that order; the nodes that run the arm's model (controller,
observer) read the run's parameter overlays after the stack file: those the
stack file's ``launcher`` block names (``params_overlay``, paths relative to
the stack file), then ``--params-overlay``. The hardware node never does: in
simulation its parameters are the arm itself, which an identification only
estimates. With ``compose`` (``dd2lm stack --compose``) the
trajectory, observer and controller nodes run in one process
(:mod:`dd2lm.nodes.composed`, process name :data:`COMPOSED`), with the same
names, files and topics; the hardware node and the recorder stay apart.

The hardware node is a managed (lifecycle) node: a lifecycle manager
(:mod:`dd2lm.stack.lifecycle`, a process beside the nodes) configures and
activates it once the other nodes are on the graph. It then holds its clock
until its endpoints have matched the others', writes a ready file, runs for
the duration, deactivates and exits; the launcher then stops the manager
(which deactivates the hardware node first if it still runs) and the other
nodes with SIGINT, the recorder last, and summarises the bag. A node that exits during the run, or does not stop when asked, fails
the run with its name and exit code.
"""
from __future__ import annotations

import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import yaml

from dd2lm_control.interface import (
    CONTROLLER_NODE,
    HW_NODE,
    NAMESPACE,
    OBSERVER_NODE,
    RECORDER_NODE,
    TRAJECTORY_NODE,
)
from dd2lm_sim.params import DEFAULT_PARAMS_FILE

#: node name -> module run as ``python -m`` (the same code as the console scripts).
MODULES = {
    RECORDER_NODE: "dd2lm.nodes.recorder_node",
    TRAJECTORY_NODE: "dd2lm.nodes.trajectory_node",
    OBSERVER_NODE: "dd2lm.nodes.observer_node",
    CONTROLLER_NODE: "dd2lm.nodes.controller_node",
    HW_NODE: "dd2lm.nodes.hw_node",
}
#: The lifecycle manager's process (not a stack node: it only drives the hardware node's states).
MANAGER = "lifecycle_manager"
#: The composed process (``--compose``): these nodes in one process, on one executor.
COMPOSED = "dd2lm_composed"
COMPOSABLE = (TRAJECTORY_NODE, OBSERVER_NODE, CONTROLLER_NODE)
STOP_TIMEOUT = 15.0  # s a node gets to exit after SIGINT
READY_TIMEOUT = 90.0  # s for the graph to connect


class StackError(RuntimeError):
    """The stack could not be planned or started."""


@dataclass
class Plan:
    """What one run starts and with which settings."""
    config: Path
    duration: float
    rate_hz: float = 1000.0
    bag: Path | None = None
    lockstep: bool = False
    domain_id: int | None = None     # None: claim a free one (claim_domain)
    run_dir: Path | None = None
    nodes: list[str] = field(default_factory=list)
    velocity_source: str = "measured"
    compose: bool = False            # trajectory, observer, controller in one process
    overlays: list[Path] = field(default_factory=list)   # the model nodes' parameter overlays
    params_file: Path = DEFAULT_PARAMS_FILE  # the arm's parameter file (every node reads it)
    model_file: Path | None = None   # the arm's bond-graph model file (None: the DD2lm's)

    def processes(self) -> dict[str, list[str]]:
        """Process name -> the nodes it runs: one each, or with ``compose`` the
        :data:`COMPOSABLE` nodes of the plan together in :data:`COMPOSED` (where the
        trajectory node stood in the start order)."""
        if not self.compose:
            return {n: [n] for n in self.nodes}
        out: dict[str, list[str]] = {}
        for n in self.nodes:
            if n in COMPOSABLE:
                out.setdefault(COMPOSED, []).append(n)
            else:
                out[n] = [n]
        return out

#: The stack file's block for the launcher (no node has this name): ``params_overlay``,
#: ``params_file`` (the arm's parameters; default config/dd2lm.yaml) and ``model_file`` (its
#: bond-graph model; default the DD2lm's), paths relative to the stack file.
LAUNCHER_BLOCK = "launcher"
#: The nodes that run the arm's model and read the overlays.
MODEL_NODES = (CONTROLLER_NODE, OBSERVER_NODE)


@dataclass
class RunResult:
    """Outcome of a run: the bag, per-node exit codes and CPU, failures (empty when fine), each
    process's log (none when the launcher removed its temporary directory after a run that went
    well with the bag elsewhere)."""
    plan: Plan
    bag: Path
    exit_codes: dict[str, int | None]
    cpu: dict[str, float]
    wall_s: float
    failures: list[str]
    logs: dict[str, Path]
    domain_id: int | None = None

    @property
    def ok(self) -> bool:
        return not self.failures


def node_block(doc: dict, node: str) -> dict:
    """The ros__parameters a stack file gives ``node`` (by full or plain name)."""
    for key in (f"{NAMESPACE}/{node}", f"{NAMESPACE.lstrip('/')}/{node}", node):
        block = (doc or {}).get(key)
        if isinstance(block, dict):
            return block.get("ros__parameters") or {}
    return {}


def make_plan(config: str | Path, duration: float, rate_hz: float | None = None,
              bag: str | Path | None = None, lockstep: bool = False,
              domain_id: int | None = None, overlays=(), compose: bool = False,
              params_file: str | Path | None = None, model_file: str | Path | None = None) -> Plan:
    """The run of stack file ``config``; ``overlays``: parameter overlays of the model nodes,
    after those the file's ``launcher`` block names; ``compose``: see :meth:`Plan.processes`;
    ``params_file``, ``model_file``: the arm's files, instead of those the ``launcher`` block
    names (default: the DD2lm's)."""
    config = Path(config)
    if not config.is_file():
        raise StackError(f"stack config {config} does not exist")
    if not duration > 0:
        raise StackError(f"--duration = {duration} must be > 0 s")
    if rate_hz is not None and not 1.0 <= rate_hz <= 10000.0:
        raise StackError(f"--rate = {rate_hz} must be in [1, 10000] Hz")
    if bag is not None and Path(bag).exists():
        raise StackError(f"--bag {bag} exists; a bag is never overwritten")
    if domain_id is not None and not 0 <= domain_id <= DOMAIN_MAX:
        raise StackError(f"--domain-id = {domain_id} is out of range [0, {DOMAIN_MAX}]")
    try:
        doc = yaml.safe_load(config.read_text())
    except yaml.YAMLError as exc:
        raise StackError(f"{config}: invalid YAML: {exc}") from exc
    source = node_block(doc, CONTROLLER_NODE).get("velocity_source", "measured")
    if rate_hz is None:
        rate_hz = float(node_block(doc, HW_NODE).get("rate_hz", 1000.0))
    nodes = [RECORDER_NODE, TRAJECTORY_NODE]
    if source == "observed":
        nodes.append(OBSERVER_NODE)
    nodes += [CONTROLLER_NODE, HW_NODE]
    block = node_block(doc, LAUNCHER_BLOCK)
    named = block.get("params_overlay") or []
    if isinstance(named, str) or not isinstance(named, list):
        raise StackError(f"{config}: launcher.params_overlay = {named!r} must be a list of files")
    files = [(config.parent / f).resolve() for f in named] + [Path(f).resolve() for f in overlays]
    missing = [str(f) for f in files if not f.is_file()]
    if missing:
        raise StackError(f"parameter overlay {missing[0]} does not exist")
    arm_files = {}
    for key, given in (("params_file", params_file), ("model_file", model_file)):
        named = block.get(key)
        if given is None and named is not None and not isinstance(named, str):
            raise StackError(f"{config}: launcher.{key} = {named!r} must be a file name")
        path = Path(given).resolve() if given is not None else (
            (config.parent / named).resolve() if named else None)
        if path is not None and not path.is_file():
            raise StackError(f"{key} {path} does not exist")
        arm_files[key] = path
    return Plan(config, float(duration), rate_hz, Path(bag) if bag else None, lockstep,
                domain_id, nodes=nodes, velocity_source=str(source), compose=compose, overlays=files,
                params_file=arm_files["params_file"] or DEFAULT_PARAMS_FILE,
                model_file=arm_files["model_file"])


DOMAIN_MAX = 232  # the largest ROS_DOMAIN_ID Fast DDS's port mapping allows


def requested_domain(option: int | None = None, environ=os.environ) -> tuple[int | None, str]:
    """The ROS domain a run was asked for, and who asked: ``option`` (``--domain-id``), else
    the environment's ``ROS_DOMAIN_ID``, else (None, ...): the launcher claims a free one."""
    if option is not None:
        return option, "--domain-id"
    text = environ.get("ROS_DOMAIN_ID", "").strip()
    if not text:
        return None, "a free one claimed in 100-230"
    try:
        value = int(text)
    except ValueError:
        raise StackError(f"ROS_DOMAIN_ID = {text!r} is not an integer in [0, {DOMAIN_MAX}]") from None
    if not 0 <= value <= DOMAIN_MAX:
        raise StackError(f"ROS_DOMAIN_ID = {value} is out of range [0, {DOMAIN_MAX}]")
    return value, "ROS_DOMAIN_ID"


def launcher_settings(plan: Plan, bag: Path, ready: Path) -> dict:
    """The launcher's own parameter file: it comes last, so it wins."""
    observed = OBSERVER_NODE in plan.nodes
    # joint_states: recorder, controller (+ observer) (+ trajectory in lockstep)
    state_subs = 2 + observed + plan.lockstep
    doc = {f"{NAMESPACE}/{n}": {"ros__parameters": {"lockstep": plan.lockstep}} for n in plan.nodes}
    if plan.lockstep:
        # No node runs on /clock: each takes its times from the sample stamps, and the
        # recorder's bag time is when DDS received the message. No deadline to meet:
        # normal priority for all, so the recorder keeps pace (with the real-time
        # priorities a lockstep bag lost samples).
        for block in doc.values():
            block["ros__parameters"].update(rt_priority=0, nice=0)
    hw = doc[f"{NAMESPACE}/{HW_NODE}"]["ros__parameters"]
    hw.update(duration=plan.duration, ready_file=str(ready), wait_for_subscribers=state_subs,
              # recorder (+ observer) (+ trajectory in real time, for its time origin)
              wait_for_applied_subscribers=1 + observed + (not plan.lockstep))
    # the controller's commands (hardware node, recorder) and the observer's estimates
    # (controller, recorder) go out only once their readers have matched: the bag has the start
    doc[f"{NAMESPACE}/{CONTROLLER_NODE}"]["ros__parameters"]["wait_for_subscribers"] = 2
    if observed:
        doc[f"{NAMESPACE}/{OBSERVER_NODE}"]["ros__parameters"]["wait_for_subscribers"] = 2
    for name in plan.nodes:
        if name != RECORDER_NODE:
            doc[f"{NAMESPACE}/{name}"]["ros__parameters"]["rate_hz"] = float(plan.rate_hz)
    doc[f"{NAMESPACE}/{RECORDER_NODE}"]["ros__parameters"]["bag"] = str(bag)
    if plan.model_file is not None:  # every node that sizes itself from the arm's model
        for name in plan.nodes:
            if name != RECORDER_NODE:
                doc[f"{NAMESPACE}/{name}"]["ros__parameters"]["model_file"] = str(plan.model_file)
    return doc


def _udp_ports() -> set[int]:
    """Local UDP ports bound on this machine (from /proc/net/udp and udp6)."""
    ports = set()
    for name in ("/proc/net/udp", "/proc/net/udp6"):
        try:
            lines = Path(name).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            ports.add(int(line.split()[1].rsplit(":", 1)[1], 16))
    return ports


def claim_domain() -> tuple[int, object]:
    """A ROS domain no DDS participant on this machine uses, and a lock that reserves it.

    DDS binds UDP ports 7400 + 250·id … + 249 for domain ``id``; a domain
    with none bound is free. The lock (held for the run) keeps two launchers
    that look at the same moment from both taking it.
    """
    import fcntl

    candidates = list(range(100, 231))
    random.SystemRandom().shuffle(candidates)
    used = _udp_ports()
    for d in candidates:
        if any(7400 + 250 * d <= p < 7650 + 250 * d for p in used):
            continue
        lock = open(Path(tempfile.gettempdir()) / f"dd2lm-domain-{d}.lock", "w")
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            lock.close()
            continue
        return d, lock
    raise StackError("no free ROS domain in 100-230; give one with --domain-id")


def stack_env(domain_id: int) -> dict[str, str]:
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    env["PYTHONUNBUFFERED"] = "1"
    env["RCUTILS_LOGGING_BUFFERED_STREAM"] = "0"
    return env


def cpu_seconds(pid: int) -> float | None:
    """User + system CPU time of a process so far [s] (works on zombies too)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _tail(path: Path, lines: int = 8) -> str:
    try:
        text = path.read_text(errors="replace").strip().splitlines()
    except OSError:
        return ""
    return "\n    ".join(text[-lines:])


class Stack:
    """The processes of one run; see :func:`run_stack`."""

    def __init__(self, plan: Plan):
        self.plan = plan
        self.run_dir = plan.run_dir or Path(tempfile.mkdtemp(prefix="dd2lm-stack-"))
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self.bag = plan.bag or self.run_dir / "bag"
        self.ready = self.run_dir / "ready.json"
        self.domain_lock = None
        if plan.domain_id is None:
            self.domain, self.domain_lock = claim_domain()
        else:
            self.domain = plan.domain_id
        self.env = stack_env(self.domain)
        self.procs: dict[str, subprocess.Popen] = {}
        self.logs: dict[str, Path] = {}
        self.failures: list[str] = []
        self.stopping: set[str] = set()
        self.last_cpu: dict[str, float] = {}
        self.prefixes: dict[str, list[str]] = {}

    def start(self) -> None:
        settings = self.run_dir / "launcher.yaml"
        settings.write_text(yaml.safe_dump(launcher_settings(self.plan, self.bag, self.ready)))
        for name in self.plan.processes():
            self.launch(name)
        self.launch_manager()

    def launch_manager(self) -> None:
        """The lifecycle manager of the hardware node (:mod:`dd2lm.stack.lifecycle`), behind
        the hardware node's prefix (its network namespace)."""
        others = ",".join(f"{NAMESPACE}/{n}" for n in self.plan.nodes if n != HW_NODE)
        cmd = list(self.prefixes.get(HW_NODE, [])) + [
            sys.executable, "-m", "dd2lm.stack.lifecycle", "--node", f"{NAMESPACE}/{HW_NODE}",
            "--wait-for", others, "--timeout", str(READY_TIMEOUT)]
        log = self.logs[MANAGER] = self.run_dir / f"{MANAGER}.log"
        with open(log, "wb") as out:
            self.procs[MANAGER] = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT,
                                                   env=self.env, start_new_session=True)

    def launch(self, name: str, log_name: str | None = None) -> None:
        """Start node ``name`` as its own process (again, after a kill) with the run's
        parameter files, behind ``self.prefixes[name]`` (e.g. ``ip netns exec NS``); ``name``
        :data:`COMPOSED` starts the plan's composed nodes in one process. The model nodes
        (and a composed process holding one) read the overlays too."""
        members = self.plan.processes()[COMPOSED] if name == COMPOSED else [name]
        overlays = self.plan.overlays if set(members) & set(MODEL_NODES) else []
        files = [self.plan.params_file, self.plan.config.resolve(), *overlays,
                 self.run_dir / "launcher.yaml"]
        if name == COMPOSED:
            module = ["dd2lm.nodes.composed", "--nodes", ",".join(members)]
        else:
            module = [MODULES[name]]
        cmd = list(self.prefixes.get(name, [])) + [sys.executable, "-m", *module, "--ros-args"]
        for f in files:
            cmd += ["--params-file", str(f)]
        if name == HW_NODE and name in self.procs:
            # A restarted hardware node: no manager watches it; it configures and activates itself.
            cmd += ["-p", "autostart:=true"]
        log_name = log_name or name
        log = self.logs[log_name] = self.run_dir / f"{log_name}.log"
        with open(log, "wb") as out:
            self.procs[name] = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT,
                                                env=self.env, start_new_session=True)
        self.stopping.discard(name)

    def dead(self) -> list[str]:
        """Nodes that exited without being asked to; recorded as failures."""
        out = []
        for name, proc in self.procs.items():
            if name not in self.stopping and proc.poll() is not None:
                if name == HW_NODE and proc.returncode == 0:
                    continue  # the hardware node ends the run itself
                self.stopping.add(name)
                self.failures.append(f"{name} exited with code {proc.returncode} during the run:\n    "
                                     + _tail(self.logs[name]))
                out.append(name)
        return out

    def wait_ready(self, timeout: float = READY_TIMEOUT) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if self.ready.exists():
                return True
            if self.dead():
                return False
            time.sleep(0.05)
        self.failures.append(f"the graph did not connect within {timeout:g} s "
                             f"(logs in {self.run_dir})")
        return False

    def cpu(self) -> dict[str, float | None]:
        """CPU seconds per node; a node that has exited keeps its last reading."""
        for name, p in self.procs.items():
            value = cpu_seconds(p.pid) if p.returncode is None else None
            if value is not None:
                self.last_cpu[name] = value
        return dict(self.last_cpu)

    def wait_hw(self, timeout: float, during: Callable[["Stack"], None] | None) -> None:
        end = time.monotonic() + timeout
        hw = self.procs[HW_NODE]
        while True:
            self.cpu()  # before poll() reaps a process that has just exited
            if hw.poll() is not None:
                break
            if during is not None:
                during(self)
            self.dead()
            if time.monotonic() > end:
                self.failures.append(f"{HW_NODE} did not finish the run within {timeout:g} s")
                return
            time.sleep(0.02)

    def stop(self) -> dict[str, int | None]:
        """SIGINT every node still running: the lifecycle manager first (it deactivates the
        hardware node: 0 V), then the hardware node and the model nodes together (each waits,
        as it closes, for the recorder to acknowledge what it published, so they wait side by
        side, not one after another), the recorder last."""
        stages = [[n for n in (MANAGER,) if n in self.procs],
                  [n for n in (HW_NODE, CONTROLLER_NODE, OBSERVER_NODE, TRAJECTORY_NODE, COMPOSED)
                   if n in self.procs],
                  [RECORDER_NODE]]
        for names in stages:
            if names == [RECORDER_NODE]:
                time.sleep(0.3)  # let the last messages arrive
            asked = []
            for name in names:
                self.stopping.add(name)
                if self.procs[name].poll() is None:
                    self.procs[name].send_signal(signal.SIGINT)
                    asked.append(name)
            deadline = time.monotonic() + STOP_TIMEOUT
            for name in asked:
                proc = self.procs[name]
                try:
                    proc.wait(max(0.0, deadline - time.monotonic()))
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()
                    self.failures.append(f"{name} did not stop within {STOP_TIMEOUT:g} s of SIGINT "
                                         "and was killed")
                    continue
                if proc.returncode != 0:
                    self.failures.append(f"{name} exited with code {proc.returncode} on SIGINT:\n    "
                                         + _tail(self.logs[name]))
        return {name: p.returncode for name, p in self.procs.items()}


def run_stack(plan: Plan, during: Callable[[Stack], None] | None = None,
              timeout: float | None = None, started: Callable[[Stack], None] | None = None) -> RunResult:
    """Start, run and stop the stack of ``plan``; ``started(stack)`` is called once its
    processes are up (``stack.domain`` is the run's ROS domain), ``during(stack)`` is polled
    while it runs."""
    stack = Stack(plan)
    t_start = time.monotonic()
    cpu0: dict = {}
    t_ready = t_end = t_start
    try:
        stack.start()
        if started is not None:
            started(stack)
        if stack.wait_ready():
            t_ready = time.monotonic()
            cpu0 = stack.cpu()
            limit = timeout or (plan.duration + 30.0 if not plan.lockstep
                                else 60.0 + 50.0 * plan.duration)
            stack.wait_hw(limit, during)
        t_end = time.monotonic()
        cpu1 = stack.cpu()
    finally:
        codes = stack.stop()
        if stack.domain_lock is not None:
            stack.domain_lock.close()
    span = max(t_end - t_ready, 1e-9)
    cpu = {n: round(100.0 * (cpu1[n] - cpu0[n]) / span, 1)
           for n in stack.procs if cpu0.get(n) is not None and cpu1.get(n) is not None}
    logs = stack.logs
    if plan.run_dir is None and plan.bag is not None and not stack.failures:
        # the launcher's own temporary directory, the bag elsewhere: a run that went well
        # leaves nothing behind (a failed one keeps its logs, which its failures name)
        shutil.rmtree(stack.run_dir, ignore_errors=True)
        logs = {}
    return RunResult(plan, stack.bag, codes, cpu, t_end - t_ready, stack.failures, logs,
                     stack.domain)

