"""dd2lm_control: observer, controllers, trajectories, identification and the dd2lm command."""
