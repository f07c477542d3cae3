"""The run's configuration from the bag's ``config`` records, and the tools that read it.

A stack bag holds one record per node ({"node", "parameters"}); an offline
run's bag one record of the whole run. validate, report, replay-observer,
identify and animate read both alike.
"""
import json

import pytest
from stack_bag import node_records, write_stack_bag

from dd2lm.cli.main import main
from dd2lm_control.run_config import RunConfig, read_config


def test_stack_records_answer_what_the_tools_ask(tmp_path):
    write_stack_bag(tmp_path / "bag", ticks=20)
    cfg = read_config(tmp_path / "bag")
    assert cfg.controller() == {"controller": "computed_torque", "kp": [25.0, 25.0], "kv": [10.0, 10.0],
                                "v_max": 24.0, "backend": "bondgraph", "friction": "viscous"}
    assert cfg.observer() == {"form": "bondgraph", "poles": [-40.0] * 4, "outputs": "th1,th2,w1",
                              "integrator": "rk4", "friction": "viscous"}
    assert cfg.profile() == {"profile": "demanding", "amplitude": 0.6, "ramp": 1.2}
    assert (cfg.rate_hz(), cfg.mode(), cfg.feedback()) == (1000.0, "lockstep", "observed")
    assert cfg.arm_parameters()["arm.l2"] == 0.355 and cfg.arm_differences() == {}


def test_offline_record_and_changes_while_running():
    offline = RunConfig.from_records([{"label": "x", "profile": "smooth", "feedback": "measured", "rate_hz": 100.0,
                                       "controller": {"controller": "independent_joint", "kp": [1, 2]}}])
    assert offline.controller() == {"controller": "independent_joint", "kp": [1, 2]}
    assert offline.title() == "independent_joint, measured velocities, smooth profile, 100 Hz, offline"
    ctl = node_records(True)[3]
    switched = {"node": ctl["node"], "parameters": {**ctl["parameters"], "controller": "pd_velocity_ff"}}
    cfg = RunConfig.from_records(node_records(True) + [switched])
    assert cfg.controller()["controller"] == "computed_torque"          # the one the run started with
    assert cfg.changes == {ctl["node"]: {"controller": ("computed_torque", "pd_velocity_ff")}}


