# D.c. motors of the 3-link arm, one block per URDF joint, for
# `dd2lm bondgraph from-urdf config/models/three_link.urdf --motors config/models/three_link_motors.yaml`:
# k2 torque constant = back-emf constant [N*m/A], ra armature resistance [ohm],
# b viscous joint friction [N*m*s/rad] (optional), gain amplifier voltage gain [V/V]
# (optional: without it the model's inputs u1..u3 are the motor voltages).
joint1: {k2: 0.23, ra: 3.4, b: 0.03}     # the DD2lm's motor 1 (S19-1B/T; otwolm_mpa.m, config/dd2lm.yaml)
joint2: {k2: 0.044, ra: 5.0, b: 0.01}    # the DD2lm's motor 2 (S372-1A/T; otwolm_mpa.m, config/dd2lm.yaml)
joint3: {k2: 0.02, ra: 8.0, b: 0.002}    # assumed: a smaller brushed d.c. motor (not in the thesis)
