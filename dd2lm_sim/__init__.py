"""dd2lm_sim: the arm's parameters, its models (rigid body, bond graph) and the simulated arm."""
