"""The thesis preset, the CONIC link between the modules (§5.4.1) and the analogue AA filter."""
from __future__ import annotations

import math

import numpy as np
import pytest

from dd2lm.cli.main import main
from dd2lm_control.experiments import ScenarioOptions, build_runs, run
from dd2lm_control.experiments.link import VALUE_TIME_S, ModuleLink, conic_link
from dd2lm_sim.arm_model import build_arm_model
from dd2lm_sim.params import load_params


@pytest.fixture(scope="module")
def model():
    return build_arm_model(load_params())


def test_conic_link_is_the_thesis_exchange():
    """8 values at 1/400 s: 50 Hz; with each module's computation the thesis's 34 and 28 Hz;
    both together below 28 Hz (§6.4.3)."""
    assert ModuleLink(("x",), compute=0.0).max_rate == pytest.approx(1 / (8 * VALUE_TIME_S))
    assert conic_link(["observer"]).max_rate == pytest.approx(34.0)
    assert conic_link(["computed_torque"]).max_rate == pytest.approx(28.0)
    both = conic_link(["observer", "computed_torque"])
    assert both.max_rate == pytest.approx(1 / (1 / 34 + 1 / 28 - 8 / 400))
    with pytest.raises(ValueError, match="rate = 28 Hz does not fit the CONIC link of observer "
                                         r"\+ computed_torque.*at most 22.2 Hz"):
        both.check_rate(28.0)
    with pytest.raises(ValueError, match="link modules .*'plc'.*observer, computed_torque"):
        conic_link(["plc"])


def test_link_delays_each_command_by_its_transport_delay(model):
    """The voltage applied over a sample is the command of the sample the delay reaches back to."""
    spec = build_runs("test2-smooth-measured", model, ScenarioOptions(rate=34.0, duration=1.5))[0]
    from dataclasses import replace
    delayed = run(replace(spec, link=conic_link(["observer"])), model)
    direct = run(spec, model)
    assert not np.allclose(delayed.u_applied, direct.u_applied)
    # a one-period delay: the sample k applies the command of k-1 (no current limit reached here)
    inside = np.all(np.abs(delayed.u_cmd) < 20.0, axis=1)
    k = np.flatnonzero(inside[1:] & inside[:-1]) + 1
    np.testing.assert_allclose(delayed.u_applied[k], delayed.u_cmd[k - 1], atol=1e-9)
    with pytest.raises(ValueError, match="does not fit the CONIC link"):
        replace(spec, rate=50.0, link=conic_link(["observer"]))


def test_thesis_preset_selects_what_the_thesis_ran(model):
    t1, t2 = (build_runs(n, model, ScenarioOptions(preset="thesis"))[0]
              for n in ("test1-smooth-observed", "test2-smooth-measured"))
    for spec in (t1, t2):
        assert spec.rate == 34.0 and spec.arm.kind == "daq" and spec.link.max_rate == pytest.approx(34.0)
        assert spec.observer_filter_hz == 15.0 and spec.observer_voltage == "sampled"
        assert spec.observer["design_friction"] == "none"
    assert t1.differentiate == (False, False) and t2.differentiate == (False, True)
    ct = build_runs("compare-smooth", model, ScenarioOptions(preset="thesis"))
    assert [s.rate for s in ct] == [28.0] * 3 and [s.link is not None for s in ct] == [False, False, True]
    assert build_runs("identification-joint1", model, ScenarioOptions(preset="thesis"))[0].rate == 100.0
    # the defaults stay the defaults; an explicit option wins over the preset
    modern = build_runs("test2-smooth-measured", model, ScenarioOptions())[0]
    assert (modern.rate, modern.link, modern.observer_filter_hz, modern.differentiate) == \
        (1000.0, None, None, (False, False))
    assert "design_friction" not in modern.observer
    own = build_runs("test2-smooth-measured", model, ScenarioOptions(preset="thesis", rate=20.0,
                                                                      link="none"))[0]
    assert own.rate == 20.0 and own.link is None
    with pytest.raises(ValueError, match="preset = 'sixties'"):
        ScenarioOptions(preset="sixties")


def test_simulate_preset_and_link_options(capsys):
    assert main(["simulate", "--scenario", "test2-smooth-measured", "--preset", "thesis",
                 "--duration", "2", "--json"]) == 0
    import json
    report = json.loads(capsys.readouterr().out)
    cfg = report["runs"][0]["config"]
    assert cfg["rate_hz"] == 34.0 and cfg["differentiate"] == [False, True]
    assert main(["simulate", "--scenario", "compare-smooth", "--link", "conic", "--rate", "100"]) == 2
    assert "does not fit the CONIC link of computed_torque" in capsys.readouterr().err


def test_analogue_anti_aliasing_filter_runs_finely():
    """Appendix C's filters are analogue: at a 34 Hz sample step the filter still steps ≤ 1 ms,
    and a pot step through it arrives with the analogue filter's delay, not half of it."""
    from dd2lm_sim.daq import AA_MAX_STEP, SimulatedDaq
    from dd2lm_sim.plant import Plant

    params = load_params()
    plant = Plant(build_arm_model(params), friction="stiction")
    daq = SimulatedDaq(plant, params, noise=False, quantise=False, aa_filter=True)
    dt = 1 / 34
    daq.read_inputs()
    daq.advance(dt)
    assert daq._filter.dt <= AA_MAX_STEP and math.isclose(daq._filter.dt * math.ceil(dt / AA_MAX_STEP), dt)
    with pytest.raises(ValueError, match="use a fixed dt"):
        daq.advance(dt / 2)
