# Bond graph of the experimental two-link manipulator (Roberts 1993, figure 2.26).
#
# Two links as rotating bodies: I:h1, I:h2 hold the angular momenta about the
# centres of mass (uniform rods, J = m l^2/12) on the absolute angular-velocity
# junctions vtr1 (link 1 is pivoted at the base, so absolute = relative) and vta2. Modulated
# transformers give the centre-of-mass velocities (eq 2.23-2.28) and the
# velocity of the tip of link 1 (eq 2.29-2.30), where the second motor's mass
# sits; those masses are in derivative causality (z, eq 2.31). The 0 junction
# et2 forms the relative velocity vtr2 = vta2 - vtr1. The relative angles th1, th2
# are unit C elements fed by active bonds. Each joint is driven by a
# voltage-sourced d.c. motor (figure 2.19): Se:v, R:ra, GY:k2, with viscous
# friction R:b on the relative joint velocity.
# Power direction: [tail, head]; the half arrow points at the head.
name: dd2lm
description: DD2lm, figure 2.26 (links, second motor mass, d.c. motors, viscous friction)
parameters:
  l1: arm.l1
  l2: arm.l2
  m1: arm.m1
  m2: arm.m2
  mm: arm.mm
  k2_1: motor.k2_1
  k2_2: motor.k2_2
  ra_1: motor.ra_1
  ra_2: motor.ra_2
  b1: friction.b1
  b2: friction.b2
elements:
  # states, in the order of eq 2.31
  h1:   {type: I, inertia: m1*l1**2/12}     # link 1 angular momentum about its COM
  h2:   {type: I, inertia: m2*l2**2/12}     # link 2 angular momentum about its COM
  th1:  {type: C, compliance: 1}            # joint 1 angle (integrates vtr1)
  th2:  {type: C, compliance: 1}            # joint 2 angle, relative (integrates vtr2)
  # link 1: pivot at the base, so its absolute and relative velocities agree
  vtr1: {type: "1"}
  tx1:  {type: MTF, modulus: -l1/2*sin(th1)}
  ty1:  {type: MTF, modulus: l1/2*cos(th1)}
  mx1:  {type: I, inertia: m1}
  my1:  {type: I, inertia: m1}
  # tip of link 1 and the second motor's mass there
  txt1: {type: MTF, modulus: -l1*sin(th1)}
  tyt1: {type: MTF, modulus: l1*cos(th1)}
  vtx1: {type: "1"}
  vty1: {type: "1"}
  mmx:  {type: I, inertia: mm}
  mmy:  {type: I, inertia: mm}
  # link 2: absolute angular velocity vta2, COM velocity = tip of link 1 + own part
  vta2:   {type: "1"}
  tx2:  {type: MTF, modulus: -l2/2*sin(th1 + th2)}
  ty2:  {type: MTF, modulus: l2/2*cos(th1 + th2)}
  sx2:  {type: "0"}
  sy2:  {type: "0"}
  mx2:  {type: I, inertia: m2}
  my2:  {type: I, inertia: m2}
  # relative velocity of joint 2: vta2 = w1 + vtr2
  et2:  {type: "0"}
  vtr2: {type: "1"}
  # motors (voltage driven, no inductance) and joint friction
  v1:   {type: Se}
  i1:   {type: "1"}
  ra1:  {type: R, resistance: ra_1}
  gy1:  {type: GY, modulus: k2_1}
  rb1:  {type: R, resistance: b1}
  v2:   {type: Se}
  i2:   {type: "1"}
  ra2:  {type: R, resistance: ra_2}
  gy2:  {type: GY, modulus: k2_2}
  rb2:  {type: R, resistance: b2}
bonds:
  # motor 1 on joint 1
  - [v1, i1]
  - [i1, ra1]
  - [i1, gy1]
  - [gy1, vtr1]
  - [vtr1, rb1]
  - [vtr1, th1, active]
  # link 1 body
  - [vtr1, h1]
  - [vtr1, tx1]
  - [tx1, mx1]
  - [vtr1, ty1]
  - [ty1, my1]
  # tip of link 1 (second motor mass)
  - [vtr1, txt1]
  - [txt1, vtx1]
  - [vtx1, mmx]
  - [vtr1, tyt1]
  - [tyt1, vty1]
  - [vty1, mmy]
  # link 2 body
  - [vta2, h2]
  - [vta2, tx2]
  - [tx2, sx2]
  - [vtx1, sx2]
  - [sx2, mx2]
  - [vta2, ty2]
  - [ty2, sy2]
  - [vty1, sy2]
  - [sy2, my2]
  # joint 2: relative velocity, motor 2 and friction
  - [vtr1, et2]
  - [vtr2, et2]
  - [et2, vta2]
  - [v2, i2]
  - [i2, ra2]
  - [i2, gy2]
  - [gy2, vtr2]
  - [vtr2, rb2]
  - [vtr2, th2, active]
outputs:          # appendix B order: relative velocities, absolute velocities, angles
  w1: vtr1
  w2: vtr2
  wa1: vtr1
  wa2: vta2
  th1: th1
  th2: th2
joints:
  - {angle: th1, velocity: vtr1, actuator: gy1, friction: [rb1]}
  - {angle: th2, velocity: vtr2, actuator: gy2, friction: [rb2]}
