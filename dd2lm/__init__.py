"""dd2lm: the ROS 2 layer (nodes and their plumbing) and the application (the ``dd2lm`` command, the stack launcher).

Layers, each importing only those before it (docs/architecture.md):
``dd2lm_sim`` → ``dd2lm_hw`` → ``dd2lm_control`` → ``dd2lm.ros`` → ``dd2lm.nodes`` → ``dd2lm.stack``, ``dd2lm.cli``.
"""
