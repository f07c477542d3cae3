"""The stack split over two network namespaces joined by an impaired link, on this kernel.

The kernel here has no ``sch_netem``; :mod:`impaired_link` builds the bad
network from what it has: iptables' statistic match drops packets (P each
way), a userspace relay in a third namespace delays every frame, ``tbf``
shapes the rate. "Host" A (10.231.0.1) runs the hardware node, the recorder
and the lifecycle manager; "host" B (10.231.0.2) the trajectory, observer
and controller nodes; DDS discovers across the link (SUBNET with static
peers, UDP only). One run at 250 Hz goes through the cases of
``impaired_link.CASES`` (clean; loss 1 %, 10 %, 30 %; delay 2 ms, 5 ms;
5 ms + 10 %), 2.5 s each, then the link dies for 1 s and comes back.

Per case: the loss the iptables counters measured is the case's, a delayed
link's commands are at least a round trip old, the fail-safe held (0 V on
every tick without a fresh command, outputs within ±24 V), and the bag,
written on A, holds every tick's joint state and applied voltage. (How many
of the commands the hardware node applied reached the recorder across the
link is reported, not asserted: a reliable reader's repair over a lossy
link is not bounded in time, and a run lost a 0.5-s block at 10 % loss.) When the link dies, the output is 0 V (mode timeout) within
command_timeout + 2 periods. The per-case figures are printed (``-s``);
``python -m bench.network`` runs longer cases.
"""
import json
import math

import numpy as np
import pytest
from fault_harness import applied_ticks, read_bag, statuses, values
from impaired_link import CASES, LinkError, case_figures, measured_loss, run_cases

from dd2lm_control import interface

RATE = 250.0
T_NS = int(round(1e9 / RATE))
TIMEOUT_NS = 3 * T_NS  # the hardware node's default command_timeout: 3 periods


def test_stack_over_a_lossy_delayed_link(tmp_path):
    try:
        stack, codes, phases, (cut, restored) = run_cases(tmp_path, CASES, seconds=2.5, rate=RATE)
    except LinkError as exc:
        pytest.fail(f"the impaired link could not be built: {exc}")
    assert not stack.failures, stack.failures
    assert set(codes.values()) == {0}, codes
    for name, log in stack.logs.items():
        assert "Traceback" not in log.read_text(errors="replace"), name
    msgs = read_bag(stack.bag)
    volts = np.array([m.data for _, m in msgs[interface.topic_name(interface.APPLIED_VOLTAGE)]])
    assert np.all(np.isfinite(volts)) and np.abs(volts).max() <= 24.0

    table = {}
    for phase in phases:
        f = case_figures(msgs, phase.start_ns, phase.end_ns, T_NS)
        f["measured_loss"] = measured_loss(phase.counters)
        f["packets"] = sum(d + p for d, p in phase.counters.values())
        f["span_s"] = round((phase.end_ns - phase.start_ns) * 1e-9, 2)
        table[phase.case.name] = f
    # the link dies: 0 V (timeout) within command_timeout + 2 periods, and until it comes back
    ticks = applied_ticks(msgs[interface.topic_name(interface.APPLIED_VOLTAGE)])
    during_cut = [t for t in ticks if cut <= t[0] < restored]
    first_zero = next((t[0] for t in during_cut if t[2] == "timeout"), None)
    held = [t for t in during_cut if t[0] >= cut + TIMEOUT_NS + 2 * T_NS]
    table["link cut"] = {"zero_volts_after_ms": None if first_zero is None else round((first_zero - cut) * 1e-6, 2),
                         "bound_ms": (TIMEOUT_NS + 2 * T_NS) * 1e-6,
                         "ticks_at_0V_while_cut": sum(1 for t in during_cut if t[2] == "timeout"),
                         "ticks_while_cut": len(during_cut)}
    print(json.dumps(table, indent=1))

    for phase in phases:
        case, f = phase.case, table[phase.case.name]
        # the clock ran through the case: at least half its ticks (the share it holds is the
        # host's: in a CI run the relay's and the repairs' CPU left 0.72-0.77 of them in the
        # delayed and 30 %-loss cases, 0.99 clean; bench.network measures it)
        assert f["ticks"] > 0.5 * (phase.end_ns - phase.start_ns) / T_NS, (case, f)
        assert f["zero_volts_when_not_commanding"], (case, f)
        assert f["states_missing_from_bag"] == 0, (case, f)  # the recorder's side: every tick
        if case.loss:  # the packets dropped are the case's share, within 5 σ of the binomial count
            sigma = math.sqrt(case.loss * (1 - case.loss) / f["packets"])
            assert abs(f["measured_loss"] - case.loss) < 5 * sigma + 1e-3, (case, f)
        if case.delay:  # a command answers a state that went there and back: ≥ 2 delays old
            assert f["command_age_ms_p50"] >= 2e3 * case.delay, (case, f)
        if case.name == "clean":
            assert f["ticks"] - f["timeout_ticks"] - f["no_command_ticks"] > 0.5 * f["ticks"], f
    assert first_zero is not None and first_zero - cut <= TIMEOUT_NS + 2 * T_NS, table["link cut"]
    assert held and all(m == "timeout" and np.all(v == 0.0) for _, _, m, v in held), held[:3]
    hw = values([s for _, s in statuses(msgs[interface.DIAGNOSTICS], interface.HW_NODE)][-1])
    assert hw["final"] == "True"
    print(json.dumps(table, indent=1))
