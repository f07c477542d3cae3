"""Model validation (§4.3): open- and closed-loop simulations of recorded runs on the plant."""
import json

import numpy as np
import pytest
from arm_run import PD, simulate_arm, write_arm_bag
from joint_sim import Joint, interval

from dd2lm.cli.main import main
from dd2lm_control import interface
from dd2lm_control.bag import BagWriter, array_msg, joint_state_msg
from dd2lm_control.validation import agreement, arm_record_from_bag, validate, validation_plant
from dd2lm_sim.arm_model import build_arm_model, state_mass_bias


@pytest.fixture(scope="module")
def arm_bag(tmp_path_factory):
    from dd2lm_sim.params import load_params
    params = load_params()
    path = tmp_path_factory.mktemp("validation") / "run"
    t, q, v, u = simulate_arm(params)
    write_arm_bag(path, t, q, v, u, config={"controller": {"controller": "independent_joint",
                                                            "kp": [40.0, 10.0], "kv": [8.0, 1.0]}})
    return path


def test_open_loop_reproduces_a_run_of_the_same_model(arm_bag, params):
    rec = arm_record_from_bag(arm_bag)
    assert rec.config.controller()["controller"] == "independent_joint"
    _, m = validate(rec, validation_plant(build_arm_model(params, "pinocchio"), "viscous"), "open-loop")
    assert max(m["position"]["rms"]) < 1e-8 and max(m["velocity"]["rms"]) < 1e-7
    assert min(m["position"]["vaf"]) > 99.9999
    # a wrong parameter shows: doubled link-2 mass, halved motor-2 torque constant, no friction
    for wrong, friction in ((params.replace(m2=0.66), "viscous"), (params.replace(k2_2=0.022), "viscous"),
                            (params, "none")):
        _, bad = validate(rec, validation_plant(build_arm_model(wrong, "pinocchio"), friction), "open-loop")
        assert max(bad["position"]["rms"]) > 1e-2
        assert min(bad["position"]["vaf"]) < 99.0


def test_closed_loop_reproduces_a_run_with_its_controller(arm_bag, params):
    rec = arm_record_from_bag(arm_bag)
    plant = validation_plant(build_arm_model(params, "pinocchio"), "viscous")
    s, m = validate(rec, plant, "closed-loop", PD())
    assert max(m["position"]["rms"]) < 1e-8
    np.testing.assert_allclose(s.u[:-1], _recorded_u(arm_bag)[:-1], atol=1e-6)
    _, bad = validate(rec, plant, "closed-loop", PD(kp=(20.0, 5.0)))
    assert max(bad["position"]["rms"]) > 1e-2


def _recorded_u(path):
    from dd2lm_control.bag import read_topics
    return read_topics(path, [interface.APPLIED_VOLTAGE])[interface.APPLIED_VOLTAGE].values["data"]


def test_stiction_simulator_matches_the_single_joint_stick_slip_model(params):
    """Link 2 held by a huge stiction band: joint 1 is one inertia M11(q2) with eq 4.3 friction."""
    p = params.replace(f1_2=50.0, f2_2=50.0)
    model = build_arm_model(p, "pinocchio")
    plant = validation_plant(model, "stiction", max_step=5e-4)
    q2 = 0.7
    a = p.arm
    m11 = (a.m1 * a.l1 ** 2 / 3 + a.mm * a.l1 ** 2
           + a.m2 * (a.l1 ** 2 + a.l2 ** 2 / 3 + a.l1 * a.l2 * np.cos(q2)))
    assert state_mass_bias(model.rigid)((0.0, q2, 0.0, 0.0))[0] == pytest.approx(m11, rel=1e-10)
    joint = Joint(I=m11, B=p.friction.B_1, f1=p.friction.f1_1, f2=p.friction.f2_1,
                  k2=p.motor.k2_1, ra=p.motor.ra_1)
    t = np.arange(201) * 0.01
    s = np.sin(2 * np.pi * t / 1.0)
    u = np.where(np.abs(s) > 0.5, 8.0 * s, 0.3)     # pulses, and rests below break-away
    plant.reset((0.0, q2), (0.0, 0.0))
    q1, w1 = 0.0, 0.0
    stuck_steps = 0
    for k in range(len(t) - 1):
        plant.step(0.01, (u[k], 0.0))
        q, v = plant.q, plant.v
        q1, w1 = interval(joint, q1, w1, u[k], 0.01)
        stuck_steps += w1 == 0.0
        assert v[0] == pytest.approx(w1, abs=2e-3)
        assert q[0] == pytest.approx(q1, abs=2e-4)
        assert q[1] == q2 and v[1] == 0.0
    assert stuck_steps > 5 and (v[0] == 0.0) == (w1 == 0.0)


