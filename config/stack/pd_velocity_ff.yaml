# PD with velocity feed-forward (eq 1.4, table 6.1 gains) on filtered
# tachometer velocities, smooth profile.
/dd2lm/dd2lm_hw:
  ros__parameters:
    backend: sim           # sim (simulated arm) or comedi (a DAQ board)
    rate_hz: 1000.0        # sample clock [Hz]
    command_timeout: 0.0   # [s]; 0 = 3 sample periods
    sim_friction: stiction
    sim_noise: true
    sim_seed: 1
/dd2lm/dd2lm_trajectory:
  ros__parameters:
    profile: smooth
/dd2lm/dd2lm_controller:
  ros__parameters:
    controller: pd_velocity_ff
    velocity_source: measured
    velocity_filter_hz: 10.0
    pd_velocity_ff:
      kp: [35.0, 20.0]     # [V/rad] table 6.1
      kv: [17.0, 4.0]      # [V·s/rad]
