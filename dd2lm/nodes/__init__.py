"""The five ROS 2 nodes: each decodes its inputs, hands them to a core object that knows no ROS, and publishes what it returns."""
