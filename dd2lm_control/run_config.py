"""The configuration a recorded run used, from its bag's ``config`` topic.

Two kinds of record share the topic:

- the stack's: every node publishes ``{"node": fqn, "parameters": {...}}``
  at start and again when a parameter changes while it runs;
- an offline run's (``dd2lm simulate``, replays): one record of the run as a
  whole, ``{"label", "profile", "controller": {...}, "feedback", "rate_hz",
  "observer": {...}, ...}``.

:class:`RunConfig` reads both into the same few questions every tool asks
(which controller with which gains, which observer, profile, rate, mode
and model file), so no tool looks for a key of one kind only.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from dd2lm_control import interface

#: parameter-name prefixes of the arm's groups in a node's parameter set (``arm.l1``, ...)
ARM_GROUPS = ("arm.", "motor.", "friction.", "amplifier.", "sensors.", "daq.")
#: node parameters that say how a node is scheduled, not what it computes
_PLUMBING = {"rt_priority", "nice", "input_timeout", "ready_file", "wait_for_subscribers",
             "wait_for_applied_subscribers", "diagnostics_period", "lockstep_wait", "poll_period",
             "split_period", "bag"}


def _node(name: str) -> str:
    return f"{interface.NAMESPACE}/{name}"


@dataclass(frozen=True)
class RunConfig:
    """The parsed ``config`` records of a run, in bag order (stack: per node; offline: one)."""
    records: tuple[dict, ...] = ()
    changes: dict = field(default_factory=dict)

    @classmethod
    def from_records(cls, records) -> "RunConfig":
        records = tuple(r for r in records if isinstance(r, dict))
        first: dict[str, dict] = {}
        changes: dict[str, dict] = {}
        for r in records:
            if "node" not in r or not isinstance(r.get("parameters"), dict):
                continue
            name, p = r["node"], r["parameters"]
            if name not in first:
                first[name] = p
                continue
            for key, value in p.items():
                if first[name].get(key) != value:
                    changes.setdefault(name, {})[key] = (first[name].get(key), value)
        return cls(records, changes)

    def __bool__(self) -> bool:
        return bool(self.records)

    # --- the records --------------------------------------------------------------------------
    @property
    def nodes(self) -> dict[str, dict]:
        """Each node's parameter set at the start of the run, by fully qualified name."""
        out: dict[str, dict] = {}
        for r in self.records:
            if "node" in r and isinstance(r.get("parameters"), dict):
                out.setdefault(r["node"], r["parameters"])
        return out

    @property
    def offline(self) -> dict:
        """The offline run's record ({} for a stack bag)."""
        for r in self.records:
            if "node" not in r:
                return r
        return {}

    def node(self, name: str) -> dict:
        """Parameters of node ``name`` (plain, e.g. ``interface.CONTROLLER_NODE``), or {}."""
        return self.nodes.get(_node(name), {})

    # --- what the tools ask -------------------------------------------------------------------
    def controller(self) -> dict:
        """``{"controller": name, "kp", "kv", "v_max", "friction", "backend"}`` (the keys known; the
        model-based laws also ``coulomb``, ``coulomb_width``, ``ki``, ``i_max``),
        or {} when the run names no controller."""
        c = self.node(interface.CONTROLLER_NODE)
        if c.get("controller"):
            name = c["controller"]
            out = {"controller": name}
            for key in ("kp", "kv"):
                if f"{name}.{key}" in c:
                    out[key] = c[f"{name}.{key}"]
            for key, src in (("v_max", "v_max"), ("backend", "model_backend")):
                if src in c:
                    out[key] = c[src]
            if name in ("feedforward", "computed_torque"):
                for key, src in (("friction", "model_friction"), ("coulomb", "coulomb_compensation"),
                                 ("coulomb_width", "coulomb_width"), ("ki", f"{name}.ki"),
                                 ("i_max", f"{name}.i_max")):
                    if src in c:
                        out[key] = c[src]
            return out
        cfg = self.offline.get("controller")
        if isinstance(cfg, dict) and cfg.get("controller"):
            if cfg["controller"] == "bumpless_switch":
                law = cfg.get("laws", {}).get(cfg.get("active"), {})
                return dict(law) if law.get("controller") else {}
            return dict(cfg)
        if isinstance(cfg, str) and cfg:
            return {"controller": cfg}
        return {}

    def observer(self) -> dict:
        """The observer's settings (form, poles, outputs, integrator, friction), or {} without one."""
        o = self.node(interface.OBSERVER_NODE)
        if o:
            out = {k: o[k] for k in ("form", "poles", "outputs", "integrator") if k in o}
            if "model_friction" in o:
                out["friction"] = o["model_friction"]
            return out
        obs = self.offline.get("observer")
        return dict(obs) if isinstance(obs, dict) else {}

    def profile(self) -> dict:
        """``{"profile": name, ...options}`` of the reference, or {}."""
        t = self.node(interface.TRAJECTORY_NODE)
        if t.get("profile"):
            return {"profile": t["profile"],
                    **{k: t[k] for k in ("amplitude", "offset", "ramp", "hold") if _given(t.get(k))}}
        p = self.offline.get("profile")
        return {"profile": p} if isinstance(p, str) and p else {}

    def feedback(self) -> str | None:
        """Where the controller's velocity came from (stack: ``velocity_source``; offline: feedback)."""
        c = self.node(interface.CONTROLLER_NODE)
        return c.get("velocity_source") or self.offline.get("feedback")

    def model_file(self) -> str | None:
        """The bond-graph model file the run used (a node's ``model_file`` parameter, the offline
        record's ``model_file``), None for the default (the DD2lm's)."""
        for name in (interface.HW_NODE, interface.CONTROLLER_NODE, interface.OBSERVER_NODE):
            path = self.node(name).get("model_file")
            if path:
                return str(path)
        path = self.offline.get("model_file")
        return str(path) if path else None

    def rate_hz(self) -> float | None:
        for name in (interface.HW_NODE, interface.CONTROLLER_NODE):
            rate = self.node(name).get("rate_hz")
            if rate:
                return float(rate)
        rate = self.offline.get("rate_hz")
        return float(rate) if rate else None

    def mode(self) -> str | None:
        """``lockstep`` or ``real time`` (stack), ``offline`` (one run record), None if unknown."""
        hw = self.node(interface.HW_NODE)
        if "lockstep" in hw:
            return "lockstep" if hw["lockstep"] else "real time"
        return "offline" if self.offline else None

    def arm_parameters(self, node: str = interface.HW_NODE) -> dict:
        """The arm parameters node ``node`` ran with, as ``{"group.key": value}`` overrides for
        :func:`dd2lm_sim.params.load_params` ({} when not recorded)."""
        return {k: v for k, v in self.node(node).items() if k.startswith(ARM_GROUPS)}

    def title(self) -> str:
        """One line naming the run: controller, observer, profile, rate, mode."""
        bits = []
        c = self.controller()
        if c:
            bits.append(c["controller"] + (f" ({c['backend']})" if c.get("backend") else ""))
        o = self.observer()
        if o:
            poles = o.get("poles")
            pole = f", poles {_poles(poles)}" if poles else ""
            bits.append(f"observer {o.get('form', 'bondgraph')} ({o.get('integrator', 'euler')}{pole})")
        elif self.feedback():
            bits.append(f"{self.feedback()} velocities")
        p = self.profile()
        if p:
            opts = ", ".join(f"{k} {_numbers(v)}" for k, v in p.items() if k != "profile")
            bits.append(f"{p['profile']} profile" + (f" ({opts})" if opts else ""))
        rate = self.rate_hz()
        if rate:
            bits.append(f"{rate:g} Hz")
        if self.mode():
            bits.append(self.mode())
        return ", ".join(bits) if bits else "configuration not recorded"

    def node_settings(self) -> dict[str, dict]:
        """Per node, its own parameters (the arm's groups and scheduling left out)."""
        return {name: {k: v for k, v in p.items() if not k.startswith(ARM_GROUPS) and k not in _PLUMBING}
                for name, p in self.nodes.items()}

    def arm_differences(self) -> dict[str, dict]:
        """Arm parameters on which the nodes disagree: {key: {node: value}} (a model mismatch)."""
        values: dict[str, dict] = {}
        for name, p in self.nodes.items():
            for k, v in p.items():
                if k.startswith(ARM_GROUPS):
                    values.setdefault(k, {})[name] = v
        return {k: by for k, by in values.items() if len({json.dumps(v) for v in by.values()}) > 1}