def test_stiction_holds_below_break_away_and_never_chatters(params):
    plant = validation_plant(build_arm_model(params, "pinocchio"), "stiction", max_step=4e-3)
    held = 0.9 * params.friction.f1_1 * params.motor.ra_1 / params.motor.k2_1
    plant.reset((0.2, -0.3), (0.0, 0.0))
    plant.step(0.5, (held, 0.0))
    np.testing.assert_array_equal(plant.q, [0.2, -0.3])
    np.testing.assert_array_equal(plant.v, [0.0, 0.0])
    plant.reset((0.0, 0.0), (1.0, -1.0))
    plant.step(4.0, (0.0, 0.0))                                      # coast to rest and stay
    assert np.all(plant.v == 0.0) and all(plant.stuck)
    q = plant.q
    plant.step(1.0, (0.0, 0.0))
    np.testing.assert_array_equal(plant.q, q)


def test_agreement_metrics():
    y = np.column_stack([np.sin(np.linspace(0, 6, 100)), np.cos(np.linspace(0, 6, 100))])
    m = agreement(y, y + 0.1)
    assert m["rms"] == pytest.approx([0.1, 0.1])
    assert m["vaf"] == pytest.approx([100.0, 100.0])        # an offset leaves the variance accounted for
    m = agreement(y, np.zeros_like(y))
    assert m["vaf"] == pytest.approx([0.0, 0.0], abs=1e-9)


def test_cli_open_loop_json_and_plots(arm_bag, tmp_path, capsys):
    out = tmp_path / "plots"
    code = main(["validate", str(arm_bag), "--friction", "none", "viscous", "--json", "--out", str(out)])
    text = capsys.readouterr()
    assert code == 0, text.err
    report = json.loads(text.out)
    assert report["friction"]["viscous"]["position"]["rms"][1] < 1e-8
    assert report["friction"]["none"]["position"]["rms"][1] > 1e-2
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "open-loop_positions.png",
                                                     "open-loop_velocities.png"]
    code = main(["validate", str(arm_bag), "--set", "m2=0.66", "--friction", "viscous"])
    text = capsys.readouterr().out
    assert code == 0 and "VAF q [%]" in text and "viscous" in text


def test_cli_closed_loop_uses_the_bags_controller(arm_bag, capsys):
    code = main(["validate", str(arm_bag), "--mode", "closed-loop", "--friction", "viscous", "--json"])
    text = capsys.readouterr()
    assert code == 0, text.err
    # the bag's run used the same independent-joint law as the controllers module
    assert json.loads(text.out)["friction"]["viscous"]["position"]["rms"][1] < 1e-6


def test_cli_errors(tmp_path, capsys):
    path = tmp_path / "no_voltage"
    with BagWriter(path) as bag:
        bag.write(interface.JOINT_STATES, 0.0, joint_state_msg(0.0, [0, 0], [0, 0]))
    assert main(["validate", str(path)]) == 2
    assert "no topic /dd2lm/applied_voltage" in capsys.readouterr().err
    gap = tmp_path / "gap"
    with BagWriter(gap) as bag:
        for t in list(np.arange(10) * 0.01) + [1.0, 1.01]:
            bag.write(interface.JOINT_STATES, t, joint_state_msg(t, [0, 0], [0, 0]))
            bag.write(interface.APPLIED_VOLTAGE, t, array_msg([0, 0]))
    assert main(["validate", str(gap), "--friction", "viscous"]) == 2
    assert "gap of 0.91 s at t = 0.09 s" in capsys.readouterr().err
    assert main(["validate", str(gap), "--mode", "closed-loop"]) == 2
    assert interface.REFERENCE in capsys.readouterr().err


def test_thesis_findings_on_a_scenario_bag(params, tmp_path):
    """§4.3.2 on a `dd2lm simulate` bag of the arm with stiction: closed loop, the friction
    model hardly matters (figures 4.16-4.23); open loop, only the right one follows (figure 4.24)."""
    from dd2lm_control.experiments import ScenarioOptions, run_scenario
    report, _ = run_scenario("test2-smooth-measured", build_arm_model(params),
                             ScenarioOptions(rate=100.0, duration=6.0), tmp_path, plots=False)
    bag = next(f for f in report["runs"][0]["files"] if f.endswith("bag"))
    rec = arm_record_from_bag(bag)
    from dd2lm.cli.validate import controller_for

    class Args:
        controller = kp = kv = None
    model = build_arm_model(params, "pinocchio")
    err = {}
    for mode in ("closed-loop", "open-loop"):
        for friction in ("none", "viscous", "stiction"):
            ctrl = controller_for(Args, rec, model) if mode == "closed-loop" else None
            err[mode, friction] = max(validate(rec, validation_plant(model, friction), mode, ctrl)[1]
                                      ["position"]["rms"])
    # measured: closed loop 0.017-0.018 rad whatever the friction; open loop with stiction 0.011
    assert all(err["closed-loop", f] < 0.03 for f in ("none", "viscous", "stiction"))
    assert err["open-loop", "stiction"] < 0.025
    assert err["open-loop", "none"] > 10 * err["open-loop", "stiction"]
    assert err["open-loop", "viscous"] > 5 * err["open-loop", "stiction"]
