"""ROS 2 nodes: thin adapters over the dd2lm_control, dd2lm_sim and dd2lm_hw objects."""
