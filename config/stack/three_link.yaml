# A second arm in the stack: the 3-link planar arm of config/models/three_link.yaml (imported by
# `dd2lm bondgraph from-urdf` from config/models/three_link.urdf, motors in
# three_link_motors.yaml), its parameters config/three_link.yaml (joints 1-2 the DD2lm's, joint 3
# assumed). Computed torque on the bond-graph inverse model with friction compensation, the
# nonlinear observer (smooth friction law) feeding back the three angles, on the demanding
# profile for three joints (joint 2 in antiphase), stiction on in
# the simulated arm. Every node sizes itself from the model file (three joints, their URDF names
# in JointState.name); the bag holds the URDF, so /tf shows the three links in Foxglove.
# docs/any-arm.md walks through it.
/dd2lm/launcher:          # read by the stack launcher only (no node has this name)
  ros__parameters:
    params_file: ../three_link.yaml          # relative to this file
    model_file: ../models/three_link.yaml
/dd2lm/dd2lm_hw:
  ros__parameters:
    backend: sim
    rate_hz: 1000.0        # sample clock [Hz]
    sim_friction: stiction
    sim_noise: true
    sim_seed: 1
/dd2lm/dd2lm_trajectory:
  ros__parameters:
    profile: demanding     # reversals of ±amplitude, 1.1 s ramps, 0.2 s holds, joint 2 in antiphase
    amplitude: 0.3         # [rad] (at the DD2lm's 0.8 rad motor 2 would need 42 V with link 3 on it)
/dd2lm/dd2lm_observer:
  ros__parameters:
    form: bondgraph
    poles: [-40.0]         # [1/s] every one of the six error poles
    outputs: th1,th2,th3   # the three angles (w1, the noisy tachometer, adds nothing the angles miss)
    integrator: rk4
    model_friction: smooth
    friction_width: 0.01   # [rad/s]
/dd2lm/dd2lm_controller:
  ros__parameters:
    controller: computed_torque
    model_backend: bondgraph
    velocity_source: observed
    coulomb_compensation: true   # f1/f2 of config/three_link.yaml on the desired velocity's sign
    coulomb_width: 0.05          # [rad/s]
    cross_check_every: 0         # Pinocchio's model is built from the DD2lm's parameters
    computed_torque:
      kp: [25.0, 25.0, 25.0]     # [1/s²] critically damped with kv (§6.4.2)
      kv: [10.0, 10.0, 10.0]     # [1/s]
