"""The stack's own configuration for the offline benchmarks: what config/stack/computed_torque.yaml
asks of each node, with the node's declared default for every parameter the file leaves out,
turned into the offline objects (arm model, controller, observer options, profile, simulated arm)."""
from __future__ import annotations

import importlib
import math
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
STACK_FILE = ROOT / "config" / "stack" / "computed_torque.yaml"


def node_parameters(node: str, path: Path = STACK_FILE) -> dict:
    """Node ``node``'s parameters as the stack runs it from ``path``: the file's block validated
    by the node's parameter schema (its declared default for every parameter the file leaves
    out), as ``{dotted name: value}``."""
    from dd2lm.ros.parameters import _flatten
    from dd2lm.stack.launcher import node_block
    from dd2lm_sim import schema

    module = importlib.import_module(f"dd2lm.nodes.{node.removeprefix('dd2lm_')}_node")
    parameters = next(v.PARAMETERS for v in vars(module).values()
                      if isinstance(v, type) and getattr(v, "PARAMETERS", None) is not None)
    block = _flatten(node_block(yaml.safe_load(Path(path).read_text()), node))
    return schema.values(schema.build(parameters, block, f"{path}: {node}"))


def stack_setup(path: Path = STACK_FILE) -> dict:
    """The offline equivalents of the stack file's nodes:
    ``controller`` (make_controller keywords and name), ``model_backend``, ``observer``
    (RunSpec.observer), ``profile`` (make_profile name and options), ``arm`` (ArmSpec
    keywords: kind daq, the hardware node's friction, noise), ``seed``, ``rate_hz``,
    ``velocity_source``, ``sim`` (the plant: backend, friction, integrator, substeps)."""
    from dd2lm_control import interface

    ctl = node_parameters(interface.CONTROLLER_NODE, path)
    obs = node_parameters(interface.OBSERVER_NODE, path)
    traj = node_parameters(interface.TRAJECTORY_NODE, path)
    hw = node_parameters(interface.HW_NODE, path)
    name = ctl["controller"]
    gains = {"kp": tuple(ctl[f"{name}.kp"]), "kv": tuple(ctl[f"{name}.kv"]), "v_max": ctl["v_max"]}
    if name in ("feedforward", "computed_torque"):
        gains["friction"] = ctl["model_friction"]
    return {
        "file": str(path),
        "controller": (name, gains),
        "model_backend": ctl["model_backend"],
        "velocity_source": ctl["velocity_source"],
        "observer": {"form": obs["form"], "poles": tuple(obs["poles"]), "outputs": obs["outputs"],
                     "integrator": obs["integrator"], "friction": obs["model_friction"]},
        "profile": (traj["profile"], {k: traj[k] for k in ("amplitude", "ramp", "hold") if traj[k]}),
        "sim": {"backend": hw["sim_backend"], "friction": hw["sim_friction"],
                "integrator": hw["sim_integrator"], "substeps": int(hw["sim_substeps"]),
                "noise": bool(hw["sim_noise"])},
        "seed": int(hw["sim_seed"]),
        "rate_hz": float(hw["rate_hz"]),
    }


def describe(setup: dict) -> str:
    """One line of what is timed."""
    name, gains = setup["controller"]
    obs, sim = setup["observer"], setup["sim"]
    return (f"{Path(setup['file']).name}: {name} kp {gains['kp']} kv {gains['kv']} on {setup['model_backend']}, "
            f"{setup['velocity_source']} velocities from the {obs['form']} observer ({obs['integrator']}, poles "
            f"{','.join(f'{p:g}' for p in obs['poles'])}, {obs['outputs']}), {setup['profile'][0]} profile "
            f"{setup['profile'][1]}, plant {sim['backend']} {sim['friction']} {sim['integrator']} behind the "
            f"simulated DAQ (noise {'on' if sim['noise'] else 'off'}), {setup['rate_hz']:g} Hz")


def spread(values) -> str:
    """'median (min-max, n runs)' of ``values``."""
    import numpy as np
    v = np.asarray(values, float)
    return f"{np.median(v):.1f} (min {v.min():.1f}, max {v.max():.1f}, {len(v)} runs)"


def python_speed() -> str:
    """The host's speed for plain Python right now, as a line to print beside a figure: the
    CPU time of a fixed workload (200,000 float multiply-adds in a loop), best of 5. A
    shared host's speed swings by 2x or more between phases; the line lets runs be
    compared across hosts and phases (the same code gives the same ratio of the two)."""
    import time

    def workload() -> float:
        acc, x = 0.0, 1.0000001
        for _ in range(200_000):
            acc = acc * x + 1.0
        return acc

    best = math.inf
    for _ in range(5):
        t0 = time.process_time()
        workload()
        best = min(best, time.process_time() - t0)
    return f"host speed: the reference Python workload took {best * 1e3:.1f} ms of CPU (best of 5)"
