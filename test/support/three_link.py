"""The 3-link arm of config/models/three_link.yaml for the n-joint tests of the control layer."""
from __future__ import annotations

from dd2lm_sim.paths import config_dir

MODEL_FILE = config_dir() / "models" / "three_link.yaml"
#: the 3-link arm's parameter file (motors, friction, amplifiers per joint)
PARAMS_FILE = config_dir() / "three_link.yaml"


def three_link_params():
    """The 3-link arm's parameters; where the parameter file is not there yet, the DD2lm's stand
    in (the control layer reads of them only the amplifier limit and, with a model file, nothing
    per joint: the file holds the arm's motors and viscous friction)."""
    from dd2lm_sim.params import load_params
    return load_params(PARAMS_FILE) if PARAMS_FILE.exists() else load_params()


def three_link_arm():
    """The 3-link :class:`~dd2lm_sim.arm_model.ArmModel` (bond-graph backend)."""
    from dd2lm_sim.arm_model import build_arm_model
    model = build_arm_model(three_link_params(), model_file=MODEL_FILE)
    if getattr(model, "n_joints", None) is None:   # ArmModel.n_joints comes with the n-joint parameters
        model.n_joints = 3
    return model