def _given(value) -> bool:
    """A profile option that is set: a non-zero number or a non-empty list."""
    return bool(value) if not isinstance(value, (list, tuple)) else len(value) > 0


def _numbers(value) -> str:
    """One number, or a per-joint list as a/b/c."""
    if isinstance(value, (list, tuple)):
        return "/".join(f"{v:g}" for v in value)
    return f"{value:g}"


def _poles(poles) -> str:
    try:
        values = sorted({float(p) for p in poles})
    except (TypeError, ValueError):
        return str(poles)
    return ",".join(f"{v:g}" for v in values) if len(values) > 1 else f"{values[0]:g}"


def read_config(path: str | Path) -> RunConfig:
    """Every record on the bag's ``config`` topic (empty when it has none)."""
    from rosbags.highlevel import AnyReader

    from dd2lm_control.bag import TYPESTORE, BagError

    records = []
    topic = interface.topic_name(interface.CONFIG)
    try:
        with AnyReader([Path(path)], default_typestore=TYPESTORE) as reader:
            conns = [c for c in reader.connections if c.topic == topic]
            for conn, _, raw in reader.messages(connections=conns) if conns else ():  # [] means all
                try:
                    records.append(json.loads(reader.deserialize(raw, conn.msgtype).data))
                except ValueError:
                    continue
    except Exception as exc:  # rosbags raises several types for unreadable bags
        raise BagError(f"cannot read bag {path}: {exc}") from exc
    return RunConfig.from_records(records)
