# The 3-link planar arm of config/models/three_link.yaml (config/models/three_link.urdf): the
# DD2lm's links 1 and 2 with a third, light link and a small motor. Every node and command
# reads it with --params (or --params-file): `dd2lm plant --model config/models/three_link.yaml
# --params config/three_link.yaml`.
# SI units throughout: m, kg, N·m, A, V, Ω, H, rad, s. Joint angles relative to the previous link.
#
# A per-joint key is a list, joint 1 first (one value per joint: three here); the DD2lm's
# names (k2_1, ra_3, b2, ...) and per-joint blocks (motor: {joint3: {k2: 0.02}}) work too, and
# override one joint. An amplifier key is one number for every joint's amplifier or a list.
#
# The motor constants (k2, ra) and the viscous friction b are those of the model file
# (three_link_motors.yaml): a model built from the two files checks that they agree and
# stops naming the key, the joint and both values if they do not.
# Joints 1 and 2 are the DD2lm's (config/dd2lm.yaml, thesis chapter 3, table 4.4); joint 3's
# motor, friction, amplifier and sensors are assumed (not in the thesis): a smaller brushed
# d.c. motor with its own tachometer, like the DD2lm's motor 2.
/**:
  ros__parameters:
    arm:                # the DD2lm's geometry (config/dd2lm.yaml), read only by the thesis's
      l1: 0.34          # two-link tools; the 3-link arm's links are in its model file
      l2: 0.355
      m1: 0.360
      m2: 0.33
      mm: 0.56
      jr1: 1.34e-4
      jr2: 3.3e-6
      rotor_inertia: false  # the bond graph neglects the rotor inertias (§2.4.2)
    motor:
      k2: [0.23, 0.044, 0.02]       # torque constant = back-emf constant [N·m/A] (motor 3 assumed)
      ra: [3.4, 5.0, 8.0]           # armature resistance [Ω] (motor 3 assumed)
      la: [4.0e-3, 1.3e-3, 1.0e-3]  # armature inductance [H] (motor 3 assumed)
      inductance: false             # model the armature inductance as an electrical state
    friction:
      b: [0.03, 0.01, 0.002]        # viscous friction, linear model [N·m·s/rad] (joint 3 assumed)
      B: [0.005, 0.0, 0.0005]       # viscous slope, stiction model [N·m·s/rad] (table 4.4; joint 3 assumed)
      f1: [0.04, 0.015, 0.004]      # Coulomb / break-away level for ω > 0 [N·m] (table 4.4; joint 3
                                    # assumed: 7 % of motor 3's 0.06 N·m stall torque, as joint 2's is of its 0.21 N·m)
      f2: [0.055, 0.015, 0.004]     # Coulomb / break-away level for ω < 0 [N·m] (joint 3 assumed)
    amplifier:
      v_max: 24.0                   # output voltage limit ±v_max [V], every amplifier (EM100B)
      i_cont: [2.0, 2.0, 1.0]       # continuous current limit [A] (amplifier 3 assumed: a smaller one)
      i_peak: [10.0, 10.0, 3.0]     # peak current limit [A] (amplifier 3 assumed)
      t_peak: 0.5                   # time a full reserve sustains i_peak [s] (assumed, as the DD2lm's)
      gain: 2.4                     # motor volts per DAC volt [V/V]
    sensors:
      pot_gain: [2.618, 2.618, 2.618]        # potentiometer [rad/V] (table 3.1; pot 3 assumed alike)
      tach_gain: [0.1337, 0.0286, 0.0286]    # tachometer [V/(rad/s)] (table 3.1; tach 3 assumed as tach 2)
      tach_ripple: [0.02, 0.05, 0.05]        # ripple, fraction peak-to-peak at 500 rpm (appendix A; tach 3 assumed)
      tach_segments: [13, 7, 7]              # commutator segments (assumed, as config/dd2lm.yaml)
      tach_noise: [0.005, 0.010, 0.010]      # white noise std [V] (assumed, as config/dd2lm.yaml)
      pot_noise: [0.001, 0.001, 0.001]       # white noise std [V] (assumed)
      vmon_divider: [0.4, 0.1, 0.1]          # voltage monitor [V/V]: ±24 V into the channel's ADC range
    daq:
      adc_range: [10.0, 2.5, 2.5]   # ADC input range of each motor's channels ±[V] (table 3.1; 3 assumed as 2)
      adc_bits: 12                  # ADC resolution [bit]
      dac_range: 10.0               # DAC output range ±[V]
      dac_bits: 12                  # DAC resolution [bit]
      aa_filter: false              # analogue anti-aliasing filters on pot and tach channels (appendix C)
      aa_order: 8
      aa_cutoff: 12.0               # pass-band edge [Hz]
      aa_ripple: 0.5                # pass-band ripple [dB] (assumed)
      aa_attenuation: 60.0          # stop-band attenuation [dB] (assumed)