def test_validate_closed_loop_runs_the_stack_s_controller(tmp_path, monkeypatch, capsys):
    """It failed with "the config topic names no controller" on every stack bag."""
    from dd2lm_control import controllers
    write_stack_bag(tmp_path / "bag", ticks=200)
    made = []
    make = controllers.make_controller
    monkeypatch.setattr(controllers, "make_controller", lambda name, model, **g: made.append((name, g)) or
                        make(name, model, **g))
    assert main(["validate", str(tmp_path / "bag"), "--mode", "closed-loop", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert made == [("computed_torque", {"kp": [25.0, 25.0], "kv": [10.0, 10.0], "v_max": 24.0,
                                         "friction": "viscous"})]
    assert report["parameters_from"] == "the bag's config (dd2lm_hw's parameters)"


def test_tools_take_the_recorded_arm_parameters(tmp_path, capsys):
    """animate's link lengths (and identify's motor constants, test_identification): those
    the run's arm had, unless --params/--set say otherwise."""
    write_stack_bag(tmp_path / "bag", ticks=400, records=node_records(True, l1=0.5, l2=0.25))
    assert main(["animate", str(tmp_path / "bag"), "--out", str(tmp_path / "a.gif"), "--fps", "5"]) == 0
    assert "links 0.5 m and 0.25 m" in capsys.readouterr().out
    assert main(["animate", str(tmp_path / "bag"), "--out", str(tmp_path / "b.gif"), "--fps", "5",
                 "--set", "l1=0.4"]) == 0
    assert "links 0.4 m and 0.355 m" in capsys.readouterr().out            # --set: config/dd2lm.yaml + l1


def test_replay_takes_negative_poles_and_names_files_without_commas(tmp_path, capsys):
    write_stack_bag(tmp_path / "bag", ticks=300)
    out = tmp_path / "out"
    assert main(["replay-observer", str(tmp_path / "bag"), "--poles", "-10,-10,-10,-10",
                 "--poles", "-20,-20,-20,-20", "--out", str(out)]) == 0
    capsys.readouterr()
    names = sorted(p.name for p in out.iterdir())
    assert names == ["metrics.json", "observer_poles.png", "observer_poles_10_10_10_10.png",
                     "observer_poles_20_20_20_20.png", "replay_poles_10_10_10_10", "replay_poles_20_20_20_20"]
    # the replay bag is a run like any other: its observer record is the replay's
    cfg = read_config(out / "replay_poles_20_20_20_20")
    assert cfg.observer()["poles"] == [-20.0] * 4 and cfg.controller()["controller"] == "computed_torque"
    assert main(["report", str(out / "replay_poles_20_20_20_20")]) == 0
    assert "observer bondgraph (euler, poles -20)" in capsys.readouterr().out


@pytest.mark.parametrize("argv", [["observer-gains", "--poles", "-20,-20,-20,-20", "--json"],
                                  ["observer-gains", "--poles=-20,-20,-20,-20", "--json"]])
def test_one_pole_option_for_every_command(argv, capsys):
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out)["requested_poles"] == [-20.0] * 4


@pytest.mark.parametrize("text, message", [("-10,x", "must be comma-separated numbers"),
                                           ("-10,5,-10,-10", "pole 5 is out of range: each pole's real part")])
def test_bad_pole_lists_are_named(text, message, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["observer-gains", "--poles", text])
    assert exit_.value.code == 2 and message in capsys.readouterr().err


def test_domain_comes_from_the_option_then_the_environment():
    from dd2lm.stack.launcher import StackError, requested_domain
    assert requested_domain(7, {"ROS_DOMAIN_ID": "3"}) == (7, "--domain-id")
    assert requested_domain(None, {"ROS_DOMAIN_ID": "3"}) == (3, "ROS_DOMAIN_ID")
    assert requested_domain(None, {})[0] is None
    with pytest.raises(StackError, match="ROS_DOMAIN_ID = 'x' is not an integer in"):
        requested_domain(None, {"ROS_DOMAIN_ID": "x"})
    with pytest.raises(StackError, match=r"ROS_DOMAIN_ID = 300 is out of range \[0, 232\]"):
        requested_domain(None, {"ROS_DOMAIN_ID": "300"})


def test_stack_command_announces_the_domain_and_never_names_a_deleted_bag(tmp_path, monkeypatch, capsys):
    """Without --bag the temporary bag is removed after the summary, which then says so."""
    from types import SimpleNamespace

    from dd2lm.stack import launcher
    bag = tmp_path / "run" / "bag"
    monkeypatch.setenv("ROS_DOMAIN_ID", "42")

    def fake_run(plan, during=None, timeout=None, started=None):
        assert plan.domain_id == 42
        started(SimpleNamespace(domain=plan.domain_id))
        write_stack_bag(bag, ticks=20)
        return launcher.RunResult(plan, bag, {}, {}, 1.0, [], {}, plan.domain_id)
    monkeypatch.setattr(launcher, "run_stack", fake_run)
    assert main(["stack", "--config", "config/stack/computed_torque.yaml", "--duration", "0.02"]) == 0
    out = capsys.readouterr()
    assert "ROS_DOMAIN_ID=42 (ROS_DOMAIN_ID)" in out.err
    summary = json.loads(out.out)
    assert summary["bag"] is None and "removed" in summary["bag_note"] and not bag.exists()
    assert summary["domain_id"] == 42 and summary["ticks"] == 20


def test_demo_takes_a_domain_id():
    from dd2lm.cli.main import build_parser
    assert build_parser().parse_args(["demo", "--domain-id", "12"]).domain_id == 12
