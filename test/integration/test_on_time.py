"""A real-time run reports the on-time fraction its own bag gives over every expected tick.

`dd2lm stack` on config/stack/computed_torque.yaml, 10 s at 1 kHz in real time.
The test counts the bag's ticks itself, from the applied_voltage labels: every
tick due from the first counted one to the last at the nominal period, and
those that applied the command computed from the state of the tick due one
period before. The summary the run prints must give exactly those numbers, and so must
the hardware node's own final /diagnostics when the bag kept every tick it
ran (else they bound the bag's, and the summary warns of the missing ones).
The run may be slow on a loaded host (ticks skipped, commands late, the
recorder behind): the equalities and bounds are what is tested.
"""
import argparse


from fault_harness import STACK, read_bag, statuses, values

from dd2lm.cli.stack import run_and_summarize
from dd2lm_control import interface
from dd2lm_control.interface import parse_label, stamp_field

RATE = 1000.0
PERIOD = 1_000_000  # [ns]


def count_from_labels(applied) -> tuple[int, int, int]:
    """(expected, on time, ran) from the bag's applied_voltage labels, first copy of each tick."""
    ticks = {}
    for _, m in applied:
        f = parse_label(m.layout.dim[0].label)
        if f["mode"] not in ("shutdown", "inactive"):  # (inactive: before the manager activates it)
            ticks.setdefault(int(f["tick_ns"]), (int(f["due_ns"]), stamp_field(f), f["mode"]))
    published = sorted(ticks.items())
    counted = [i for i, (_, (_, _, mode)) in enumerate(published) if mode != "handshake"]
    first_due, last_due = published[counted[0]][1][0], published[counted[-1]][1][0]
    assert (last_due - first_due) % PERIOD == 0, "the ticks are not due on one grid"
    expected = (last_due - first_due) // PERIOD + 1
    on_time = 0
    for i in counted:
        due, state, mode = published[i][1]
        if i == 0:  # nothing before it to answer
            on_time += 1
            continue
        prev_stamp, (prev_due, _, _) = published[i - 1]
        on_time += mode == "command" and state == prev_stamp and due - prev_due == PERIOD
    return expected, on_time, len(counted)


def test_real_time_run_reports_the_on_time_fraction_of_its_own_bag(tmp_path):
    args = argparse.Namespace(config=str(STACK / "computed_torque.yaml"), duration=10.0, rate=RATE,
                              bag=str(tmp_path / "bag"), lockstep=False, domain_id=None)
    summary, result = run_and_summarize(args)
    assert result.ok, result.failures
    msgs = read_bag(result.bag)
    expected, on_time, ran = count_from_labels(msgs[interface.topic_name(interface.APPLIED_VOLTAGE)])
    print(f"{expected} ticks expected, {ran} ran, {on_time} on time: {on_time / expected:.4f}; "
          f"summary {summary['on_time_fraction']}")
    assert (summary["expected_ticks"], summary["on_time_ticks"], summary["skipped_ticks"]) == \
        (expected, on_time, expected - ran)
    assert summary["on_time_fraction"] == on_time / expected
    assert summary["deadline_misses"] == expected - on_time
    # the hardware node counted the same ticks the same way: its last word (published on
    # stop) equals the bag's count whenever the recorder kept every tick; on a loaded host
    # the real-time nodes take the CPU, the recorder falls more than its history behind,
    # and the bag's count is then a lower bound (a tick missing from the bag is not known
    # to have run)
    final = [values(s) for _, s in statuses(msgs[interface.DIAGNOSTICS], interface.HW_NODE)
             if values(s)["final"] == "True"]
    assert len(final) == 1, "the hardware node's final /diagnostics is not in the bag"
    hw = final[0]
    assert int(hw["expected_ticks"]) >= 10_000  # 10 s at 1 kHz, the tick at 0 and at 10 s included
    assert summary["recorder_missed_ticks"] == int(hw["ticks"]) - ran
    if int(hw["ticks"]) == ran:
        assert int(hw["expected_ticks"]) == expected
        assert int(hw["on_time_ticks"]) == on_time
        assert float(hw["on_time_fraction"]) == on_time / expected
    else:
        assert int(hw["ticks"]) > ran and int(hw["expected_ticks"]) >= expected
        assert int(hw["on_time_ticks"]) >= on_time
        assert any("the bag lacks" in w for w in summary["warnings"])
        print(f"the recorder missed {int(hw['ticks']) - ran} ticks; the hardware node counted "
              f"{hw['on_time_ticks']} on time of {hw['expected_ticks']}")
