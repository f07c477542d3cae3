"""The stack across an impaired link, one phase per case: the per-case table.

    python -m bench.network [--seconds 8] [--rate 250] [--cut 2]

The set-up of ``test/integration/test_netem.py`` (``test/support/impaired_link.py``:
two network namespaces joined through a userspace frame relay, iptables
statistic drops, the hardware node and the recorder on one side, the
trajectory, observer and controller on the other), with longer phases.
Printed per case: ticks, on-time fraction (the previous tick's command
applied), stale-command ticks (an older command held), timeout ticks (0 V),
command age p50/max [ms], the loss the iptables counters measured, the
recorder side's completeness (joint states missing from the bag) and the
applied commands that did not reach the bag across the link; then the
dead link: how long after the cut the output was 0 V, against
command_timeout + 2 periods. Needs root (network namespaces) and iptables.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from pathlib import Path

SUPPORT = Path(__file__).resolve().parents[1] / "test" / "support"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=8.0, help="per case [s]")
    ap.add_argument("--rate", type=float, default=250.0, help="sample rate [Hz]")
    ap.add_argument("--cut", type=float, default=2.0, help="how long the link is dead [s]")
    args = ap.parse_args(argv)
    sys.path.insert(0, str(SUPPORT))  # (the test's link and harness)
    from fault_harness import applied_ticks, read_bag
    from impaired_link import CASES, LinkError, case_figures, measured_loss, run_cases

    from dd2lm_control import interface

    period = int(round(1e9 / args.rate))
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())} on {os.cpu_count()} cores")
    with tempfile.TemporaryDirectory(prefix="dd2lm-bench-net-") as tmp:
        try:
            stack, codes, phases, (cut, restored) = run_cases(Path(tmp), CASES, args.seconds, args.rate,
                                                              cut_seconds=args.cut)
        except LinkError as exc:
            print(f"bench.network: skipped: {exc}")
            return
        msgs = read_bag(stack.bag)
        print(f"exit codes {codes}; failures {stack.failures or 'none'}")
        for phase in phases:
            row = {"case": phase.case.name, **case_figures(msgs, phase.start_ns, phase.end_ns, period),
                   "measured_loss": measured_loss(phase.counters)}
            print(json.dumps(row), flush=True)
        ticks = [t for t in applied_ticks(msgs[interface.topic_name(interface.APPLIED_VOLTAGE)])
                 if cut <= t[0] < restored]
        first = next((t[0] for t in ticks if t[2] == "timeout"), None)
        bound = (3 + 2) * period
        print(json.dumps({"case": "link cut", "zero_volts_after_ms": None if first is None else round((first - cut) * 1e-6, 2),
                          "bound_ms": bound * 1e-6, "ticks": len(ticks),
                          "ticks_at_0V": sum(1 for t in ticks if t[2] == "timeout")}))


if __name__ == "__main__":
    main()
