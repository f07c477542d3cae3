# Inverse-model feed-forward plus PD (eq 1.10), Pinocchio inverse model,
# velocities differentiated from the potentiometers and filtered.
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
    controller: feedforward
    model_backend: pinocchio
    velocity_source: differentiated
    velocity_filter_hz: 20.0
    feedforward:
      kp: [35.0, 20.0]
      kv: [17.0, 4.0]
