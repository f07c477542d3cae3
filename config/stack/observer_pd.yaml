# Chapter 5: independent-joint PD at table 5.1 gains on observed velocities
# (measured angles), smooth profile.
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
/dd2lm/dd2lm_observer:
  ros__parameters:
    form: bondgraph
    poles: [-10.0, -10.0, -10.0, -10.0]   # [1/s]
    outputs: th1,th2,w1
    integrator: euler
/dd2lm/dd2lm_controller:
  ros__parameters:
    controller: independent_joint
    velocity_source: observed
    independent_joint:
      kp: [100.0, 132.0]
      kv: [30.0, 28.0]
