"""The spin loop calls each node's ``service`` itself, with no executor timer (runtime.run_nodes).

The recorder polls its readers from ``service``: an EventsExecutor timer that stopped firing
once left a recorder's readers to overflow mid-run (a bag with 1,000 + 79 of 2,001 states).
The probe runs in its own process (run_nodes sets signal handlers and the collector's mode).
"""
import os
import subprocess
import sys

PROBE = """
from dd2lm.ros.runtime import run_nodes, stack_node_base
from dd2lm.ros.scheduling import Scheduling
calls = []

class Serviced(stack_node_base()):
    service_period = 0.001

    def __init__(self, argv):
        super().__init__("serviced_probe")
        self.params = Scheduling()

    def service(self, now):
        calls.append(now)
        self.finished = len(calls) >= 20

code = run_nodes([Serviced], "serviced_probe", ["serviced_probe"])
print(code, len(calls), calls == sorted(calls))
"""


def test_the_spin_loop_services_a_node_that_has_no_timer():
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split()[-3:] == ["0", "20", "True"]  # exit 0, 20 calls in time order
