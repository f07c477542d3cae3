# Independent-joint PD (eq 1.3 / 5.27, table 5.1 gains) on measured velocities
# (tachometers through the 10 Hz Butterworth of §3.3), smooth profile.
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
    controller: independent_joint
    velocity_source: measured
    velocity_filter_hz: 10.0
    independent_joint:
      kp: [100.0, 132.0]   # [V/rad] table 5.1
      kv: [30.0, 28.0]     # [V·s/rad]
