"""A test-side rclpy participant on a stack run's domain: publish bad commands, set parameters."""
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

    def wait_sim_time(self, t: float, timeout: float = 120.0) -> float:
        """Spin until /clock reaches ``t`` [s]; returns the sim time seen."""
        from rosgraph_msgs.msg import Clock

        seen = [0.0]
        sub = self.node.create_subscription(
            Clock, interface.CLOCK, lambda m: seen.__setitem__(0, m.clock.sec + m.clock.nanosec * 1e-9), 10)
        end = time.monotonic() + timeout
        while seen[0] < t and time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.05)
        self.node.destroy_subscription(sub)
        return seen[0]

    def set_parameter(self, node: str, name: str, value: str, timeout: float = 20.0):
        """Set a string parameter on ``node``; returns rcl_interfaces SetParametersResult."""
        from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
        from rcl_interfaces.srv import SetParameters

        client = self.node.create_client(SetParameters, f"/dd2lm/{node}/set_parameters")
        if not client.wait_for_service(timeout_sec=timeout):
            raise TimeoutError(f"no parameter service on {node}")
        req = SetParameters.Request(parameters=[Parameter(
            name=name, value=ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value))])
        future = client.call_async(req)
        self.executor.spin_until_future_complete(future, timeout_sec=timeout)
        return future.result().results[0]

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()
