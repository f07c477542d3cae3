"""A test-side rclpy participant on a stack run's domain: publish bad commands, wait for a
lockstep pause, set parameters, watch /clock."""
from __future__ import annotations

import time

from dd2lm_control import interface


class Probe:
    """One node in its own rclpy context on ``domain_id``; close() when done."""

    def __init__(self, domain_id: int, name: str = "dd2lm_test_probe"):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node

        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = Node(name, namespace="/dd2lm", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def publish_commands(self, commands, labels, matched: int = 1, timeout: float = 20.0) -> int:
        """Publish each (volts list, label) on voltage_command once its readers match."""
        from std_msgs.msg import Float64MultiArray, MultiArrayDimension

        from dd2lm.ros import qos
        pub = self.node.create_publisher(Float64MultiArray, interface.VOLTAGE_COMMAND, qos.profile(interface.publisher_qos()))
        end = time.monotonic() + timeout
        while pub.get_subscription_count() < matched and time.monotonic() < end:
            time.sleep(0.05)
        sent = 0
        for volts, label in zip(commands, labels):
            msg = Float64MultiArray()
            msg.layout.dim = [MultiArrayDimension(label=label, size=len(volts), stride=len(volts))]
            msg.data = [float(v) for v in volts]
            pub.publish(msg)
            sent += 1
            time.sleep(0.01)
        from rclpy.duration import Duration
        pub.wait_for_all_acked(Duration(seconds=5.0))  # delivered before the probe goes away
        return sent

    def wait_paused(self, timeout: float = 120.0) -> dict:
        """Spin until the hardware node's /diagnostics says its lockstep clock is paused
        (``pause_at``); returns that status's values."""
        from diagnostic_msgs.msg import DiagnosticArray

        from dd2lm.ros import qos
        found: list[dict] = []

        def seen(msg):
            for st in msg.status:
                values = {kv.key: kv.value for kv in st.values}
                if st.name.startswith(interface.HW_NODE) and values.get("paused") == "True":
                    found.append(values)

        sub = self.node.create_subscription(DiagnosticArray, interface.DIAGNOSTICS, seen,
                                            qos.profile(interface.diagnostics_qos()))
        end = time.monotonic() + timeout
        while not found and time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.05)
        self.node.destroy_subscription(sub)
        if not found:
            raise TimeoutError(f"the lockstep clock did not pause within {timeout:g} s")
        return found[0]

    def watch_clock(self) -> list[int]:
        """Subscribe to /clock: the list returned fills with its times [ns] as the probe spins."""
        from rclpy.qos import QoSProfile
        from rosgraph_msgs.msg import Clock

        times: list[int] = []
        self.node.create_subscription(Clock, interface.CLOCK,
                                      lambda m: times.append(m.clock.sec * 10**9 + m.clock.nanosec),
                                      QoSProfile(depth=1000))
        return times

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.05)

    def set_parameter(self, node: str, name: str, value, timeout: float = 20.0):
        """Set a string or double parameter on ``node``; returns rcl_interfaces
        SetParametersResult."""
        from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
        from rcl_interfaces.srv import SetParameters

        client = self.node.create_client(SetParameters, f"/dd2lm/{node}/set_parameters")
        if not client.wait_for_service(timeout_sec=timeout):
            raise TimeoutError(f"no parameter service on {node}")
        if isinstance(value, str):
            v = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value)
        else:
            v = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=float(value))
        req = SetParameters.Request(parameters=[Parameter(name=name, value=v)])
        future = client.call_async(req)
        self.executor.spin_until_future_complete(future, timeout_sec=timeout)
        return future.result().results[0]

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()
