# The main job (make demo): computed torque (eq 6.2-6.4, 6.36) with friction compensation
# on the bond-graph inverse model, the nonlinear observer with the smooth friction law, on
# the demanding profile; the friction both use is what `dd2lm identify` found in the arm's
# own identification runs (config/identified/dd2lm_friction.yaml, written by
# `dd2lm friction-pipeline`; docs/friction-pipeline.md). The simulated arm keeps its own
# parameters (config/dd2lm.yaml, stiction on): the overlay goes to the controller and the
# observer only.
/dd2lm/launcher:          # read by the stack launcher only (no node has this name)
  ros__parameters:
    params_overlay: [../identified/dd2lm_friction.yaml]   # relative to this file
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
    profile: demanding   # at its defaults: ±0.8 rad reversals, 1.1 s ramps, 0.2 s holds
/dd2lm/dd2lm_observer:
  ros__parameters:
    form: bondgraph
    poles: [-40.0, -40.0, -40.0, -40.0]   # [1/s]
    outputs: th1,th2,w1
    integrator: rk4
    model_friction: smooth   # B·ω + f1/f2 through tanh(ω/friction_width): unbiased while a link sticks
    friction_width: 0.01     # [rad/s]
/dd2lm/dd2lm_controller:
  ros__parameters:
    controller: computed_torque
    model_backend: bondgraph
    velocity_source: observed
    coulomb_compensation: true   # f1/f2 on the desired velocity's sign, B for b
    coulomb_width: 0.05          # [rad/s] zero crossing
    computed_torque:
      kp: [25.0, 25.0]     # [1/s²] critically damped with kv (§6.4.2)
      kv: [10.0, 10.0]     # [1/s]
      ki: [0.0, 0.0]       # [1/s³] integral action off: with the identified friction compensated it
                           # only adds stick-slip hunting (docs/friction-pipeline.md)
