# Computed torque (eq 6.2-6.4, 6.36) with the Pinocchio (RNEA) inverse model and
# the nonlinear observer, on the demanding profile: the cross-check of computed_torque.yaml.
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
    profile: demanding   # at its defaults: ±0.8 rad reversals, 1.1 s ramps, 0.2 s holds; the
                         # inverse model needs about 17 V and 22 V of the amplifiers' 24 V
/dd2lm/dd2lm_observer:
  ros__parameters:
    form: bondgraph
    poles: [-40.0, -40.0, -40.0, -40.0]   # [1/s]
    outputs: th1,th2,w1
    integrator: rk4
/dd2lm/dd2lm_controller:
  ros__parameters:
    controller: computed_torque
    model_backend: pinocchio
    velocity_source: observed
    computed_torque:
      kp: [25.0, 25.0]     # [1/s²] critically damped with kv (§6.4.2)
      kv: [10.0, 10.0]     # [1/s]
