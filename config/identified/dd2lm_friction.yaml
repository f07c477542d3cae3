# dd2lm parameter overlay: identified values only, load after config/dd2lm.yaml
# (dd2lm ... --params config/dd2lm.yaml THIS; dd2lm stack --params-overlay THIS).
# Written by `dd2lm identify --write-params`; each key's comment says where it came from.
# joint 1: I = 0.0139214 kg*m^2 identified (svf, bag runs/friction-pipeline/identification-joint1/joint1/bag (dd2lm simulate --scenario identification-joint1 --seed 0; velocity measured)); not a parameter key (inertias come from masses and lengths)
# joint 2: I = 0.0139006 kg*m^2 identified (svf, bag runs/friction-pipeline/identification-joint2/joint2/bag (dd2lm simulate --scenario identification-joint2 --seed 0; velocity angle)); not a parameter key (inertias come from masses and lengths)
/**:
  ros__parameters:
    friction:
      B_1: 0.004899792252189001  # joint 1, svf (state variable filter, eq 4.9), bag runs/friction-pipeline/identification-joint1/joint1/bag (dd2lm simulate --scenario identification-joint1 --seed 0; velocity measured)
      B_2: 0.0  # joint 2, svf (state variable filter, eq 4.9), bag runs/friction-pipeline/identification-joint2/joint2/bag (dd2lm simulate --scenario identification-joint2 --seed 0; velocity angle); estimate -0.000315 < 0 is non-physical (not resolved): written as 0
      f1_1: 0.040091340381531684  # joint 1, svf (state variable filter, eq 4.9), bag runs/friction-pipeline/identification-joint1/joint1/bag (dd2lm simulate --scenario identification-joint1 --seed 0; velocity measured)
      f1_2: 0.015421716302566887  # joint 2, svf (state variable filter, eq 4.9), bag runs/friction-pipeline/identification-joint2/joint2/bag (dd2lm simulate --scenario identification-joint2 --seed 0; velocity angle)
      f2_1: 0.05505232102128807  # joint 1, svf (state variable filter, eq 4.9), bag runs/friction-pipeline/identification-joint1/joint1/bag (dd2lm simulate --scenario identification-joint1 --seed 0; velocity measured)
      f2_2: 0.015341435539929263  # joint 2, svf (state variable filter, eq 4.9), bag runs/friction-pipeline/identification-joint2/joint2/bag (dd2lm simulate --scenario identification-joint2 --seed 0; velocity angle)
