# three_link: imported from config/models/three_link.urdf by `dd2lm bondgraph from-urdf` with motors from config/models/three_link_motors.yaml
# Links as rigid bodies in the plane of motion (all joints at zero: lengths [m], masses [kg],
# inertias about the axis through the centre of mass [kg*m^2]); see docs/bondgraph.md.
name: three_link
description: 'three_link from three_link.urdf: plane normal (0, 0, 1), x (1, 0, 0), y (0, 1, 0) (root
  frame); no gravity in the plane; d.c. motors'
parameters: {J1: 0.00980086956522, ra_1: 3.4, k2_1: 0.23, b_1: 0.03, cx1: 0.27347826087, m1: 0.92, dx1: 0.34,
  J2: 0.00588360901163, ra_2: 5.0, k2_2: 0.044, b_2: 0.01, cx2: 0.218779069767, m2: 0.43, dx2: 0.355,
  J3: 7.2e-05, ra_3: 8.0, k2_3: 0.02, b_3: 0.002, cx3: 0.06, m3: 0.06}
elements:
  h1: {type: I, inertia: J1}
  h2: {type: I, inertia: J2}
  h3: {type: I, inertia: J3}
  th1: {type: C, compliance: 1}
  th2: {type: C, compliance: 1}
  th3: {type: C, compliance: 1}
  vtr1: {type: '1'}
  u1: {type: Se}
  i1: {type: '1'}
  ra1: {type: R, resistance: ra_1}
  k1: {type: GY, modulus: k2_1}
  rb1: {type: R, resistance: b_1}
  tcx1: {type: MTF, modulus: -cx1*sin(th1)}
  vcx1: {type: '1'}
  tcy1: {type: MTF, modulus: cx1*cos(th1)}
  vcy1: {type: '1'}
  mcx1: {type: I, inertia: m1}
  mcy1: {type: I, inertia: m1}
  tjx1: {type: MTF, modulus: -dx1*sin(th1)}
  vjx1: {type: '1'}
  tjy1: {type: MTF, modulus: dx1*cos(th1)}
  vjy1: {type: '1'}
  vtr2: {type: '1'}
  vta2: {type: '1'}
  et2: {type: '0'}
  u2: {type: Se}
  i2: {type: '1'}
  ra2: {type: R, resistance: ra_2}
  k2: {type: GY, modulus: k2_2}
  rb2: {type: R, resistance: b_2}
  tcx2: {type: MTF, modulus: -cx2*sin(th1 + th2)}
  vcx2: {type: '1'}
  scx2: {type: '0'}
  tcy2: {type: MTF, modulus: cx2*cos(th1 + th2)}
  vcy2: {type: '1'}
  scy2: {type: '0'}
  mcx2: {type: I, inertia: m2}
  mcy2: {type: I, inertia: m2}
  tjx2: {type: MTF, modulus: -dx2*sin(th1 + th2)}
  vjx2: {type: '1'}
  sjx2: {type: '0'}
  tjy2: {type: MTF, modulus: dx2*cos(th1 + th2)}
  vjy2: {type: '1'}
  sjy2: {type: '0'}
  vtr3: {type: '1'}
  vta3: {type: '1'}
  et3: {type: '0'}
  u3: {type: Se}
  i3: {type: '1'}
  ra3: {type: R, resistance: ra_3}
  k3: {type: GY, modulus: k2_3}
  rb3: {type: R, resistance: b_3}
  tcx3: {type: MTF, modulus: -cx3*sin(th1 + th2 + th3)}
  vcx3: {type: '1'}
  scx3: {type: '0'}
  tcy3: {type: MTF, modulus: cx3*cos(th1 + th2 + th3)}
  vcy3: {type: '1'}
  scy3: {type: '0'}
  mcx3: {type: I, inertia: m3}
  mcy3: {type: I, inertia: m3}
bonds:
- [vtr1, h1]
- [vtr1, th1, active]
- [u1, i1]
- [i1, ra1]
- [i1, k1]
- [k1, vtr1]
- [vtr1, rb1]
- [vtr1, tcx1]
- [tcx1, vcx1]
- [vtr1, tcy1]
- [tcy1, vcy1]
- [vcx1, mcx1]
- [vcy1, mcy1]
- [vtr1, tjx1]
- [tjx1, vjx1]
- [vtr1, tjy1]
- [tjy1, vjy1]
- [vtr2, et2]
- [vtr1, et2]
- [et2, vta2]
- [vta2, h2]
- [vtr2, th2, active]
- [u2, i2]
- [i2, ra2]
- [i2, k2]
- [k2, vtr2]
- [vtr2, rb2]
- [vta2, tcx2]
- [tcx2, scx2]
- [vjx1, scx2]
- [scx2, vcx2]
- [vta2, tcy2]
- [tcy2, scy2]
- [vjy1, scy2]
- [scy2, vcy2]
- [vcx2, mcx2]
- [vcy2, mcy2]
- [vta2, tjx2]
- [tjx2, sjx2]
- [vjx1, sjx2]
- [sjx2, vjx2]
- [vta2, tjy2]
- [tjy2, sjy2]
- [vjy1, sjy2]
- [sjy2, vjy2]
- [vtr3, et3]
- [vta2, et3]
- [et3, vta3]
- [vta3, h3]
- [vtr3, th3, active]
- [u3, i3]
- [i3, ra3]
- [i3, k3]
- [k3, vtr3]
- [vtr3, rb3]
- [vta3, tcx3]
- [tcx3, scx3]
- [vjx2, scx3]
- [scx3, vcx3]
- [vta3, tcy3]
- [tcy3, scy3]
- [vjy2, scy3]
- [scy3, vcy3]
- [vcx3, mcx3]
- [vcy3, mcy3]
outputs: {w1: vtr1, wa1: vtr1, w2: vtr2, wa2: vta2, w3: vtr3, wa3: vta3, th1: th1, th2: th2, th3: th3}
joints:
- name: joint1
  angle: th1
  velocity: vtr1
  actuator: k1
  friction: [rb1]
- name: joint2
  angle: th2
  velocity: vtr2
  actuator: k2
  friction: [rb2]
- name: joint3
  angle: th3
  velocity: vtr3
  actuator: k3
  friction: [rb3]
urdf: three_link.urdf
