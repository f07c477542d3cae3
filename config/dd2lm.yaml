# The DD2lm experimental arm (Roberts 1993): every node reads this file.
# SI units throughout: m, kg, N·m, A, V, Ω, H, rad, s.
# Joint 2's angle is relative to link 1. Sources: chapter 3, appendix A,
# otwolm_mpa.m (appendix E) and table 4.4.
/**:
  ros__parameters:
    arm:
      l1: 0.34          # link 1 length [m]
      l2: 0.355         # link 2 length [m]
      m1: 0.360         # link 1 mass, uniform rod [kg]
      m2: 0.33          # link 2 mass, uniform rod [kg]
      mm: 0.56          # second motor mass, point mass at the end of link 1 [kg]
      jr1: 1.34e-4      # motor 1 rotor inertia, S19-1B/T [kg·m²] (appendix A)
      jr2: 3.3e-6       # motor 2 rotor inertia, S372-1A/T [kg·m²] (appendix A)
      rotor_inertia: false  # add jr1/jr2 to the links; the thesis neglects them (§2.4.2)
    motor:
      k2_1: 0.23        # motor 1 torque constant = back-emf constant [N·m/A = V·s/rad]
      k2_2: 0.044       # motor 2 torque constant [N·m/A]
      ra_1: 3.4         # motor 1 armature resistance [Ω] (otwolm_mpa.m; appendix A quotes 3.8)
      ra_2: 5.0         # motor 2 armature resistance [Ω] (otwolm_mpa.m; appendix A quotes 3.5)
      la_1: 4.0e-3      # motor 1 armature inductance [H] (appendix A)
      la_2: 1.3e-3      # motor 2 armature inductance [H] (appendix A)
      inductance: false # model the armature inductance as an electrical state
    friction:
      b1: 0.03          # joint 1 viscous friction, linear model [N·m·s/rad] (otwolm_mpa.m)
      b2: 0.01          # joint 2 viscous friction, linear model [N·m·s/rad] (otwolm_mpa.m)
      B_1: 0.005        # joint 1 viscous slope, stiction model [N·m·s/rad] (table 4.4)
      f1_1: 0.04        # joint 1 Coulomb level for ω > 0 [N·m] (table 4.4)
      f2_1: 0.055       # joint 1 Coulomb level for ω < 0 [N·m] (table 4.4)
      B_2: 0.0          # joint 2 viscous slope, stiction model [N·m·s/rad] (table 4.4)
      f1_2: 0.015       # joint 2 Coulomb level for ω > 0 [N·m] (table 4.4)
      f2_2: 0.015       # joint 2 Coulomb level for ω < 0 [N·m] (table 4.4)
    amplifier:
      v_max: 24.0       # EM100B output voltage limit ±v_max [V]
      i_cont: 2.0       # continuous current limit [A]
      i_peak: 10.0      # peak current limit [A]
      t_peak: 0.5       # time a full capacitor reserve sustains i_peak before the amplifier falls
                        # back to i_cont (§5.4.2; the thesis gives no figure: assumed). Reserve
                        # capacity (i_peak - i_cont)*t_peak = 4 A·s, recharged at i_cont - |i|
      gain: 2.4         # amplifier voltage gain: motor volts per DAC volt [V/V]
    sensors:
      pot_gain_1: 2.618         # potentiometer 1 [rad/V] (table 3.1)
      pot_gain_2: 2.618         # potentiometer 2 [rad/V] (table 3.1)
      tach_gain_1: 0.1337       # tachometer 1 [V/(rad/s)] (table 3.1)
      tach_gain_2: 0.0286       # tachometer 2 [V/(rad/s)] (table 3.1)
      tach_ripple_1: 0.02       # tachometer 1 ripple, fraction peak-to-peak at 500 rpm (appendix A)
      tach_ripple_2: 0.05       # tachometer 2 ripple, fraction peak-to-peak at 500 rpm (appendix A)
      tach_segments_1: 13       # commutator segments = ripple cycles per shaft rev; not in the thesis (assumed, typical small tachogenerator)
      tach_segments_2: 7        # as above for the smaller S372 tachometer (assumed)
      tach_noise_1: 0.005       # tachometer 1 white noise std [V] = 0.037 rad/s, about one ADC step (assumed; figs 4.5, 4.6)
      tach_noise_2: 0.010       # tachometer 2 white noise std [V] = 0.35 rad/s, ~8 ADC steps: "far noisier" (assumed; figs 4.10, 4.12)
      pot_noise_1: 0.001        # potentiometer 1 white noise std [V] = 2.6 mrad, below one ADC step (assumed; zener-fed pots, §3.3)
      pot_noise_2: 0.001        # potentiometer 2 white noise std [V] = 2.6 mrad (assumed)
      vmon_divider_1: 0.4       # motor 1 voltage monitor divider [V/V]: ±24 V -> ±9.6 V in the ±10 V ADC (§3.5.1; ratio assumed)
      vmon_divider_2: 0.1       # motor 2 voltage monitor divider [V/V]: ±24 V -> ±2.4 V in the ±2.5 V ADC (§3.5.1; ratio assumed)
    daq:
      adc_range_1: 10.0  # motor 1 ADC input range ±[V] (table 3.1)
      adc_range_2: 2.5   # motor 2 ADC input range ±[V] (table 3.1)
      adc_bits: 12       # ADC resolution [bit]
      dac_range: 10.0    # DAC output range ±[V]
      dac_bits: 12       # DAC resolution [bit]
      aa_filter: false   # analogue anti-aliasing filters on pot and tach channels (appendix C; off in ch 5)
      aa_order: 8        # eight-pole elliptic (appendix C)
      aa_cutoff: 12.0    # pass-band edge [Hz] (appendix C, about a third of the 34 Hz sample rate)
      aa_ripple: 0.5     # pass-band ripple [dB] (not in the thesis; assumed)
      aa_attenuation: 60.0  # stop-band attenuation [dB] (not in the thesis; assumed)

# CPU scheduling of the stack's processes (dd2lm/ros/scheduling.py):
# the two ends of the 1 kHz loop (hardware node, controller) and the observer,
# whose estimate is due one tick later, run SCHED_FIFO, in that order; the
# recorder, which polls its readers (1 s of history), yields the CPU.
# Without CAP_SYS_NICE a node warns and runs at normal priority.
/dd2lm/dd2lm_hw:
  ros__parameters:
    rt_priority: 60
/dd2lm/dd2lm_controller:
  ros__parameters:
    rt_priority: 50
/dd2lm/dd2lm_observer:
  ros__parameters:
    rt_priority: 40
/dd2lm/dd2lm_recorder:
  ros__parameters:
    nice: 10
